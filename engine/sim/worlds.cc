#include "sim/worlds.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "sim/engines.h"
#include "sim/world_table.h"  // generated: COEVO_WORLD_BUILDERS and the engines' headers

namespace coevo::sim {
namespace {

const std::vector<WorldBuilder>& WorldBuilders() {
#define COEVO_WORLD_BUILDER(row) row(),
  static const std::vector<WorldBuilder> rows = {COEVO_WORLD_BUILDERS(COEVO_WORLD_BUILDER)};
#undef COEVO_WORLD_BUILDER
  return rows;
}

}  // namespace

absl::StatusOr<std::unique_ptr<World>> BuildWorld(const model::Robot& robot, const model::Pose& pose,
                                                  const v1::SimulationParams& params, const BuildOptions& options) {
  const EngineInfo* engine = FindEngine(params.engine());
  if (engine != nullptr) {
    for (const WorldBuilder& builder : WorldBuilders()) {
      if (builder.engine == engine->engine) return builder.build(robot, pose, params, options);
    }
  }
  return absl::InvalidArgumentError(absl::StrCat("params.engine: ", params.engine(), " is no engine of this build"));
}

}  // namespace coevo::sim
