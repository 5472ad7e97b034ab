// Robots as `coevo evaluate --robot-file`, specs and Evaluate requests give them: a Configuration
// (fuzz_support.h's encoding) resolved by api::ResolveRobot, which builds and validates the graph
// and its pose (model::RobotFromProto). Its name is also looked up as a built-in robot.
//
// Checks: no crash, leak or undefined behaviour; an error has a documented code and a message; a
// robot that passes comes back the same through RobotToProto and RobotFromProto, and its pose
// has every half, finite.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "api/experiments/experiment_spec.h"
#include "fuzz_support.h"
#include "model/robot.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  v1::Configuration config;
  if (!fuzz::ParseInput(data, size, &config)) return 0;
  const api::SpecLimits limits;  // the service's and coevo run's
  fuzz::CheckError(api::ResolveRobot(config.name().substr(0, 64), nullptr, limits, "").status(), "ResolveRobot(name)");
  auto robot = api::ResolveRobot("", &config, limits, "");
  fuzz::CheckError(robot.status(), "ResolveRobot(configuration)");
  if (!robot.ok()) return 0;

  const v1::Configuration again = model::RobotToProto(*robot);
  fuzz::CheckFinite(again, "configuration");
  auto back = model::RobotFromProto(again);
  fuzz::Check(back.ok(), "a valid robot through RobotToProto is refused: " + back.status().ToString());
  fuzz::Check(fuzz::SameMessage(model::RobotToProto(*back), again),
              "a valid robot changes through RobotToProto and RobotFromProto");

  auto pose = model::ComputePose(*robot);
  fuzz::Check(pose.ok(), "a valid robot has no pose: " + pose.status().ToString());
  fuzz::Check(static_cast<int>(pose->halves.size()) == 2 * robot->module_count(), "a pose without every half");
  for (const auto& half : pose->halves) {
    fuzz::Check(half.matrix().allFinite(), "a pose that is not finite");
  }
  return 0;
}
