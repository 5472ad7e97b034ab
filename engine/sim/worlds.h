// Building an engine's world: every engine's WorldBuilder, in the libraries that link the engines'
// physics (coevo_sim). The engines' parameter rows are sim/engines.h, which needs none of them.
#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

// Builds the world of the engine `params` names; `params` resolved and valid.
absl::StatusOr<std::unique_ptr<World>> BuildWorld(const model::Robot& robot, const model::Pose& pose,
                                                  const v1::SimulationParams& params,
                                                  const BuildOptions& options = {});

}  // namespace coevo::sim
