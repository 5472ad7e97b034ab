// Physics parameters: defaults, resolution and validation. Every default is written here once
// and in proto/coevo/v1/sim.proto beside its field.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "coevo/v1/sim.pb.h"

namespace coevo::sim {

// Returns `params` with every unset field set to its default.
v1::SimulationParams ResolveParams(const v1::SimulationParams& params);

// Checks resolved parameters; INVALID_ARGUMENT names the field and the reason. Physically
// absurd but well-formed values pass: they show up as failed evaluations instead.
absl::Status ValidateParams(const v1::SimulationParams& resolved);

// The finer physics every result is checked against: half the timestep and, for an iterative
// solver (Bullet's), three times the solver iterations (at most 1000), everything else the same. A distance that does not survive it
// is the solver's error, not the robot's.
v1::SimulationParams CheckParams(const v1::SimulationParams& resolved);

// The same physics in a second engine, at that engine's converging setting, for a verdict that
// must hold in two models of the physics: a MuJoCo result in the Bullet hinge world at 1/1920 s
// and 150 iterations; a Bullet result (either world) in MuJoCo at its default timestep. The
// robot, the servos, friction, masses, control and fitness are the same.
v1::SimulationParams SecondEngineParams(const v1::SimulationParams& resolved);

// The same physics with the robot turned by kTurnedCheckDeg about the vertical (a heading past 360°
// wrapped back): a distance that changes with the robot's heading on a flat, level floor belongs to
// the contact model's friction (MuJoCo's pyramidal cone has the world's axes), not to the robot.
// 45° is where the pyramid's bound and the circle it approximates differ most.
inline constexpr double kTurnedCheckDeg = 45;
v1::SimulationParams TurnedParams(const v1::SimulationParams& resolved);

// Sample k of a robust evaluation (see robust_samples in sim.proto): k = 0 is `resolved` itself.
v1::SimulationParams RobustSampleParams(const v1::SimulationParams& resolved, int k);

// `base` with the fields set in `overrides` taking their place. An override that names another
// engine than base's drops base's engine knobs first, so that a rung or a params file may switch
// engines over a resolved base.
v1::SimulationParams OverrideParams(const v1::SimulationParams& base, const v1::SimulationParams& overrides);

// The engine and its numerics, for tables: "bullet_hinge 60it", "mujoco newton".
std::string EngineLabel(const v1::SimulationParams& resolved);

// Physics steps per control step: control_period_s / timestep_s, rounded, at least 1.
int SubstepsPerControlStep(const v1::SimulationParams& resolved);

}  // namespace coevo::sim
