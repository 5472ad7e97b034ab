// Motion sequences (engine/model/motion.h): every reconfiguration rule, applied and skipped,
// the order of application, determinism, and the genome errors.
#include "model/motion.h"

#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/model/test_support.h"
#include "engine/model/tolerances.h"
#include "model/random.h"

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
using testing::ParseText;
using testing::SetJoints;
using testing::StatusIs;

v1::MotionSequence Motions(const std::string& text) {
  v1::MotionSequence motions;
  EXPECT_TRUE(ParseText(text, &motions));
  return motions;
}

// Applies `motions_text` to `base`, asserting that the genome is accepted.
#define ASSERT_APPLY(result, base, motions_text)                       \
  auto result##_or = ApplyMotionSequence(base, Motions(motions_text)); \
  ASSERT_TRUE(result##_or.ok()) << result##_or.status();               \
  const ReconfigurationResult result = *std::move(result##_or)

std::vector<std::tuple<int, int, int, int, int>> Edges(const Robot& robot) {
  std::vector<std::tuple<int, int, int, int, int>> edges;
  for (const auto& c : robot.connections) {
    edges.emplace_back(c.module_a, c.face_a, c.module_b, c.face_b, c.orientation);
  }
  return edges;
}

bool SamePose(const Pose& a, const Pose& b, double tolerance) {
  if (a.halves.size() != b.halves.size()) return false;
  for (size_t i = 0; i < a.halves.size(); ++i) {
    if ((a.halves[i].matrix() - b.halves[i].matrix()).norm() > tolerance) return false;
  }
  return true;
}

void ExpectApplied(const ReconfigurationResult& result, int index) {
  ASSERT_LT(index, static_cast<int>(result.outcomes.size()));
  const v1::ActionOutcome& outcome = result.outcomes[index];
  EXPECT_EQ(outcome.index(), static_cast<uint32_t>(index));
  EXPECT_TRUE(outcome.applied()) << "action " << index << " skipped by " << outcome.skipped_rule()
                                 << ": " << outcome.detail();
  EXPECT_EQ(outcome.skipped_rule(), "");
}

void ExpectSkipped(const ReconfigurationResult& result, int index, const std::string& rule) {
  ASSERT_LT(index, static_cast<int>(result.outcomes.size()));
  const v1::ActionOutcome& outcome = result.outcomes[index];
  EXPECT_EQ(outcome.index(), static_cast<uint32_t>(index));
  EXPECT_FALSE(outcome.applied()) << "action " << index << " was applied";
  EXPECT_EQ(outcome.skipped_rule(), rule) << outcome.detail();
  EXPECT_NE(outcome.detail(), "") << "a skip explains itself";
}

// --- ROTATE ----------------------------------------------------------------------------------

TEST(MotionSequence, RotateOfTheInternalJointIsAppliedAndSetsTheAngle) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain,
               R"pb(actions { code: ROTATE module: 1 connector: 0 angle_deg: 45 })pb");
  ExpectApplied(result, 0);
  EXPECT_EQ(result.robot.joints[1][0], 45.0);
  EXPECT_EQ(result.applied, 1);
  EXPECT_EQ(result.skipped, 0);
  // The result's pose is the pose of the new angles.
  auto pose = ComputePose(result.robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(SamePose(result.pose, *pose, kPositionCm));
  auto before = ComputePose(chain);
  ASSERT_TRUE(before.ok()) << before.status();
  EXPECT_FALSE(SamePose(result.pose, *before, kPositionCm));
}

TEST(MotionSequence, RotateSetsTheJointToTheAngleRatherThanAddingToIt) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain, R"pb(
    actions { code: ROTATE module: 1 connector: 0 angle_deg: 30 }
    actions { code: ROTATE module: 1 connector: 0 angle_deg: 30 }
    actions { code: ROTATE module: 2 connector: 0 angle_deg: -120 }
  )pb");
  EXPECT_EQ(result.robot.joints[1][0], 30.0);
  EXPECT_EQ(result.robot.joints[2][0], -120.0);
  EXPECT_EQ(result.applied, 3);
}

TEST(MotionSequence, RotateOfAConnectedFaceConnectorIsApplied) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain, R"pb(
    actions { code: ROTATE module: 0 connector: 1 angle_deg: 90 }
    actions { code: ROTATE module: 2 connector: 4 angle_deg: -37.5 }
  )pb");
  ExpectApplied(result, 0);
  ExpectApplied(result, 1);
  EXPECT_EQ(result.robot.joints[0][1], 90.0);
  EXPECT_EQ(result.robot.joints[2][4], -37.5);
}

TEST(MotionSequence, RotateOfAFreeFaceConnectorIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain,
               R"pb(actions { code: ROTATE module: 0 connector: 2 angle_deg: 60 })pb");
  ExpectSkipped(result, 0, rule::kFaceNotConnected);
  EXPECT_EQ(result.robot.joints[0][2], 0.0);
}

TEST(MotionSequence, RotateThatMakesModulesInterpenetrateIsSkippedAndLeavesTheAngleUnchanged) {
  // In the open square, turning module 0's face-1 connector swings modules 1..3 about the x
  // axis. At 90 degrees module 3 lands on top of module 0 (face to face); at 60 it is halfway
  // and its edge cuts into module 0.
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(
    actions { code: ROTATE module: 0 connector: 1 angle_deg: 90 }
    actions { code: ROTATE module: 0 connector: 1 angle_deg: 60 }
  )pb");
  ExpectApplied(result, 0);
  ExpectSkipped(result, 1, rule::kInterpenetration);
  EXPECT_THAT(result.outcomes[1].detail(), HasSubstr("modules 0 and 3"));
  EXPECT_EQ(result.robot.joints[0][1], 90.0);
  // The pose is still the pose at 90 degrees.
  Robot at90 = open;
  at90.joints[0][1] = 90;
  auto pose = ComputePose(at90);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(SamePose(result.pose, *pose, kPositionCm));
}

TEST(MotionSequence, RotateThatTearsALoopIsSkippedAndLeavesTheAngleUnchanged) {
  // Module 1's internal joint turns half A (face 2, to module 2) against half B (face 4, to
  // module 0): the 2-3 connection would no longer meet.
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(
    actions { code: ROTATE module: 1 connector: 0 angle_deg: 20 }
    actions { code: ROTATE module: 0 connector: 1 angle_deg: 30 }
  )pb");
  ExpectSkipped(result, 0, rule::kLoopBroken);
  ExpectSkipped(result, 1, rule::kLoopBroken);
  EXPECT_THAT(result.outcomes[0].detail(), HasSubstr("does not close"));
  EXPECT_EQ(result.robot.joints[1][0], 0.0);
  EXPECT_EQ(result.robot.joints[0][1], 0.0);
  EXPECT_EQ(result.skipped, 2);
}

TEST(MotionSequence, RotateThatMovesNothingInTheLoopIsApplied) {
  // Both of module 0's connections are on half A (faces 1 and 2), so its internal joint only
  // turns its own half B.
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square,
               R"pb(actions { code: ROTATE module: 0 connector: 0 angle_deg: 120 })pb");
  ExpectApplied(result, 0);
  EXPECT_EQ(result.robot.joints[0][0], 120.0);
}

// --- DISCONNECT ------------------------------------------------------------------------------

TEST(MotionSequence, DisconnectThatWouldSplitTheRobotIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain, R"pb(
    actions { code: DISCONNECT module: 0 connector: 1 }
    actions { code: DISCONNECT module: 2 connector: 4 }
  )pb");
  ExpectSkipped(result, 0, rule::kWouldSplit);
  ExpectSkipped(result, 1, rule::kWouldSplit);
  EXPECT_EQ(Edges(result.robot), Edges(chain));
}

TEST(MotionSequence, DisconnectOfALoopEdgeIsAppliedAndLeavesThePoseAlone) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(actions { code: DISCONNECT module: 3 connector: 5 })pb");
  ExpectApplied(result, 0);
  ASSERT_EQ(result.robot.connections.size(), 3u);
  EXPECT_EQ(result.robot.ConnectionAt(3, 5), -1);
  EXPECT_EQ(result.robot.ConnectionAt(0, 2), -1);
  EXPECT_TRUE(ValidateRobot(result.robot).ok());
  auto before = ComputePose(square);
  ASSERT_TRUE(before.ok()) << before.status();
  EXPECT_TRUE(SamePose(result.pose, *before, kExact));
}

TEST(MotionSequence, DisconnectWorksFromEitherSideOfTheConnection) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(actions { code: DISCONNECT module: 0 connector: 2 })pb");
  ExpectApplied(result, 0);
  EXPECT_EQ(result.robot.ConnectionAt(3, 5), -1);
}

TEST(MotionSequence, DisconnectOfConnectorZeroIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(actions { code: DISCONNECT module: 0 connector: 0 })pb");
  ExpectSkipped(result, 0, rule::kInternalConnector);
  EXPECT_EQ(result.robot.connections.size(), 4u);
}

TEST(MotionSequence, DisconnectOfAFreeFaceIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(actions { code: DISCONNECT module: 0 connector: 3 })pb");
  ExpectSkipped(result, 0, rule::kFaceNotConnected);
  EXPECT_EQ(result.robot.connections.size(), 4u);
}

// --- CONNECT ---------------------------------------------------------------------------------

TEST(MotionSequence, ConnectOfConnectorZeroIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(actions { code: CONNECT module: 3 connector: 0 })pb");
  ExpectSkipped(result, 0, rule::kInternalConnector);
  EXPECT_EQ(result.robot.connections.size(), 3u);
}

TEST(MotionSequence, ConnectOfAFaceAlreadyConnectedIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(actions { code: CONNECT module: 1 connector: 2 })pb");
  ExpectSkipped(result, 0, rule::kFaceInUse);
  EXPECT_EQ(result.robot.connections.size(), 3u);
}

TEST(MotionSequence, ConnectWhereNoFreeFaceCoincidesIsSkipped) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  ASSERT_APPLY(result, chain, R"pb(
    actions { code: CONNECT module: 0 connector: 2 }
    actions { code: CONNECT module: 2 connector: 1 }
  )pb");
  ExpectSkipped(result, 0, rule::kNoCoincidentFace);
  ExpectSkipped(result, 1, rule::kNoCoincidentFace);
  EXPECT_EQ(result.robot.connections.size(), 2u);
}

TEST(MotionSequence, ConnectJoinsTwoFreeFacesThatCoincide) {
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(actions { code: CONNECT module: 3 connector: 5 })pb");
  ExpectApplied(result, 0);
  ASSERT_EQ(result.robot.connections.size(), 4u);
  const Connection& added = result.robot.connections.back();
  EXPECT_EQ(added.module_a, 3);
  EXPECT_EQ(added.face_a, 5);
  EXPECT_EQ(added.module_b, 0);
  EXPECT_EQ(added.face_b, 2);
  EXPECT_EQ(added.orientation, 0);
  EXPECT_TRUE(ComputePose(result.robot).ok()) << ComputePose(result.robot).status();
  EXPECT_TRUE(ValidateRobot(result.robot).ok()) << ValidateRobot(result.robot);
}

TEST(MotionSequence, ConnectWorksFromEitherOfTheTwoFaces) {
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(actions { code: CONNECT module: 0 connector: 2 })pb");
  ExpectApplied(result, 0);
  ASSERT_EQ(result.robot.connections.size(), 4u);
  const Connection& added = result.robot.connections.back();
  EXPECT_EQ(std::tie(added.module_a, added.face_a, added.module_b, added.face_b),
            std::make_tuple(0, 2, 3, 5));
}

TEST(MotionSequence, ConnectFindsWhicheverFaceOfATurnedModuleCoincides) {
  // Module 3 hangs from module 2 a quarter turn about the x axis, so its face 6, not face 5,
  // now faces module 0's face 2.
  auto config = Parse(kOpenSquareText);
  config.mutable_connections(2)->set_orientation(1);
  auto open = RobotFromProto(config);
  ASSERT_TRUE(open.ok()) << open.status();
  ASSERT_APPLY(result, *open, R"pb(
    actions { code: CONNECT module: 3 connector: 5 }
    actions { code: CONNECT module: 3 connector: 6 }
  )pb");
  ExpectSkipped(result, 0, rule::kNoCoincidentFace);
  ExpectApplied(result, 1);
  ASSERT_EQ(result.robot.connections.size(), 4u);
  const Connection& added = result.robot.connections.back();
  EXPECT_EQ(std::tie(added.module_a, added.face_a, added.module_b, added.face_b),
            std::make_tuple(3, 6, 0, 2));
  EXPECT_TRUE(ValidateRobot(result.robot).ok()) << ValidateRobot(result.robot);
}

TEST(MotionSequence, ConnectRecordsTheQuarterTurnThatCancelsTheConnectorAngles) {
  // Module 0's free face-2 connector stands at 90 degrees: mating module 3's face 5 to it
  // needs three more quarter turns to make a full turn.
  auto config = Parse(kOpenSquareText);
  SetJoints(&config, 0, {0, 0, 90, 0, 0, 0, 0});
  auto open = RobotFromProto(config);
  ASSERT_TRUE(open.ok()) << open.status();
  ASSERT_APPLY(result, *open, R"pb(actions { code: CONNECT module: 3 connector: 5 })pb");
  ExpectApplied(result, 0);
  const Connection& added = result.robot.connections.back();
  EXPECT_EQ(added.orientation, 3);
  EXPECT_NEAR(WrapDeg(ConnectionAngleDeg(result.robot, added)), 0.0, kExact);
  EXPECT_TRUE(ValidateRobot(result.robot).ok()) << ValidateRobot(result.robot);
}

TEST(MotionSequence, ConnectRefusesFacesWhoseConnectorsAreTwistedOffAQuarterTurn) {
  auto config = Parse(kOpenSquareText);
  SetJoints(&config, 0, {0, 0, 30, 0, 0, 0, 0});
  auto open = RobotFromProto(config);
  ASSERT_TRUE(open.ok()) << open.status();
  ASSERT_APPLY(result, *open, R"pb(actions { code: CONNECT module: 3 connector: 5 })pb");
  ExpectSkipped(result, 0, rule::kNoCoincidentFace);
}

TEST(MotionSequence, ConnectAcceptsOnlyATwistTheClosedLoopCanHold) {
  // A loop may be twisted by at most 1 degree (ComputePose). A twist of 1.5 or 1.9 degrees is
  // within CONNECT's default angle tolerance (2 degrees), but accepting it would leave a robot
  // that ValidateRobot refuses: it is skipped instead. Half a degree is fine.
  struct Case {
    double twist_deg;
    bool applied;
  };
  for (const Case& c : {Case{0.5, true}, Case{1.5, false}, Case{1.9, false}}) {
    SCOPED_TRACE(c.twist_deg);
    auto config = Parse(kOpenSquareText);
    SetJoints(&config, 0, {0, 0, c.twist_deg, 0, 0, 0, 0});
    auto open = RobotFromProto(config);
    ASSERT_TRUE(open.ok()) << open.status();
    ASSERT_APPLY(result, *open, R"pb(actions { code: CONNECT module: 3 connector: 5 })pb");
    if (c.applied) {
      ExpectApplied(result, 0);
      EXPECT_EQ(result.robot.connections.size(), 4u);
    } else {
      ExpectSkipped(result, 0, rule::kNoCoincidentFace);
      EXPECT_THAT(result.outcomes[0].detail(), HasSubstr("loop would not close"));
      EXPECT_EQ(result.robot.connections.size(), 3u);
    }
    EXPECT_TRUE(ValidateRobot(result.robot).ok()) << ValidateRobot(result.robot);
  }
}

// --- Order, counts, determinism ----------------------------------------------------------------

TEST(MotionSequence, ActionsApplyInOrderSoALaterActionSeesTheEarlierResult) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  // Alone, removing 0's face-2 connection is fine: it is a loop edge.
  ASSERT_APPLY(alone, square, R"pb(actions { code: DISCONNECT module: 0 connector: 2 })pb");
  ExpectApplied(alone, 0);
  // After the loop has been opened at 0-1, the same edge is a bridge.
  ASSERT_APPLY(after, square, R"pb(
    actions { code: DISCONNECT module: 0 connector: 1 }
    actions { code: DISCONNECT module: 0 connector: 2 }
  )pb");
  ExpectApplied(after, 0);
  ExpectSkipped(after, 1, rule::kWouldSplit);
  EXPECT_EQ(after.robot.connections.size(), 3u);
}

TEST(MotionSequence, AConnectionMadeByOneActionConstrainsTheNextRotate) {
  ASSERT_ROBOT_FROM_TEXT(open, kOpenSquareText);
  ASSERT_APPLY(result, open, R"pb(
    actions { code: CONNECT module: 3 connector: 5 }
    actions { code: ROTATE module: 1 connector: 0 angle_deg: 20 }
  )pb");
  ExpectApplied(result, 0);
  ExpectSkipped(result, 1, rule::kLoopBroken);
}

TEST(MotionSequence, DisconnectThenConnectRestoresTheLoop) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, R"pb(
    actions { code: DISCONNECT module: 3 connector: 5 }
    actions { code: CONNECT module: 3 connector: 5 }
  )pb");
  ExpectApplied(result, 0);
  ExpectApplied(result, 1);
  EXPECT_EQ(result.robot.connections.size(), 4u);
  EXPECT_EQ(result.robot.ConnectionAt(0, 2), 3);
}

TEST(MotionSequence, AnEmptySequenceGivesTheBaseRobotInItsPose) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  ASSERT_APPLY(result, square, "");
  EXPECT_TRUE(result.outcomes.empty());
  EXPECT_EQ(result.applied, 0);
  EXPECT_EQ(result.skipped, 0);
  EXPECT_EQ(Edges(result.robot), Edges(square));
  EXPECT_EQ(result.robot.joints, square.joints);
  auto pose = ComputePose(square);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(SamePose(result.pose, *pose, kExact));
}

TEST(MotionSequence, AppliedPlusSkippedIsTheNumberOfOutcomesOneForEachActionInOrder) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    SCOPED_TRACE(seed);
    Rng rng(DeriveSeed({7, seed}));
    const v1::MotionSequence motions = RandomMotionSequence(rng, square.module_count());
    auto result = ApplyMotionSequence(square, motions);
    ASSERT_TRUE(result.ok()) << result.status();
    ASSERT_EQ(result->outcomes.size(), static_cast<size_t>(motions.actions_size()));
    EXPECT_EQ(result->applied + result->skipped, motions.actions_size());
    int applied = 0;
    for (int i = 0; i < motions.actions_size(); ++i) {
      const auto& outcome = result->outcomes[i];
      EXPECT_EQ(outcome.index(), static_cast<uint32_t>(i));
      EXPECT_EQ(outcome.applied(), outcome.skipped_rule().empty());
      applied += outcome.applied();
    }
    EXPECT_EQ(applied, result->applied);
  }
}

TEST(MotionSequence, EveryResultIsAValidRobotInThePoseOfItsAngles) {
  for (const char* text : {kSquareText, kOpenSquareText, kChain3Text}) {
    ASSERT_ROBOT_FROM_TEXT(base, text);
    for (std::uint64_t seed = 0; seed < 40; ++seed) {
      SCOPED_TRACE(base.name + " seed " + std::to_string(seed));
      Rng rng(DeriveSeed({11, seed}));
      auto result = ApplyMotionSequence(base, RandomMotionSequence(rng, base.module_count()));
      ASSERT_TRUE(result.ok()) << result.status();
      EXPECT_TRUE(ValidateRobot(result->robot).ok()) << ValidateRobot(result->robot);
      auto pose = ComputePose(result->robot);
      ASSERT_TRUE(pose.ok()) << pose.status();
      EXPECT_TRUE(SamePose(result->pose, *pose, kPositionCm));
    }
  }
}

TEST(MotionSequence, TheSameSequenceAlwaysGivesTheSameResult) {
  ASSERT_ROBOT_FROM_TEXT(square, kSquareText);
  Rng rng(DeriveSeed({2014, 3, 5}));
  RandomMotionOptions options;
  options.min_actions = 30;
  options.max_actions = 30;
  const v1::MotionSequence motions = RandomMotionSequence(rng, square.module_count(), options);
  auto first = ApplyMotionSequence(square, motions);
  auto second = ApplyMotionSequence(square, motions);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(first->robot.joints, second->robot.joints);
  EXPECT_EQ(Edges(first->robot), Edges(second->robot));
  EXPECT_EQ(first->applied, second->applied);
  ASSERT_EQ(first->outcomes.size(), second->outcomes.size());
  for (size_t i = 0; i < first->outcomes.size(); ++i) {
    EXPECT_EQ(first->outcomes[i].SerializeAsString(), second->outcomes[i].SerializeAsString()) << i;
  }
  ASSERT_EQ(first->pose.halves.size(), second->pose.halves.size());
  for (size_t i = 0; i < first->pose.halves.size(); ++i) {
    EXPECT_TRUE(first->pose.halves[i].matrix() == second->pose.halves[i].matrix()) << i;  // bitwise
  }
}

TEST(ApplyMotionSequence, RefusesABaseRobotThatHasNoPose) {
  Robot broken;
  broken.joints.resize(2);  // two modules, no connection
  EXPECT_THAT(ApplyMotionSequence(broken, v1::MotionSequence()),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("not connected")));
}

// --- Genome errors -----------------------------------------------------------------------------

TEST(ValidateMotionSequence, AcceptsEveryCodeWithConnectorsZeroToSixAndAnglesOfPlusMinusOneTwenty) {
  const auto motions = Motions(R"pb(
    actions { code: ROTATE module: 3 connector: 6 angle_deg: 120 }
    actions { code: ROTATE module: 0 connector: 0 angle_deg: -120 }
    actions { code: CONNECT module: 1 connector: 2 }
    actions { code: DISCONNECT module: 2 connector: 5 }
  )pb");
  EXPECT_TRUE(ValidateMotionSequence(motions, 4).ok()) << ValidateMotionSequence(motions, 4);
}

TEST(ValidateMotionSequence, RefusesAnUnknownModule) {
  const auto motions = Motions(R"pb(
    actions { code: ROTATE module: 0 connector: 0 angle_deg: 10 }
    actions { code: ROTATE module: 3 connector: 0 angle_deg: 10 }
  )pb");
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("actions[1].module"), HasSubstr("unknown module 3"))));
}

TEST(ValidateMotionSequence, RefusesConnectorSeven) {
  const auto motions = Motions(R"pb(actions { code: CONNECT module: 0 connector: 7 })pb");
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("actions[0].connector"), HasSubstr("7"))));
}

TEST(ValidateMotionSequence, RefusesAnAngleOfOneTwentyOne) {
  const auto motions = Motions(R"pb(
    actions { code: ROTATE module: 0 connector: 0 angle_deg: 10 }
    actions { code: ROTATE module: 0 connector: 0 angle_deg: 20 }
    actions { code: ROTATE module: 1 connector: 1 angle_deg: 121 }
  )pb");
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("actions[2].angle_deg"), HasSubstr("[-120, 120]"))));
}

TEST(ValidateMotionSequence, RefusesAnAngleOfMinusOneTwentyOne) {
  const auto motions =
      Motions(R"pb(actions { code: ROTATE module: 0 connector: 0 angle_deg: -121 })pb");
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[0].angle_deg")));
}

TEST(ValidateMotionSequence, RefusesANaNAngle) {
  v1::MotionSequence motions;
  auto* action = motions.add_actions();
  action->set_code(v1::Action::ROTATE);
  action->set_angle_deg(std::numeric_limits<double>::quiet_NaN());
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[0].angle_deg")));
}

TEST(ValidateMotionSequence, RefusesAnInfiniteAngle) {
  v1::MotionSequence motions;
  auto* action = motions.add_actions();
  action->set_code(v1::Action::ROTATE);
  action->set_angle_deg(std::numeric_limits<double>::infinity());
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[0].angle_deg")));
}

TEST(ValidateMotionSequence, RefusesCodeUnspecified) {
  const auto motions = Motions(R"pb(
    actions { code: ROTATE module: 0 connector: 0 angle_deg: 10 }
    actions { module: 1 connector: 1 }
  )pb");
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[1].code")));
}

TEST(ValidateMotionSequence, RefusesACodeOutsideTheEnum) {
  v1::MotionSequence motions;
  motions.add_actions()->set_code(static_cast<v1::Action::Code>(9));
  EXPECT_THAT(ValidateMotionSequence(motions, 3),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[0].code")));
}

TEST(ValidateMotionSequence, RefusesMoreActionsThanTheLimit) {
  ReconfigurationOptions options;
  options.max_actions = 2;
  v1::MotionSequence motions;
  for (int i = 0; i < 2; ++i) motions.add_actions()->set_code(v1::Action::ROTATE);
  EXPECT_TRUE(ValidateMotionSequence(motions, 3, options).ok());
  motions.add_actions()->set_code(v1::Action::ROTATE);
  EXPECT_THAT(ValidateMotionSequence(motions, 3, options),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("actions"), HasSubstr("3 actions"),
                             HasSubstr("limit of 2"))));
}

TEST(ApplyMotionSequence, RefusesAnInvalidGenomeWithTheValidatorsStatus) {
  ASSERT_ROBOT_FROM_TEXT(chain, kChain3Text);
  const auto motions = Motions(R"pb(
    actions { code: ROTATE module: 1 connector: 0 angle_deg: 10 }
    actions { code: ROTATE module: 5 connector: 0 angle_deg: 10 }
  )pb");
  EXPECT_THAT(ApplyMotionSequence(chain, motions),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("actions[1].module")));
}

}  // namespace
}  // namespace coevo::model
