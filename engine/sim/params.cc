#include "sim/params.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "model/random.h"
#include "sim/engines.h"

namespace coevo::sim {
namespace {

constexpr double kMaxPhysicsSteps = 5e6;  // one evaluation: about 5 minutes of spider17
constexpr std::uint32_t kMaxRobustSamples = 64;

std::string EngineNames() {
  std::string names;
  for (const EngineInfo& e : Engines()) {
    absl::StrAppend(&names, names.empty() ? "" : ", ", v1::Engine_Name(e.engine));
  }
  return names;
}

// The engine of a params message that names none: the one whose knobs it sets (every spec stored
// before the engine field set the Bullet hinge world's), else the default.
v1::Engine ImpliedEngine(const v1::SimulationParams& p) {
  for (const EngineInfo& e : Engines()) {
    if (!e.knobs_set(p).empty()) return e.engine;
  }
  return kDefaultEngine;
}

}  // namespace

// The defaults were chosen by the convergence study of docs/PHYSICS.md (`coevo physics-check`).
v1::SimulationParams ResolveParams(const v1::SimulationParams& in) {
  v1::SimulationParams p = in;
  if (!p.has_engine() || p.engine() == v1::ENGINE_UNSPECIFIED) p.set_engine(ImpliedEngine(p));
  if (!p.has_control_period_s()) p.set_control_period_s(0.1);
  if (!p.has_control_steps()) p.set_control_steps(100);
  if (!p.has_settle_time_s()) p.set_settle_time_s(0.5);
  if (!p.has_friction()) p.set_friction(0.8);
  if (!p.has_module_mass_kg()) p.set_module_mass_kg(0.05);
  if (!p.has_gravity_cm_s2()) p.set_gravity_cm_s2(981.0);
  if (!p.has_servo_gain_per_s()) p.set_servo_gain_per_s(20.0);
  if (!p.has_servo_max_speed_deg_s()) p.set_servo_max_speed_deg_s(120.0);
  if (!p.has_servo_max_torque_ncm()) p.set_servo_max_torque_ncm(10.0);
  if (!p.has_joint_tolerance_cm()) p.set_joint_tolerance_cm(0.5);
  if (!p.has_self_collision()) p.set_self_collision(true);
  if (!p.has_drop_height_cm()) p.set_drop_height_cm(0.0);
  if (!p.has_max_contact_impulse()) p.set_max_contact_impulse(0.0);
  if (!p.has_robust_samples()) p.set_robust_samples(1);
  if (!p.has_robust_friction_spread()) p.set_robust_friction_spread(0.2);
  if (!p.has_robust_mass_spread()) p.set_robust_mass_spread(0.1);
  if (!p.has_robust_timestep_spread()) p.set_robust_timestep_spread(0.1);
  if (!p.has_robust_seed()) p.set_robust_seed(1);
  if (!p.has_distance_from_step()) p.set_distance_from_step(0);
  if (!p.has_heading_deg()) p.set_heading_deg(0);
  if (const EngineInfo* engine = FindEngine(p.engine()); engine != nullptr) engine->resolve(&p);
  return p;
}

absl::Status ValidateParams(const v1::SimulationParams& p) {
  const EngineInfo* engine = FindEngine(p.engine());
  if (engine == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("params.engine: ", p.engine(), " is not an engine of this build (", EngineNames(), ")"));
  }
  for (const EngineInfo& other : Engines()) {
    if (&other == engine || other.engine == engine->knobs_of) continue;
    const std::vector<std::string> knobs = other.knobs_set(p);
    if (!knobs.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("params.", knobs[0], ": a knob of engine ", other.name,
                                                     ", not of ", engine->name, " (params.engine)"));
    }
  }
  const struct {
    const char* field;
    double value;
  } finite[] = {{"timestep_s", p.timestep_s()},
                {"control_period_s", p.control_period_s()},
                {"settle_time_s", p.settle_time_s()},
                {"friction", p.friction()},
                {"module_mass_kg", p.module_mass_kg()},
                {"gravity_cm_s2", p.gravity_cm_s2()},
                {"servo_gain_per_s", p.servo_gain_per_s()},
                {"servo_max_speed_deg_s", p.servo_max_speed_deg_s()},
                {"servo_max_torque_ncm", p.servo_max_torque_ncm()},
                {"joint_tolerance_cm", p.joint_tolerance_cm()},
                {"drop_height_cm", p.drop_height_cm()},
                {"max_contact_impulse", p.max_contact_impulse()},
                {"robust_friction_spread", p.robust_friction_spread()},
                {"robust_mass_spread", p.robust_mass_spread()},
                {"robust_timestep_spread", p.robust_timestep_spread()},
                {"heading_deg", p.heading_deg()}};
  for (const auto& f : finite) {
    if (auto s = CheckParam(std::isfinite(f.value), f.field, f.value, "is not a finite number"); !s.ok()) return s;
  }
  const absl::Status checks[] = {
      CheckParam(p.timestep_s() > 0, "timestep_s", p.timestep_s(), "must be positive"),
      CheckParam(p.timestep_s() <= 0.1, "timestep_s", p.timestep_s(), "must be at most 0.1 s"),
      CheckParam(p.control_period_s() >= p.timestep_s(), "control_period_s", p.control_period_s(),
            "must be at least one timestep"),
      CheckParam(p.settle_time_s() >= 0, "settle_time_s", p.settle_time_s(), "must not be negative"),
      CheckParam(p.max_contact_impulse() >= 0, "max_contact_impulse", p.max_contact_impulse(),
            "must not be negative (0: no limit)"),
      CheckParam(p.robust_samples() >= 1 && p.robust_samples() <= kMaxRobustSamples, "robust_samples",
            p.robust_samples(), "must be in 1..64"),
      CheckParam(p.robust_friction_spread() >= 0 && p.robust_friction_spread() < 1, "robust_friction_spread",
            p.robust_friction_spread(), "must be in [0, 1)"),
      CheckParam(p.robust_mass_spread() >= 0 && p.robust_mass_spread() < 1, "robust_mass_spread",
            p.robust_mass_spread(), "must be in [0, 1)"),
      CheckParam(p.robust_timestep_spread() >= 0 && p.robust_timestep_spread() < 1, "robust_timestep_spread",
            p.robust_timestep_spread(), "must be in [0, 1)"),
      // control_steps 0 is a settle only (replay's pose before the motions): its distance is from
      // the settled start, the default.
      CheckParam(p.distance_from_step() == 0 || p.distance_from_step() < p.control_steps(), "distance_from_step",
            p.distance_from_step(), "must be less than control_steps (0: from the settled start)"),
      CheckParam(p.friction() >= 0, "friction", p.friction(), "must not be negative"),
      CheckParam(std::abs(p.heading_deg()) <= 360, "heading_deg", p.heading_deg(), "must be in [-360, 360]"),
      CheckParam(p.module_mass_kg() > 0, "module_mass_kg", p.module_mass_kg(), "must be positive"),
      CheckParam(p.gravity_cm_s2() >= 0, "gravity_cm_s2", p.gravity_cm_s2(), "must not be negative"),
      CheckParam(p.servo_gain_per_s() > 0, "servo_gain_per_s", p.servo_gain_per_s(), "must be positive"),
      CheckParam(p.servo_max_speed_deg_s() > 0, "servo_max_speed_deg_s", p.servo_max_speed_deg_s(),
            "must be positive"),
      CheckParam(p.servo_max_torque_ncm() >= 0, "servo_max_torque_ncm", p.servo_max_torque_ncm(),
            "must not be negative"),
      CheckParam(p.joint_tolerance_cm() > 0, "joint_tolerance_cm", p.joint_tolerance_cm(),
            "must be positive"),
      CheckParam(p.drop_height_cm() >= 0, "drop_height_cm", p.drop_height_cm(), "must not be negative"),
  };
  for (const auto& s : checks) {
    if (!s.ok()) return s;
  }
  if (auto s = engine->validate(p); !s.ok()) return s;
  // The shortest timestep a robust sample may take bounds the work of one evaluation.
  const double shortest = p.timestep_s() * (p.robust_samples() > 1 ? 1 - p.robust_timestep_spread() : 1);
  const double settling = p.settle_time_s();
  const double control = p.control_steps() * p.control_period_s();
  const double steps = p.robust_samples() * (settling + control) / shortest;
  if (steps > kMaxPhysicsSteps) {
    const std::string samples =
        p.robust_samples() > 1 ? absl::StrCat(" in ", p.robust_samples(), " robust samples") : "";
    // The message names the field that asks for most of the steps, with the value sent.
    if (settling > control) {
      return absl::InvalidArgumentError(absl::StrCat(
          "params.settle_time_s: ", p.settle_time_s(), " s of settling and ", control, " s of control at timestep ",
          p.timestep_s(), " s", samples, " is more than ", kMaxPhysicsSteps, " physics steps"));
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "params.control_steps: ", p.control_steps(), " control steps of ", p.control_period_s(),
        " s (params.control_period_s) at timestep ", p.timestep_s(), " s", samples, " is more than ",
        kMaxPhysicsSteps, " physics steps"));
  }
  return absl::OkStatus();
}

v1::SimulationParams CheckParams(const v1::SimulationParams& resolved) {
  v1::SimulationParams p = resolved;
  p.set_timestep_s(resolved.timestep_s() / 2);
  if (const EngineInfo* engine = FindEngine(resolved.engine()); engine != nullptr) engine->refine(&p);
  return p;
}

v1::SimulationParams SecondEngineParams(const v1::SimulationParams& resolved) {
  v1::SimulationParams overrides;
  if (resolved.engine() == v1::ENGINE_MUJOCO) {
    // The Bullet hinge world's setting that ranks random gaits closest to its reference
    // (docs/PHYSICS.md: 1920 Hz with 150 iterations).
    overrides.set_engine(v1::ENGINE_BULLET_HINGE);
    overrides.set_timestep_s(1.0 / 1920);
    overrides.set_solver_iterations(150);
  } else {
    overrides.set_engine(v1::ENGINE_MUJOCO);  // at its own default timestep
  }
  return ResolveParams(OverrideParams(resolved, overrides));
}

v1::SimulationParams TurnedParams(const v1::SimulationParams& resolved) {
  v1::SimulationParams p = resolved;
  double heading = resolved.heading_deg() + kTurnedCheckDeg;
  if (heading > 360) heading -= 360;
  p.set_heading_deg(heading);
  return p;
}

v1::SimulationParams RobustSampleParams(const v1::SimulationParams& resolved, int k) {
  if (k == 0) return resolved;
  v1::SimulationParams p = resolved;
  model::Rng rng(model::DeriveSeed({resolved.robust_seed(), static_cast<std::uint64_t>(k)}));
  auto scale = [&](double spread) { return rng.Uniform(1 - spread, 1 + spread); };
  p.set_friction(resolved.friction() * scale(resolved.robust_friction_spread()));
  p.set_module_mass_kg(resolved.module_mass_kg() * scale(resolved.robust_mass_spread()));
  p.set_timestep_s(resolved.timestep_s() * scale(resolved.robust_timestep_spread()));
  return p;
}

v1::SimulationParams OverrideParams(const v1::SimulationParams& base, const v1::SimulationParams& overrides) {
  v1::SimulationParams p = base;
  const v1::Engine from = base.has_engine() && base.engine() != v1::ENGINE_UNSPECIFIED ? base.engine()
                                                                                       : ImpliedEngine(base);
  // An override names its engine, or implies it by its knobs; one that does neither keeps base's.
  v1::Engine to = from;
  if (overrides.has_engine() && overrides.engine() != v1::ENGINE_UNSPECIFIED) {
    to = overrides.engine();
  } else {
    for (const EngineInfo& e : Engines()) {
      if (!e.knobs_set(overrides).empty()) to = e.engine;
    }
  }
  if (to != from) {
    for (const EngineInfo& e : Engines()) e.clear_knobs(&p);
    // The timestep is each engine's own default too.
    if (!overrides.has_timestep_s()) p.clear_timestep_s();
  }
  p.MergeFrom(overrides);
  p.set_engine(to);
  return p;
}

std::string EngineLabel(const v1::SimulationParams& resolved) {
  const EngineInfo* engine = FindEngine(resolved.engine());
  return engine == nullptr ? "unknown" : absl::StrCat(engine->name, " ", engine->numerics_label(resolved));
}

int SubstepsPerControlStep(const v1::SimulationParams& p) {
  return std::max(1, static_cast<int>(std::lround(p.control_period_s() / p.timestep_s())));
}

}  // namespace coevo::sim
