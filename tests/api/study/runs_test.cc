// How a study reports its progress (api/study/runs.h): after each run it runs, how many of its runs
// are done and how long the rest take at the pace of those done.
#include "api/study/runs.h"

#include <gtest/gtest.h>

#include "api/study/text.h"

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

}  // namespace
}  // namespace coevo::study
