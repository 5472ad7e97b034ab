// How a study reports its progress (api/study/runs.h): after each run it runs, how many of its runs
// are done and how long the rest take at the pace of those done.
#include "api/study/runs.h"

#include <stdlib.h>

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "api/experiments/local_run.h"
#include "api/study/text.h"
#include "io/message_file.h"
#include "model/builtin_robots.h"
#include "model/random.h"
#include "sim/params.h"

namespace coevo::study {
namespace {

TEST(StudyProgress, ALineCountsTheRunsDoneAndTimesTheEvaluationsLeftAtThePaceSoFar) {
  // 400 evaluations in 200 s: 2 evaluations/s, so 54000 evaluations left take 27000 s.
  EXPECT_EQ(StudyProgressLine(1, 90, 54000, 200, 400), "  1 of 90 runs done; 54000 evaluations left, about 7.5 hours at 2.00 evaluations/s\n");
  EXPECT_EQ(StudyProgressLine(2, 3, 800, 80, 800), "  2 of 3 runs done; 800 evaluations left, about 80 seconds at 10.00 evaluations/s\n");
}

TEST(StudyProgress, TheLastRunsLineSaysOnlyThatAllAreDone) {
  EXPECT_EQ(StudyProgressLine(90, 90, 0, 1000, 2000), "  90 of 90 runs done\n");
  EXPECT_EQ(StudyProgressLine(1, 1, 0, 10, 20), "  1 of 1 run done\n");
}

TEST(StudyProgress, RunsThatTookNoMeasurableTimeGiveNoEstimate) {
  EXPECT_EQ(StudyProgressLine(1, 2, 400, 0, 400), "  1 of 2 runs done; 400 evaluations left\n");
}

TEST(ApproximateDuration, RoundsAsAnEstimateInTheLargestUnitItReachesOneAndAHalfOf) {
  EXPECT_EQ(ApproximateDuration(15120), "4.2 hours");
  EXPECT_EQ(ApproximateDuration(720), "12 minutes");
  EXPECT_EQ(ApproximateDuration(40), "40 seconds");
  EXPECT_EQ(ApproximateDuration(80), "80 seconds");
  EXPECT_EQ(ApproximateDuration(75 * 60), "75 minutes");
  EXPECT_EQ(ApproximateDuration(0.2), "1 second");
}

// A run directory of its own, removed after the test, and the robot its best pair runs on.
class StudyRunMeasures : public testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/coevo-run-measures-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir = pattern;
    auto worm5 = model::BuiltinRobot("worm5");
    ASSERT_TRUE(worm5.ok()) << worm5.status();
    robot = *std::move(worm5);
  }
  void TearDown() override {
    if (!dir.empty()) std::filesystem::remove_all(dir);
  }
  std::string dir;
  std::optional<model::Robot> robot;
};

// A run directory whose best pair was measured in the second engine before the schema had the
// heading: second_engine.json's params lack it (and every knob added since), yet it is that
// evaluation, and a study tabulated without simulating reads it.
TEST_F(StudyRunMeasures, AStoredEvaluationWrittenBeforeAKnobExistedIsStillItsMeasure) {
  const v1::SimulationParams physics = sim::ResolveParams({});
  v1::RunBest best;
  best.mutable_evaluation()->set_distance_cm(10);
  best.mutable_evaluation()->set_net_distance_cm(10);
  best.mutable_evaluation()->set_second_half_distance_cm(4);
  ASSERT_TRUE(io::WriteMessageFile(dir + "/best.json", best).ok());
  v1::Evaluation older;
  older.set_distance_cm(7.5);
  *older.mutable_params() = sim::SecondEngineParams(physics);
  older.mutable_params()->clear_heading_deg();  // as written before the field existed
  ASSERT_TRUE(io::WriteMessageFile(dir + "/second_engine.json", older).ok());
  const eval::EvaluatorFactory none;  // nothing is simulated: the stored evaluation or nothing
  auto read = ReadRunMeasures(dir, *robot, physics, /*simulate=*/false, none);
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_TRUE(read->second_engine_cm.has_value());
  EXPECT_DOUBLE_EQ(*read->second_engine_cm, 7.5);
  EXPECT_DOUBLE_EQ(*read->second_half_cm, 4);

  // An evaluation at another physics is not this measure.
  older.mutable_params()->set_friction(0.5);
  ASSERT_TRUE(io::WriteMessageFile(dir + "/second_engine.json", older).ok());
  auto other = ReadRunMeasures(dir, *robot, physics, /*simulate=*/false, none);
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_FALSE(other->second_engine_cm.has_value());
}

// The turned measure is the best pair simulated again at the runs' physics with the robot turned
// 45° about the vertical: simulated once, written to turned.json, read back without simulating.
TEST_F(StudyRunMeasures, TheBestPairTurned45DegreesIsSimulatedOnceAndKeptInTurnedJson) {
  v1::SimulationParams short_run;
  short_run.set_control_steps(10);
  const v1::SimulationParams physics = sim::ResolveParams(short_run);
  model::Rng rng(7);
  v1::RunBest best;
  *best.mutable_pair()->mutable_controller() = model::RandomController(rng, 5);
  auto at_run = api::EvaluateOnePair(*robot, physics, best.pair());
  ASSERT_TRUE(at_run.ok()) << at_run.status();
  *best.mutable_evaluation() = *at_run;
  ASSERT_TRUE(io::WriteMessageFile(dir + "/best.json", best).ok());

  auto measured = ReadRunMeasures(dir, *robot, physics, /*simulate=*/true, eval::DefaultEvaluatorFactory());
  ASSERT_TRUE(measured.ok()) << measured.status();
  ASSERT_TRUE(measured->turned_cm.has_value());
  auto turned = api::EvaluateOnePair(*robot, sim::TurnedParams(physics), best.pair());
  ASSERT_TRUE(turned.ok()) << turned.status();
  EXPECT_EQ(*measured->turned_cm, turned->distance_cm());
  v1::Evaluation stored;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/turned.json", &stored).ok());
  EXPECT_DOUBLE_EQ(stored.params().heading_deg(), 45);
  EXPECT_EQ(stored.params().engine(), physics.engine());

  const eval::EvaluatorFactory none;  // nothing is simulated: the stored evaluation is read
  auto read = ReadRunMeasures(dir, *robot, physics, /*simulate=*/false, none);
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_TRUE(read->turned_cm.has_value());
  EXPECT_EQ(*read->turned_cm, *measured->turned_cm);

  // A turned.json at another physics (an older turn, say) is not this measure: simulated again.
  stored.mutable_params()->set_heading_deg(30);
  stored.set_distance_cm(-1);
  ASSERT_TRUE(io::WriteMessageFile(dir + "/turned.json", stored).ok());
  auto stale = ReadRunMeasures(dir, *robot, physics, /*simulate=*/false, none);
  ASSERT_TRUE(stale.ok()) << stale.status();
  EXPECT_FALSE(stale->turned_cm.has_value());
  auto again = ReadRunMeasures(dir, *robot, physics, /*simulate=*/true, eval::DefaultEvaluatorFactory());
  ASSERT_TRUE(again.ok()) << again.status();
  ASSERT_TRUE(again->turned_cm.has_value());
  EXPECT_EQ(*again->turned_cm, turned->distance_cm());
}

}  // namespace
}  // namespace coevo::study
