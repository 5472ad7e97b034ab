// The paper's robots (engine/model/builtin_robots.h).
#include "model/builtin_robots.h"

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/model/test_support.h"
#include "engine/model/tolerances.h"

namespace coevo::model {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::kExact;
using testing::kPositionCm;
using testing::StatusIs;

const std::map<std::string, int>& ExpectedCounts() {
  static const auto* counts = new std::map<std::string, int>{
      {"worm5", 5}, {"linear7", 7}, {"quadruped16", 16}, {"spider17", 17}};
  return *counts;
}

Robot Builtin(const std::string& name) {
  auto robot = BuiltinRobot(name);
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? *std::move(robot) : Robot{};
}

double ModuleMinZ(const Pose& pose, int m) {
  double min_z = std::numeric_limits<double>::infinity();
  for (Half h : {Half::kA, Half::kB}) {
    for (const auto& v : HalfVertices(h)) min_z = std::min(min_z, (pose.half(m, h) * v).z());
  }
  return min_z;
}

// The modules with a vertex on the ground.
std::set<int> GroundedModules(const Robot& robot, const Pose& pose) {
  std::set<int> grounded;
  for (int m = 0; m < robot.module_count(); ++m) {
    if (ModuleMinZ(pose, m) <= kPositionCm) grounded.insert(m);
  }
  return grounded;
}

// The ends of the legs: modules with a single connection.
std::set<int> LegEnds(const Robot& robot) {
  std::set<int> ends;
  for (int m = 0; m < robot.module_count(); ++m) {
    if (robot.ConnectedFaceCount(m) == 1) ends.insert(m);
  }
  return ends;
}

TEST(BuiltinRobots, AreWorm5Linear7Quadruped16AndSpider17WithTheirModuleCounts) {
  std::vector<std::string> names;
  for (const auto& info : BuiltinRobots()) {
    names.push_back(info.name);
    ASSERT_EQ(ExpectedCounts().count(info.name), 1u) << info.name;
    EXPECT_EQ(info.module_count, ExpectedCounts().at(info.name)) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
  }
  EXPECT_THAT(names, ElementsAre("worm5", "linear7", "quadruped16", "spider17"));
}

TEST(BuiltinRobot, EachHasTheAdvertisedModuleCountAndItsOwnName) {
  for (const auto& [name, count] : ExpectedCounts()) {
    const Robot robot = Builtin(name);
    EXPECT_EQ(robot.module_count(), count) << name;
    EXPECT_EQ(robot.name, name);
  }
}

TEST(BuiltinRobot, EachValidates) {
  for (const auto& info : BuiltinRobots()) {
    EXPECT_TRUE(ValidateRobot(Builtin(info.name)).ok()) << info.name << ": "
                                                        << ValidateRobot(Builtin(info.name));
  }
}

TEST(BuiltinRobot, EachSurvivesTheProtoRoundTrip) {
  for (const auto& info : BuiltinRobots()) {
    const Robot robot = Builtin(info.name);
    auto again = RobotFromProto(RobotToProto(robot));
    ASSERT_TRUE(again.ok()) << info.name << ": " << again.status();
    EXPECT_EQ(again->joints, robot.joints) << info.name;
    EXPECT_EQ(again->connections.size(), robot.connections.size()) << info.name;
  }
}

TEST(BuiltinRobot, EachGraphIsATreeWithOneConnectionFewerThanModules) {
  for (const auto& info : BuiltinRobots()) {
    const Robot robot = Builtin(info.name);
    EXPECT_EQ(static_cast<int>(robot.connections.size()), robot.module_count() - 1) << info.name;
    // Connected (with n - 1 edges, that makes it a tree): every module reachable from 0.
    const auto neighbours = Neighbours(robot);
    std::vector<bool> seen(robot.module_count(), false);
    std::vector<int> stack = {0};
    seen[0] = true;
    int reached = 1;
    while (!stack.empty()) {
      const int m = stack.back();
      stack.pop_back();
      for (int x : neighbours[m]) {
        if (!seen[x]) {
          seen[x] = true;
          ++reached;
          stack.push_back(x);
        }
      }
    }
    EXPECT_EQ(reached, robot.module_count()) << info.name;
  }
}

TEST(BuiltinRobot, EachStartsWithEveryJointAtZero) {
  for (const auto& info : BuiltinRobots()) {
    for (const auto& joints : Builtin(info.name).joints) {
      for (double a : joints) EXPECT_EQ(a, 0.0) << info.name;
    }
  }
}

TEST(BuiltinRobot, AnUnknownNameIsNotFoundAndTheMessageListsTheKnownNames) {
  EXPECT_THAT(BuiltinRobot("snake9"),
              StatusIs(absl::StatusCode::kNotFound,
                       AllOf(HasSubstr("snake9"), HasSubstr("worm5"), HasSubstr("linear7"),
                             HasSubstr("quadruped16"), HasSubstr("spider17"))));
  EXPECT_THAT(BuiltinRobot(""), StatusIs(absl::StatusCode::kNotFound, HasSubstr("worm5")));
  EXPECT_THAT(BuiltinRobot("Worm5"), StatusIs(absl::StatusCode::kNotFound, HasSubstr("worm5")));
}

TEST(BuiltinRobot, Worm5IsAStraightChainAlongX) {
  const Robot worm = Builtin("worm5");
  auto pose = ComputePose(worm);
  ASSERT_TRUE(pose.ok()) << pose.status();
  for (int m = 1; m < 5; ++m) {
    const Eigen::Vector3d step =
        pose->half(m, Half::kA).translation() - pose->half(m - 1, Half::kA).translation();
    EXPECT_TRUE((step - Eigen::Vector3d(2, 0, 0)).norm() <= kPositionCm) << m;
  }
  // Lying on the ground: every module touches it.
  EXPECT_EQ(GroundedModules(worm, *pose).size(), 5u);
}

TEST(BuiltinRobot, Linear7IsAStraightChainWhoseModulesTurnAQuarterTurnEach) {
  const Robot linear = Builtin("linear7");
  auto pose = ComputePose(linear);
  ASSERT_TRUE(pose.ok()) << pose.status();
  for (int m = 1; m < 7; ++m) {
    SCOPED_TRACE(m);
    const Eigen::Isometry3d& previous = pose->half(m - 1, Half::kA);
    const Eigen::Isometry3d& current = pose->half(m, Half::kA);
    const Eigen::Vector3d step = current.translation() - previous.translation();
    EXPECT_TRUE((step - Eigen::Vector3d(2, 0, 0)).norm() <= kPositionCm) << step.transpose();
    // A right-handed quarter turn about the chain axis (x): +Y of the previous module is +Z.
    const Eigen::Matrix3d relative = previous.linear().transpose() * current.linear();
    EXPECT_NEAR((relative * Eigen::Vector3d::UnitY()).z(), 1.0, kExact);
    EXPECT_NEAR((relative * Eigen::Vector3d::UnitX()).x(), 1.0, kExact);
  }
}

TEST(BuiltinRobot, Quadruped16StandsOnItsFourLegEnds) {
  const Robot quadruped = Builtin("quadruped16");
  auto pose = ComputePose(quadruped);
  ASSERT_TRUE(pose.ok()) << pose.status();
  const std::set<int> ends = LegEnds(quadruped);
  EXPECT_EQ(ends.size(), 4u);
  EXPECT_EQ(GroundedModules(quadruped, *pose), ends);
  // The body is two modules (4 cm) above the ground.
  for (int body = 0; body < 4; ++body) {
    EXPECT_NEAR(ModuleMinZ(*pose, body), 4.0, kPositionCm) << body;
  }
}

TEST(BuiltinRobot, Spider17StandsOnItsFourLegEnds) {
  const Robot spider = Builtin("spider17");
  auto pose = ComputePose(spider);
  ASSERT_TRUE(pose.ok()) << pose.status();
  const std::set<int> ends = LegEnds(spider);
  EXPECT_EQ(ends.size(), 4u);
  EXPECT_EQ(GroundedModules(spider, *pose), ends);
  EXPECT_EQ(spider.ConnectedFaceCount(0), 4);  // the central module
  EXPECT_NEAR(ModuleMinZ(*pose, 0), 4.0, kPositionCm);
}

TEST(BuiltinRobot, TheLeggedRobotsStandWithTheirCentreOfMassInsideTheirFeet) {
  for (const char* name : {"quadruped16", "spider17"}) {
    SCOPED_TRACE(name);
    const Robot robot = Builtin(name);
    auto pose = ComputePose(robot);
    ASSERT_TRUE(pose.ok()) << pose.status();
    // The centre of mass is above the origin (ComputePose); the feet surround it.
    double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x;
    double min_y = min_x, max_y = -min_x;
    for (int m : LegEnds(robot)) {
      const Eigen::Vector3d c = pose->half(m, Half::kA).translation();
      min_x = std::min(min_x, c.x());
      max_x = std::max(max_x, c.x());
      min_y = std::min(min_y, c.y());
      max_y = std::max(max_y, c.y());
    }
    EXPECT_LT(min_x, 0);
    EXPECT_GT(max_x, 0);
    EXPECT_LT(min_y, 0);
    EXPECT_GT(max_y, 0);
  }
}

}  // namespace
}  // namespace coevo::model
