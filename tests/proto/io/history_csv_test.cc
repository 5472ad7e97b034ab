// history.csv: what is written reads back as the same rows; what is not a history is refused,
// naming the file, the line and the field.
#include "io/history_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace coevo::io {
namespace {

using ::testing::HasSubstr;

v1::GenerationStats Row(v1::Population population, std::uint32_t generation, double best) {
  v1::GenerationStats r;
  r.set_population(population);
  r.set_generation(generation);
  r.set_evaluations(40ULL * (generation + 1) + 12345678901ULL);
  r.set_individuals(20);
  r.set_failed(1);
  r.set_best(best);
  r.set_mean(best / 4);
  r.set_stddev(0.125);
  r.set_best_so_far(best);
  return r;
}

TEST(HistoryCsv, IsTheHeaderThenALinePerRowWithNineSignificantDigits) {
  v1::GenerationStats row = Row(v1::POPULATION_CONTROLLERS, 3, 12.5);
  row.set_mean(12.5 / 3);
  EXPECT_EQ(HistoryCsv({row}),
            std::string(kHistoryCsvHeader) + "\ncontrollers,3,12345679061,20,1,12.5,4.16666667,0.125,12.5\n");
  EXPECT_EQ(HistoryCsv({}), std::string(kHistoryCsvHeader) + "\n");
}

TEST(HistoryCsv, ReadsBackAsTheRowsItWasWrittenFromToNineSignificantDigits) {
  const std::vector<v1::GenerationStats> rows = {Row(v1::POPULATION_CONFIGURATION, 0, 0.5),
                                                 Row(v1::POPULATION_CONTROLLERS, 0, 2.25),
                                                 Row(v1::POPULATION_CONFIGURATION, 1, 1e-3)};  // 9 digits or fewer
  auto read = ParseHistoryCsv(HistoryCsv(rows), "h");
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ((*read)[i].SerializeAsString(), rows[i].SerializeAsString()) << "row " << i;
  }
}

TEST(HistoryCsv, RefusesWhatIsNotAHistoryNamingTheLineAndField) {
  const std::string header = std::string(kHistoryCsvHeader) + "\n";
  auto message = [](const absl::StatusOr<std::vector<v1::GenerationStats>>& read) {
    EXPECT_EQ(read.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(read.status().message());
  };
  EXPECT_THAT(message(ParseHistoryCsv(header + "controllers,0,40,20,0,nan,1,1,1\n", "r/history.csv")),
              HasSubstr("r/history.csv: line 2: best \"nan\" is not a finite number"));
  EXPECT_THAT(message(ParseHistoryCsv("a,b\n", "h")), HasSubstr("h: line 1: not the header"));
  EXPECT_THAT(message(ParseHistoryCsv(header + "neither,0,40,20,0,1,1,1,1\n", "h")),
              HasSubstr("line 2: population \"neither\""));
  EXPECT_THAT(message(ParseHistoryCsv(header + "controllers,0,40,20\n", "h")), HasSubstr("line 2: 4 fields, not 9"));
  EXPECT_THAT(message(ParseHistoryCsv(header + "controllers,-1,40,20,0,1,1,1,1\n", "h")),
              HasSubstr("line 2: generation \"-1\""));
  EXPECT_THAT(message(ParseHistoryCsv(header + "controllers,0,x,20,0,1,1,1,1\n", "h")),
              HasSubstr("line 2: evaluations \"x\""));
}

}  // namespace
}  // namespace coevo::io
