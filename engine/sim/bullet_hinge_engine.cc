// The engine table's row of the Bullet hinge world: its knobs (the fields sim.proto marks
// "Bullet"), their defaults and checks, and its check physics.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "sim/bullet_hinge_world.h"

namespace coevo::sim {
namespace {

std::vector<std::string> KnobsSet(const v1::SimulationParams& p) {
  std::vector<std::string> set;
  const struct {
    bool has;
    const char* name;
  } knobs[] = {{p.has_solver_iterations(), "solver_iterations"},
               {p.has_erp(), "erp"},
               {p.has_restitution(), "restitution"},
               {p.has_collision_margin_cm(), "collision_margin_cm"},
               {p.has_linear_damping(), "linear_damping"},
               {p.has_angular_damping(), "angular_damping"},
               {p.has_contact_erp(), "contact_erp"},
               {p.has_split_impulse_depth_cm(), "split_impulse_depth_cm"},
               {p.has_contact_stiffness(), "contact_stiffness"},
               {p.has_contact_damping(), "contact_damping"}};
  for (const auto& k : knobs) {
    if (k.has) set.push_back(k.name);
  }
  return set;
}

void ClearKnobs(v1::SimulationParams* p) {
  p->clear_solver_iterations();
  p->clear_erp();
  p->clear_restitution();
  p->clear_collision_margin_cm();
  p->clear_linear_damping();
  p->clear_angular_damping();
  p->clear_contact_erp();
  p->clear_split_impulse_depth_cm();
  p->clear_contact_stiffness();
  p->clear_contact_damping();
}

// The defaults were chosen by the convergence study of docs/PHYSICS.md (`coevo physics-check`).
void Resolve(v1::SimulationParams* p) {
  if (!p->has_timestep_s()) p->set_timestep_s(1.0 / 480.0);
  if (!p->has_solver_iterations()) p->set_solver_iterations(60);
  if (!p->has_erp()) p->set_erp(0.8);
  if (!p->has_restitution()) p->set_restitution(0.0);
  if (!p->has_collision_margin_cm()) p->set_collision_margin_cm(0.05);
  if (!p->has_linear_damping()) p->set_linear_damping(0.05);
  if (!p->has_angular_damping()) p->set_angular_damping(0.05);
  if (!p->has_contact_erp()) p->set_contact_erp(0.2);
  if (!p->has_split_impulse_depth_cm()) p->set_split_impulse_depth_cm(0.0);
  if (!p->has_contact_stiffness()) p->set_contact_stiffness(0.0);
  if (!p->has_contact_damping()) p->set_contact_damping(0.0);
}

absl::Status Validate(const v1::SimulationParams& p) {
  const struct {
    const char* field;
    double value;
  } finite[] = {{"erp", p.erp()},
                {"restitution", p.restitution()},
                {"collision_margin_cm", p.collision_margin_cm()},
                {"linear_damping", p.linear_damping()},
                {"angular_damping", p.angular_damping()},
                {"contact_erp", p.contact_erp()},
                {"split_impulse_depth_cm", p.split_impulse_depth_cm()},
                {"contact_stiffness", p.contact_stiffness()},
                {"contact_damping", p.contact_damping()}};
  for (const auto& f : finite) {
    if (auto s = CheckParam(std::isfinite(f.value), f.field, f.value, "is not a finite number"); !s.ok()) return s;
  }
  const absl::Status checks[] = {
      CheckParam(p.solver_iterations() >= 1 && p.solver_iterations() <= 1000, "solver_iterations",
            p.solver_iterations(), "must be in 1..1000"),
      CheckParam(p.erp() > 0 && p.erp() <= 1, "erp", p.erp(), "must be in (0, 1]"),
      CheckParam(p.contact_erp() > 0 && p.contact_erp() <= 1, "contact_erp", p.contact_erp(), "must be in (0, 1]"),
      CheckParam(p.split_impulse_depth_cm() >= 0, "split_impulse_depth_cm", p.split_impulse_depth_cm(),
            "must not be negative"),
      CheckParam(p.contact_stiffness() >= 0, "contact_stiffness", p.contact_stiffness(),
            "must not be negative (0: rigid)"),
      CheckParam(p.contact_damping() >= 0, "contact_damping", p.contact_damping(), "must not be negative"),
      CheckParam(p.restitution() >= 0 && p.restitution() <= 1, "restitution", p.restitution(), "must be in [0, 1]"),
      CheckParam(p.collision_margin_cm() > 0 && p.collision_margin_cm() <= 0.5, "collision_margin_cm",
            p.collision_margin_cm(), "must be in (0, 0.5] cm"),
      CheckParam(p.linear_damping() >= 0 && p.linear_damping() <= 1, "linear_damping", p.linear_damping(),
            "must be in [0, 1]"),
      CheckParam(p.angular_damping() >= 0 && p.angular_damping() <= 1, "angular_damping", p.angular_damping(),
            "must be in [0, 1]"),
  };
  for (const auto& s : checks) {
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

void Refine(v1::SimulationParams* p) {
  p->set_solver_iterations(std::min<std::uint32_t>(3 * p->solver_iterations(), 1000));
}

std::string NumericsLabel(const v1::SimulationParams& p) { return absl::StrCat(p.solver_iterations(), "it"); }

}  // namespace

EngineInfo BulletHingeEngine() {
  return {v1::ENGINE_BULLET_HINGE,
          "bullet_hinge",
          "Bullet 3, a rigid body per half and a hinge constraint per joint, sequential impulse",
          &KnobsSet,
          &ClearKnobs,
          &Resolve,
          &Validate,
          &Refine,
          &NumericsLabel};
}

}  // namespace coevo::sim
