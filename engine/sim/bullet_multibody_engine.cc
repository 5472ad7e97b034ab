// The engine table's row of the btMultiBody world: it takes the Bullet hinge world's knobs, their
// defaults, checks and check physics (three times the iterations), so its row borrows them.
#include "sim/bullet_hinge_world.h"
#include "sim/bullet_multibody_world.h"

namespace coevo::sim {
namespace {

std::vector<std::string> NoOwnKnobs(const v1::SimulationParams&) { return {}; }
void NothingToClear(v1::SimulationParams*) {}

}  // namespace

EngineInfo BulletMultibodyEngine() {
  const EngineInfo hinge = BulletHingeEngine();
  EngineInfo row{v1::ENGINE_BULLET_MULTIBODY,
                 "bullet_multibody",
                 "Bullet 3, the robot as one btMultiBody (reduced coordinates), sequential impulse",
                 &NoOwnKnobs,
                 &NothingToClear,
                 hinge.resolve,
                 hinge.validate,
                 hinge.refine,
                 hinge.numerics_label};
  row.knobs_of = v1::ENGINE_BULLET_HINGE;
  return row;
}

}  // namespace coevo::sim
