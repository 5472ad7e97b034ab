// The configuration graph and its pose (engine/model/robot.h): proto conversion, validation
// (one test per refusal), forward kinematics and the resting pose.
#include "model/robot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <google/protobuf/util/message_differencer.h>

#include "engine/model/test_support.h"
#include "engine/model/tolerances.h"
#include "model/builtin_robots.h"

namespace coevo::model {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::kChain3Text;
using testing::kExact;
using testing::kOpenSquareText;
using testing::kPositionCm;
using testing::kSquareText;
using testing::Parse;
using testing::SetJoints;
using testing::StatusIs;

// Where module m's frame is relative to module 0's, in module 0's axes.
Eigen::Vector3d Offset(const Pose& pose, int m) {
  const Eigen::Isometry3d& zero = pose.half(0, Half::kA);
  return zero.linear().transpose() * (pose.half(m, Half::kA).translation() - zero.translation());
}

bool Near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tolerance) {
  return (a - b).norm() <= tolerance;
}

double MinVertexZ(const Pose& pose) {
  double min_z = std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(pose.halves.size()); ++i) {
    for (const auto& v : HalfVertices(i % 2 == 0 ? Half::kA : Half::kB)) {
      min_z = std::min(min_z, (pose.halves[i] * v).z());
    }
  }
  return min_z;
}

Eigen::Vector3d CentreOfMass(const Pose& pose) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < static_cast<int>(pose.halves.size()); ++i) {
    sum += pose.halves[i] * HalfCentroid(i % 2 == 0 ? Half::kA : Half::kB);
  }
  return sum / static_cast<double>(pose.halves.size());
}

// --- RobotFromProto: what it accepts -----------------------------------------------------

TEST(RobotFromProto, AcceptsTheSquareAndKeepsItsNameModulesAndConnections) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  EXPECT_EQ(robot.name, "square4");
  ASSERT_EQ(robot.module_count(), 4);
  ASSERT_EQ(robot.connections.size(), 4u);
  const Connection& c = robot.connections[1];
  EXPECT_EQ(c.module_a, 1);
  EXPECT_EQ(c.face_a, 2);
  EXPECT_EQ(c.module_b, 2);
  EXPECT_EQ(c.face_b, 5);
  EXPECT_EQ(c.orientation, 0);
}

TEST(RobotFromProto, AnEmptyJointListMeansEveryAngleIsZero) {
  ASSERT_ROBOT_FROM_TEXT(robot, kChain3Text);
  for (const auto& joints : robot.joints) {
    for (double a : joints) EXPECT_EQ(a, 0.0);
  }
}

TEST(RobotFromProto, KeepsSevenJointAnglesInConnectorOrder) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 10, 1, 2, 3, 4, 5, 6 ] }
    modules { id: 1 joint_deg: [ -120, 0, 0, 0, 120, 0, 0 ] }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
  )pb");
  EXPECT_EQ(robot.joints[0], (JointAngles{10, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(robot.joints[1], (JointAngles{-120, 0, 0, 0, 120, 0, 0}));
}

TEST(RobotFromProto, AcceptsASingleModuleWithNoConnections) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(modules { id: 0 })pb");
  EXPECT_EQ(robot.module_count(), 1);
  EXPECT_TRUE(robot.connections.empty());
}

TEST(RobotFromProto, AcceptsJointAnglesOfExactlyPlusAndMinusOneTwenty) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 120, -120, 0, 120, -120, 120, -120 ] }
  )pb");
  EXPECT_EQ(robot.joints[0][0], 120.0);
}

// --- RobotFromProto / ValidateRobot: one test per refusal --------------------------------

TEST(RobotFromProto, RefusesAConnectionToAnUnknownModule) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    connections { module_a: 0 face_a: 1 module_b: 2 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[0].module_b"), HasSubstr("unknown module 2"))));
}

TEST(RobotFromProto, RefusesAModuleIdTooLargeForAnIntWithoutWrappingIt) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    connections { module_a: 4294967295 face_a: 1 module_b: 1 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config), StatusIs(absl::StatusCode::kInvalidArgument,
                                               HasSubstr("connections[0].module_a")));
}

TEST(RobotFromProto, RefusesFaceZero) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 0 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[0].face_b"), HasSubstr("unknown face 0"))));
}

TEST(RobotFromProto, RefusesFaceSeven) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    connections { module_a: 0 face_a: 7 module_b: 1 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[0].face_a"), HasSubstr("unknown face 7"))));
}

TEST(RobotFromProto, RefusesAFaceUsedByTwoConnections) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    modules { id: 2 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
    connections { module_a: 2 face_a: 4 module_b: 0 face_b: 1 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[1]"), HasSubstr("face 1 of module 0"),
                             HasSubstr("already used by connections[0]"))));
}

TEST(RobotFromProto, RefusesAModuleConnectedToItself) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    connections { module_a: 0 face_a: 1 module_b: 0 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[0]"), HasSubstr("connected to itself"))));
}

TEST(RobotFromProto, RefusesAGraphThatIsNotConnected) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    modules { id: 2 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections"),
                             HasSubstr("module 2 is not connected to module 0"))));
}

TEST(RobotFromProto, RefusesAChainThatComesBackOntoItsFirstModule) {
  // 0 (0,0) -> 1 (2,0) -> 2 (2,2) -> 3 (0,2) -> 4 (0,0): module 4 sits where module 0 is.
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    modules { id: 2 }
    modules { id: 3 }
    modules { id: 4 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
    connections { module_a: 1 face_a: 2 module_b: 2 face_b: 5 }
    connections { module_a: 2 face_a: 4 module_b: 3 face_b: 1 }
    connections { module_a: 3 face_a: 5 module_b: 4 face_b: 2 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("pose"), HasSubstr("modules 0 and 4 interpenetrate"))));
}

TEST(RobotFromProto, RefusesInterpenetratingModulesWhateverTheirIds) {
  // The same walk around a square, numbered 0 -> 2 -> 3 -> 4 -> 1: module 1 lands on module 0.
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 1 }
    modules { id: 2 }
    modules { id: 3 }
    modules { id: 4 }
    connections { module_a: 0 face_a: 1 module_b: 2 face_b: 4 }
    connections { module_a: 2 face_a: 2 module_b: 3 face_b: 5 }
    connections { module_a: 3 face_a: 4 module_b: 4 face_b: 1 }
    connections { module_a: 4 face_a: 5 module_b: 1 face_b: 2 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("pose"), HasSubstr("modules 0 and 1 interpenetrate"))));
}

TEST(RobotFromProto, RefusesAChainBentBackOnItselfByAJointAngle) {
  // The open square, with module 0's face-1 connector turned 30 degrees: modules 1..3 swing
  // about the x axis and module 3 presses into module 0, whose face it used to touch.
  auto config = Parse(kOpenSquareText);
  SetJoints(&config, 0, {0, 30, 0, 0, 0, 0, 0});
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("pose"), HasSubstr("modules 0 and 3 interpenetrate"))));
}

TEST(RobotFromProto, RefusesALoopTwistedByAQuarterTurn) {
  auto config = Parse(kSquareText);
  config.mutable_connections(2)->set_orientation(1);
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[2]"), HasSubstr("does not close"))));
}

TEST(RobotFromProto, RefusesALoopTornOpenByAJointAngle) {
  // Module 1's internal joint turns half A (face 2, towards module 2) away from half B (face 4,
  // towards module 0), so the 2-3 connection that closes the loop no longer meets.
  auto config = Parse(kSquareText);
  SetJoints(&config, 1, {20, 0, 0, 0, 0, 0, 0});
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[2]"), HasSubstr("does not close"))));
}

TEST(RobotFromProto, RefusesMoreModulesThanTheLimit) {
  ValidationOptions options;
  options.max_modules = 3;
  EXPECT_THAT(RobotFromProto(Parse(kSquareText), options),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("modules"), HasSubstr("more than the limit of 3"))));
  options.max_modules = 4;
  EXPECT_TRUE(RobotFromProto(Parse(kSquareText), options).ok());
}

TEST(RobotFromProto, RefusesAJointAngleAboveOneTwenty) {
  auto config = Parse(kChain3Text);
  SetJoints(&config, 2, {0, 0, 0, 120.5, 0, 0, 0});
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("modules[2].joint_deg[3]"), HasSubstr("[-120, 120]"))));
}

TEST(RobotFromProto, RefusesAJointAngleBelowMinusOneTwenty) {
  auto config = Parse(kChain3Text);
  SetJoints(&config, 1, {-121, 0, 0, 0, 0, 0, 0});
  EXPECT_THAT(RobotFromProto(config), StatusIs(absl::StatusCode::kInvalidArgument,
                                               HasSubstr("modules[1].joint_deg[0]")));
}

TEST(RobotFromProto, RefusesANaNJointAngle) {
  auto config = Parse(kChain3Text);
  SetJoints(&config, 0, {0, 0, 0, 0, 0, std::nan(""), 0});
  EXPECT_THAT(RobotFromProto(config), StatusIs(absl::StatusCode::kInvalidArgument,
                                               HasSubstr("modules[0].joint_deg[5]")));
}

TEST(RobotFromProto, RefusesAnInfiniteJointAngle) {
  auto config = Parse(kChain3Text);
  SetJoints(&config, 0, {0, 0, 0, 0, 0, 0, -std::numeric_limits<double>::infinity()});
  EXPECT_THAT(RobotFromProto(config), StatusIs(absl::StatusCode::kInvalidArgument,
                                               HasSubstr("modules[0].joint_deg[6]")));
}

TEST(RobotFromProto, RefusesModuleIdsOutOfOrder) {
  const auto config = Parse(R"pb(
    modules { id: 0 }
    modules { id: 2 }
    modules { id: 1 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
    connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("modules[1].id"), HasSubstr("expected 1, got 2"))));
}

TEST(RobotFromProto, RefusesAJointListThatIsNeitherEmptyNorSeven) {
  const auto config = Parse(R"pb(
    modules { id: 0 joint_deg: [ 0, 0, 0 ] }
  )pb");
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("modules[0].joint_deg"), HasSubstr("got 3"))));
}

TEST(RobotFromProto, RefusesAnOrientationAboveThree) {
  auto config = Parse(kChain3Text);
  config.mutable_connections(1)->set_orientation(4);
  EXPECT_THAT(RobotFromProto(config),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("connections[1].orientation"), HasSubstr("0..3"))));
}

TEST(RobotFromProto, RefusesAConfigurationWithoutModules) {
  EXPECT_THAT(RobotFromProto(v1::Configuration()),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("modules")));
}

TEST(ValidateRobot, AcceptsTheSquare) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  EXPECT_TRUE(ValidateRobot(robot).ok());
}

TEST(ValidateRobot, RefusesMoreModulesThanTheLimit) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  ValidationOptions options;
  options.max_modules = 2;
  EXPECT_THAT(ValidateRobot(robot, options),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("modules: 4 modules")));
}

TEST(ValidateRobot, RefusesAnAngleSetOutOfRangeAfterConversion) {
  ASSERT_ROBOT_FROM_TEXT(robot, kChain3Text);
  Robot bent = robot;
  bent.joints[1][2] = 130;
  EXPECT_THAT(ValidateRobot(bent), StatusIs(absl::StatusCode::kInvalidArgument,
                                            HasSubstr("modules[1].joint_deg[2]")));
}

TEST(ValidateRobot, RefusesANegativeModuleInAConnection) {
  ASSERT_ROBOT_FROM_TEXT(robot, kChain3Text);
  Robot broken = robot;
  broken.connections[0].module_b = -1;
  EXPECT_THAT(ValidateRobot(broken), StatusIs(absl::StatusCode::kInvalidArgument,
                                              HasSubstr("connections[0].module_b")));
}

// --- Proto round trip ----------------------------------------------------------------------

TEST(RobotToProto, RoundTripsThroughRobotFromProto) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    name: "bent"
    modules { id: 0 joint_deg: [ 15, 90, 0, 0, 0, 0, -33.25 ] }
    modules { id: 1 joint_deg: [ -40, 0, 0, 0, 12.5, 0, 0 ] }
    modules { id: 2 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 orientation: 1 }
    connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 orientation: 3 }
  )pb");
  const v1::Configuration proto = RobotToProto(robot);
  auto again = RobotFromProto(proto);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->name, "bent");
  EXPECT_EQ(again->joints, robot.joints);
  ASSERT_EQ(again->connections.size(), robot.connections.size());
  for (size_t i = 0; i < robot.connections.size(); ++i) {
    const Connection &a = again->connections[i], &b = robot.connections[i];
    EXPECT_EQ(std::tie(a.module_a, a.face_a, a.module_b, a.face_b, a.orientation),
              std::tie(b.module_a, b.face_a, b.module_b, b.face_b, b.orientation))
        << i;
  }
  // And the proto survives a second trip unchanged.
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(RobotToProto(*again), proto))
      << RobotToProto(*again).DebugString() << "\nvs\n"
      << proto.DebugString();
}

TEST(RobotToProto, WritesIdsInOrderAndAllSevenAnglesOfEveryModule) {
  ASSERT_ROBOT_FROM_TEXT(robot, kChain3Text);
  const v1::Configuration proto = RobotToProto(robot);
  ASSERT_EQ(proto.modules_size(), 3);
  for (int m = 0; m < 3; ++m) {
    EXPECT_EQ(proto.modules(m).id(), static_cast<uint32_t>(m));
    EXPECT_EQ(proto.modules(m).joint_deg_size(), 7);
  }
  EXPECT_EQ(proto.name(), "chain3");
}

// --- Accessors ------------------------------------------------------------------------------

TEST(Robot, ConnectionAtFindsTheConnectionFromEitherSideAndMinusOneForAFreeFace) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  EXPECT_EQ(robot.ConnectionAt(0, 1), 0);
  EXPECT_EQ(robot.ConnectionAt(1, 4), 0);
  EXPECT_EQ(robot.ConnectionAt(0, 2), 3);
  EXPECT_EQ(robot.ConnectionAt(0, 3), -1);
  EXPECT_EQ(robot.ConnectionAt(2, 1), -1);
}

TEST(Robot, ConnectedFaceCountCountsEachConnectionOfTheModule) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  EXPECT_EQ(chain.ConnectedFaceCount(0), 1);
  EXPECT_EQ(chain.ConnectedFaceCount(1), 2);
  EXPECT_EQ(chain.ConnectedFaceCount(2), 1);
}

TEST(Robot, OtherSideNamesTheModuleAndFaceAcrossTheConnection) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  EXPECT_EQ(robot.OtherSide(1, 1), std::make_pair(2, 5));
  EXPECT_EQ(robot.OtherSide(1, 2), std::make_pair(1, 2));
}

TEST(Neighbours, ListsTheDirectlyConnectedModulesOfEachModule) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  const auto n = Neighbours(robot);
  ASSERT_EQ(n.size(), 4u);
  EXPECT_THAT(n[0], ::testing::UnorderedElementsAre(1, 3));
  EXPECT_THAT(n[2], ::testing::UnorderedElementsAre(1, 3));
}

TEST(ConnectionAngleDeg, IsBothConnectorAnglesPlusTheQuarterTurns) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 0, 10, 0, 0, 0, 0, 0 ] }
    modules { id: 1 joint_deg: [ 0, 0, 0, 0, 25, 0, 0 ] }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 orientation: 2 }
  )pb");
  EXPECT_DOUBLE_EQ(ConnectionAngleDeg(robot, robot.connections[0]), 10 + 25 + 180);
}

TEST(Mating, FlipsTheNormalAndIsItsOwnInverseSoEitherSideSeesTheSameRelation) {
  for (double angle : {0.0, 35.0, 90.0, -120.0, 270.0}) {
    SCOPED_TRACE(angle);
    const Eigen::Isometry3d m = Mating(angle);
    EXPECT_TRUE(Near(m.linear() * Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), kExact));
    EXPECT_TRUE((m * m).matrix().isApprox(Eigen::Matrix4d::Identity(), kExact));
    EXPECT_TRUE(Near(m.translation(), Eigen::Vector3d::Zero(), kExact));
  }
}

// --- ComputePose -----------------------------------------------------------------------------

TEST(ComputePose, PlacesWorm5ModulesTwoCentimetresApartAlongX) {
  auto worm = BuiltinRobot("worm5");
  ASSERT_TRUE(worm.ok()) << worm.status();
  auto pose = ComputePose(*worm);
  ASSERT_TRUE(pose.ok()) << pose.status();
  ASSERT_EQ(pose->halves.size(), 10u);
  for (int m = 1; m < 5; ++m) {
    const Eigen::Vector3d step =
        pose->half(m, Half::kA).translation() - pose->half(m - 1, Half::kA).translation();
    EXPECT_TRUE(Near(step, Eigen::Vector3d(2, 0, 0), kPositionCm)) << m << ": " << step.transpose();
  }
}

TEST(ComputePose, PlacesTheSquaresModulesAtTheCornersOfATwoCentimetreSquare) {
  ASSERT_ROBOT_FROM_TEXT(robot, kSquareText);
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(Near(Offset(*pose, 1), Eigen::Vector3d(2, 0, 0), kPositionCm));
  EXPECT_TRUE(Near(Offset(*pose, 2), Eigen::Vector3d(2, 2, 0), kPositionCm));
  EXPECT_TRUE(Near(Offset(*pose, 3), Eigen::Vector3d(0, 2, 0), kPositionCm));
}

TEST(ComputePose, RestsTheRobotOnTheGroundWithItsCentreOfMassAboveTheOrigin) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 30, 45, 0, 0, 0, 0, 0 ] }
    modules { id: 1 joint_deg: [ -60, 0, 0, 0, 0, 0, 0 ] }
    modules { id: 2 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
    connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_NEAR(MinVertexZ(*pose), 0.0, kExact);
  const Eigen::Vector3d com = CentreOfMass(*pose);
  EXPECT_NEAR(com.x(), 0.0, kExact);
  EXPECT_NEAR(com.y(), 0.0, kExact);
  EXPECT_GT(com.z(), 0.0);
}

TEST(ComputePose, KeepsModuleZerosAxesAsTheWorldAxes) {
  ASSERT_ROBOT_FROM_TEXT(robot, kChain3Text);
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(pose->half(0, Half::kA).linear().isApprox(Eigen::Matrix3d::Identity(), kExact));
}

TEST(ComputePose, PutsHalfBAtTheInternalAngleAboutTheDiagonal) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 50, 0, 0, 0, 0, 0, 0 ] }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  const Eigen::Isometry3d relative = pose->half(0, Half::kA).inverse() * pose->half(0, Half::kB);
  EXPECT_TRUE(relative.matrix().isApprox(HalfBRotation(50).matrix(), kExact));
}

TEST(ComputePose, TurningTheInternalJointByOneTwentySwingsTheNextModuleFromXToZ) {
  // Module 1 hangs from module 0 by face 4 (half B), and carries module 2 on face 1 (half A).
  // Half A turns by -120 degrees about the diagonal relative to half B, which takes +X to +Z.
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 }
    modules { id: 1 joint_deg: [ 120, 0, 0, 0, 0, 0, 0 ] }
    modules { id: 2 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
    connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(Near(Offset(*pose, 1), Eigen::Vector3d(2, 0, 0), kPositionCm));
  EXPECT_TRUE(Near(Offset(*pose, 2), Eigen::Vector3d(2, 0, 2), kPositionCm))
      << Offset(*pose, 2).transpose();
}

TEST(ComputePose, TurningAFaceConnectorSpinsWhatIsAttachedAboutTheFaceNormal) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 0, 90, 0, 0, 0, 0, 0 ] }
    modules { id: 1 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(Near(Offset(*pose, 1), Eigen::Vector3d(2, 0, 0), kPositionCm));
  // A right-handed quarter turn about +X takes module 1's +Y face to +Z.
  const Eigen::Matrix3d r1 = pose->half(0, Half::kA).linear().transpose() *
                             pose->half(1, Half::kA).linear();
  EXPECT_TRUE(Near(r1 * FaceNormal(2), FaceNormal(3), kExact)) << (r1 * FaceNormal(2)).transpose();
}

TEST(ComputePose, OrientationOneTurnsTheChildAQuarterTurnAboutTheSharedNormal) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 }
    modules { id: 1 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 orientation: 1 }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  const Eigen::Matrix3d r1 = pose->half(0, Half::kA).linear().transpose() *
                             pose->half(1, Half::kA).linear();
  EXPECT_TRUE(Near(r1 * FaceNormal(2), FaceNormal(3), kExact)) << (r1 * FaceNormal(2)).transpose();
  EXPECT_TRUE(Near(r1 * FaceNormal(1), FaceNormal(1), kExact));
}

TEST(ComputePose, ConnectedFacesCoincideWithOppositeNormals) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 30, 45, 0, 0, 0, 0, 0 ] }
    modules { id: 1 joint_deg: [ -60, 0, 10, 0, -20, 0, 0 ] }
    modules { id: 2 }
    modules { id: 3 }
    connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 orientation: 3 }
    connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 orientation: 2 }
    connections { module_a: 3 face_a: 6 module_b: 2 face_b: 3 orientation: 1 }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  for (const Connection& c : robot.connections) {
    const Eigen::Isometry3d a = ConnectorFrame(robot, *pose, c.module_a, c.face_a);
    const Eigen::Isometry3d b = ConnectorFrame(robot, *pose, c.module_b, c.face_b);
    EXPECT_TRUE(Near(a.translation(), b.translation(), kPositionCm));
    EXPECT_TRUE(Near(a.linear().col(2), -b.linear().col(2), kExact));
  }
}

TEST(ComputePose, RefusesAGraphWithAnUnreachableModule) {
  Robot robot;
  robot.joints.resize(2);
  EXPECT_THAT(ComputePose(robot),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("module 1 is not connected")));
}

TEST(ConnectorFrame, IsTheFaceFrameTurnedByTheConnectorAngleAboutTheNormal) {
  ASSERT_ROBOT_FROM_TEXT(robot, R"pb(
    modules { id: 0 joint_deg: [ 0, 0, 0, 0, 0, 0, 30 ] }
  )pb");
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  const Eigen::Isometry3d frame = ConnectorFrame(robot, *pose, 0, 6);
  const Eigen::Isometry3d face = pose->half(0, Half::kB) * FaceFrame(6);
  EXPECT_TRUE(Near(frame.translation(), face.translation(), kExact));
  EXPECT_TRUE(Near(frame.linear().col(2), face.linear().col(2), kExact));
  EXPECT_NEAR(frame.linear().col(0).dot(face.linear().col(0)), std::cos(DegToRad(30)), kExact);
  EXPECT_NEAR(frame.linear().col(0).dot(face.linear().col(1)), std::sin(DegToRad(30)), kExact);
}

// --- FindInterpenetration --------------------------------------------------------------------

TEST(FindInterpenetration, IsEmptyForTouchingButUnconnectedModules) {
  ASSERT_ROBOT_FROM_TEXT(robot, kOpenSquareText);  // modules 0 and 3 touch face to face
  auto pose = ComputePose(robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_EQ(FindInterpenetration(robot, *pose, testing::kOverlapCm), "");
}

TEST(FindInterpenetration, NamesTheFirstPairOfModulesThatInterpenetrate) {
  ASSERT_ROBOT_FROM_TEXT(robot, kOpenSquareText);
  Robot bent = robot;
  bent.joints[0][1] = 30;
  auto pose = ComputePose(bent);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_EQ(FindInterpenetration(bent, *pose, testing::kOverlapCm),
            "modules 0 and 3 interpenetrate");
}

}  // namespace
}  // namespace coevo::model
