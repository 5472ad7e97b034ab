// Reading a run directory back (api/study/run_files.h), as `coevo plot`, `paper` and `compare`
// do, from files a run wrote or someone else did.
#include "api/study/run_files.h"

#include <string>

#include <gtest/gtest.h>

#include "api/experiments/local_run.h"
#include "io/history_csv.h"

namespace coevo::study {
namespace {

constexpr char kSummary[] = R"({"mode": "coevolution", "robot": "worm5", "seed": "3"})";

std::string History(const std::string& rows) { return std::string(io::kHistoryCsvHeader) + "\n" + rows; }

TEST(RunFiles, AHistoryIsReadAsOnePointPerGeneration) {
  auto curve = ParseRunCurve("run", kSummary,
                             History("configuration,0,8,4,0,1.5,1,0.2,1.5\ncontrollers,0,8,4,1,2.5,1,0.3,2.5\n"
                                     "configuration,1,16,4,0,3,2,0.4,3\ncontrollers,1,16,4,0,1,0.5,0.1,2.5\n"));
  ASSERT_TRUE(curve.ok()) << curve.status();
  EXPECT_EQ(curve->best, (std::vector<double>{2.5, 3}));
  EXPECT_EQ(curve->best_so_far, (std::vector<double>{2.5, 3}));
  EXPECT_EQ(curve->evaluations, (std::vector<long long>{8, 16}));
  EXPECT_EQ(curve->label, "coevolution  worm5 seed 3");
}

// Found by the run_files fuzz target: a row of generation 2147483647 made the reader size its
// curve by it (three vectors of 2^31 elements, and a signed overflow at generation + 1).
TEST(RunFiles, AGenerationThatDoesNotFollowTheLastIsRefusedNotAllocated) {
  for (const char* generation : {"2147483647", "2000000000", "2"}) {
    auto curve = ParseRunCurve(
        "run", kSummary, History(std::string("configuration,0,8,4,0,1,1,0,1\nconfiguration,") + generation +
                                 ",16,4,0,1,1,0,1\n"));
    ASSERT_FALSE(curve.ok()) << generation;
    EXPECT_EQ(curve.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(curve.status().message(),
              std::string("run/history.csv: line 3: generation ") + generation + " follows generation 0");
  }
}

TEST(RunFiles, ABestThatIsNotFiniteIsNotAHistoryRow) {
  for (const char* best : {"nan", "inf", "-inf"}) {
    auto curve = ParseRunCurve("run", kSummary, History(std::string("configuration,0,8,4,0,") + best + ",1,0,1\n"));
    ASSERT_FALSE(curve.ok()) << best;
    EXPECT_EQ(curve.status().message(), std::string("run/history.csv: line 2: best \"") + best + "\" is not a finite number");
  }
}

TEST(RunFiles, ASummaryThatIsNotJsonIsNotARunDirectory) {
  auto curve = ParseRunCurve("run", "{", History("configuration,0,8,4,0,1,1,0,1\n"));
  ASSERT_FALSE(curve.ok());
  EXPECT_EQ(curve.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(curve.status().message().find("run: not a run directory with results"), std::string::npos);
}

// JSON reads "NaN" and "Infinity" into a double: such a best would sort nowhere in a median or a
// rank test, so the summary is refused, naming its field.
TEST(RunFiles, ASummaryWithANumberThatIsNotFiniteIsRefusedNamingItsField) {
  for (const char* value : {"\"NaN\"", "\"Infinity\"", "\"-Infinity\""}) {
    const std::string summary = std::string(R"({"mode": "coevolution", "robot": "worm5", "best_distance_cm": )") +
                                value + "}";
    auto curve = ParseRunCurve("run", summary, History("configuration,0,8,4,0,1,1,0,1\n"));
    ASSERT_FALSE(curve.ok()) << value;
    EXPECT_EQ(curve.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(curve.status().message().find("run/summary.json.best_distance_cm: "), std::string::npos)
        << curve.status();
    EXPECT_NE(curve.status().message().find("is not a finite number"), std::string::npos) << curve.status();
  }
}

}  // namespace
}  // namespace coevo::study
