// The paper's robots (Figs. 6a, 7a, 8a, 9a), laid out in docs/ROBOT.md.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "model/robot.h"

namespace coevo::model {

struct BuiltinRobotInfo {
  std::string name;
  std::string description;
  int module_count;
};

std::vector<BuiltinRobotInfo> BuiltinRobots();
// NOT_FOUND names the known robots.
absl::StatusOr<Robot> BuiltinRobot(std::string_view name);

}  // namespace coevo::model
