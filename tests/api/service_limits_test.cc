// The service against careless and hostile requests that are well formed (issue 14): values
// beyond what physics allows.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/service_test_support.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

v1::PairFitness Fitness(std::uint64_t id, double distance, bool failed = false) {
  v1::PairFitness r;
  r.set_id(id);
  r.set_distance_cm(distance);
  r.set_failed(failed);
  return r;
}

// --- Values -----------------------------------------------------------------------------------

TEST(ServiceLimits, ATellBeyondTenKilometresIsRefusedNamingTheResultAndHistoriesStayFinite) {
  TestServer t;
  auto& c = *t.client;
  auto e = c.CreateExperiment(SmallSpec(1, 4));
  ASSERT_TRUE(e.ok()) << e.status();
  auto tasks = c.AskPairs(e->id(), 100);
  ASSERT_TRUE(tasks.ok() && tasks->size() == 8u);

  auto refused = c.Tell(e->id(), {Fitness((*tasks)[0].id(), 1.0), Fitness((*tasks)[1].id(), 1e308)});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("results[1].distance_cm: 1e+308 is beyond the bound"));
  EXPECT_EQ(c.Tell(e->id(), {Fitness((*tasks)[0].id(), -2e6)}).status().code(), absl::StatusCode::kInvalidArgument);
  auto after = c.GetExperiment(e->id());
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->evaluations(), 0u) << "a refused batch tells nothing";

  // At the bound, and a failed result whatever its value, are accepted; the statistics are finite.
  std::vector<v1::PairFitness> results;
  for (size_t i = 0; i < tasks->size(); ++i) {
    results.push_back(i == 3 ? Fitness((*tasks)[i].id(), 1e308, /*failed=*/true)
                             : Fitness((*tasks)[i].id(), i % 2 ? 1e6 : -1e6));
  }
  auto told = c.Tell(e->id(), results);
  ASSERT_TRUE(told.ok()) << told.status();
  auto finished = c.GetExperiment(e->id(), true);
  ASSERT_TRUE(finished.ok());
  ASSERT_EQ(finished->history_size(), 2);
  for (const auto& row : finished->history()) {
    EXPECT_TRUE(std::isfinite(row.mean()) && std::isfinite(row.stddev())) << row.ShortDebugString();
  }
}

}  // namespace
}  // namespace coevo::api
