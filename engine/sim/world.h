// The physics world of one evaluation, whatever engine computes it: built from a configuration
// and its pose, a body per half-module (module i: bodies 2i and 2i+1, halves A and B), a joint per
// module (its internal joint) and per connection, a ground plane, and speed- and torque-limited
// servos. One rollout (sim/rollout.h) drives every engine through this interface; an engine is
// its own files, its library and one row of the engine table (sim/engines.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"

namespace coevo::sim {

// How the world computes, never what: every choice here gives bit-identical results.
struct BuildOptions {
  // Bullet: skip the narrowphase for pairs that provably have no contact (HalfDispatcher in
  // bullet_hinge_world.cc); off only to check that this changes nothing.
  bool narrowphase_shortcuts = true;
};

// The servo law every engine applies to every joint: a commanded velocity
// clamp(gain * error, +-max_speed) (rad/s), held under the torque limit by the engine.
double ServoVelocityRad(double error_rad, const v1::SimulationParams& params);

class World {
 public:
  explicit World(const model::Robot& robot) : robot_(robot), targets_(robot.joints) {}
  virtual ~World() = default;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Sets the target of one connector (degrees, [-120, 120]). A face connector drives the joint
  // of the connection on that face; a free face has no joint and is ignored.
  void SetTarget(int module, int connector, double angle_deg) { targets_[module][connector] = angle_deg; }
  double Target(int module, int connector) const { return targets_[module][connector]; }

  // One physics step of timestep_s: the servos update their commands, then the engine steps.
  virtual void Step() = 0;

  virtual Eigen::Vector3d CentreOfMass() const = 0;
  // The largest contact impulse (kg*cm/s) of any single contact in any step since the last call.
  virtual double TakePeakContactImpulse() = 0;
  // Empty while healthy; otherwise why the simulation cannot be trusted (a non-finite state, a
  // joint pulled apart).
  virtual std::string CheckHealth() const = 0;
  // Appends the pose of every half's frame (the module centre; module i: bodies 2i, 2i+1).
  virtual void AppendBodyPoses(v1::TrajectoryFrame* frame) const = 0;
  // The measured angle of a module's internal joint in degrees.
  virtual double MeasuredInternalAngleDeg(int module) const = 0;
  // The measured angle of connection `connection` (robot.connections' order) in degrees,
  // unwrapped: the sum of its two connectors' angles, within [-240, 240] (the mating orientation
  // left out).
  virtual double MeasuredConnectionAngleDeg(int connection) const = 0;
  int body_count() const { return 2 * robot_.module_count(); }

 protected:
  // The targets the servos drive to (degrees): a module's internal joint, and a connection's
  // combined angle (both connectors, orientation left out).
  double InternalTargetDeg(int module) const { return targets_[module][0]; }
  double ConnectionTargetDeg(int connection) const;
  const model::Robot& robot() const { return robot_; }

 private:
  model::Robot robot_;
  std::vector<model::JointAngles> targets_;
};

// A row of the engine table: everything coevo knows of one engine. Each engine's own files define
// the function that gives its row (BulletHingeEngine(), MujocoEngine()); its library's
// `coevo_engine(...)` call (cmake/CoevoTables.cmake) adds it to the table (sim/engines.h).
struct EngineInfo {
  v1::Engine engine;
  const char* name;         // as physics-check tables and directory names show it
  const char* description;
  // The names of this engine's own knobs as `params.` fields ("solver_iterations", "mujoco").
  std::vector<std::string> (*knobs_set)(const v1::SimulationParams& params);
  void (*clear_knobs)(v1::SimulationParams* params);
  // Fills this engine's unset knobs with their defaults.
  void (*resolve)(v1::SimulationParams* params);
  // Checks this engine's resolved knobs and whether it can run `resolved` (the timestep against
  // its model's time constants); INVALID_ARGUMENT names the field.
  absl::Status (*validate)(const v1::SimulationParams& resolved);
  // The check physics' change to this engine's knobs, the timestep already halved (an iterative
  // solver takes three times the iterations).
  void (*refine)(v1::SimulationParams* params);
  // Its numerics in a few characters, for directory names and tables ("60it", "newton").
  std::string (*numerics_label)(const v1::SimulationParams& resolved);
  // An engine that takes another's knobs (the btMultiBody world takes the Bullet hinge world's)
  // names it here: those knobs are then not refused for it.
  v1::Engine knobs_of = v1::ENGINE_UNSPECIFIED;
};

// How an engine's world is built: the other half of its row, in the engine's own library (the one
// that links its physics), so that the parameters' rows (EngineInfo) need no physics library.
struct WorldBuilder {
  v1::Engine engine;
  // `params` resolved and valid, `pose` ComputePose(robot).
  absl::StatusOr<std::unique_ptr<World>> (*build)(const model::Robot& robot, const model::Pose& pose,
                                                  const v1::SimulationParams& params,
                                                  const BuildOptions& options);
};

// OK when `ok`; else INVALID_ARGUMENT "params.FIELD: VALUE REASON", for the checks of the params
// and of each engine's knobs (`field` may be a path: "mujoco.iterations").
absl::Status CheckParam(bool ok, absl::string_view field, double value, absl::string_view reason);

// The first non-finite number among a body's state, as a health message naming the body; empty
// if all are finite. `values` are the body's position, velocities and orientation.
std::string NonFiniteBody(int body, const std::vector<double>& values);

}  // namespace coevo::sim
