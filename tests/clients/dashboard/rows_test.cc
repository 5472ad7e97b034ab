// The experiments table: rows from the service's messages, the filter, sort and page the
// experiments page asks for, history as columns, the rate and the time left.
#include "dashboard/rows.h"

#include <gtest/gtest.h>

namespace coevo::dashboard {
namespace {

ExperimentRow Row(const std::string& id, const std::string& robot, double best, std::optional<double> kept = {}) {
  ExperimentRow row;
  row.set_id(id);
  row.set_robot(robot);
  row.set_best_distance_cm(best);
  row.set_state("running");
  if (kept) row.set_kept_fraction(*kept);
  return row;
}

std::vector<std::string> Ids(const ExperimentList& list) {
  std::vector<std::string> ids;
  for (const auto& r : list.rows()) ids.push_back(r.id());
  return ids;
}

TEST(DashboardRows, AServiceExperimentBecomesARowNamingItsSetUp) {
  v1::Experiment e;
  e.set_id("exp-1");
  e.set_owner("alice");
  e.set_state(v1::RUNNING);
  e.set_generation(4);
  e.set_evaluations(160);
  e.set_best_distance_cm(12.5);
  e.set_created_unix_s(1798070400);
  auto& spec = *e.mutable_spec();
  spec.set_name("w");
  spec.set_robot("spider17");
  spec.set_mode(v1::MODE_CONTROLLERS);
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
  spec.mutable_nlopt()->set_algorithm("LN_SBPLX");
  spec.mutable_physics()->set_engine(v1::ENGINE_MUJOCO);
  spec.set_generations(20);
  spec.set_seed(7);
  const ExperimentRow row = RowFromExperiment(e);
  EXPECT_EQ(row.source(), "service");
  EXPECT_EQ(row.robot(), "spider17");
  EXPECT_EQ(row.mode(), "controllers");
  EXPECT_EQ(row.controller_optimizer(), "LN_SBPLX");
  EXPECT_EQ(row.engine(), "mujoco");
  EXPECT_EQ(row.state(), "running");
  EXPECT_EQ(row.generation(), 4u);
  EXPECT_EQ(row.generations(), 20u);
  EXPECT_EQ(row.owner(), "alice");
  EXPECT_EQ(row.started_unix_s(), 1798070400);
  EXPECT_EQ(row.seed(), 7u);
}

TEST(DashboardRows, ACompletedExperimentCountsItsLastGenerationAsDone) {
  v1::Experiment e;
  e.set_state(v1::COMPLETED);
  e.set_generation(29);
  e.mutable_spec()->set_generations(30);
  EXPECT_EQ(RowFromExperiment(e).generation(), 30u);
}

TEST(DashboardRows, RunsThatDifferOnlyBySeedShareAGroupAndOthersDoNot) {
  v1::ExperimentSpec a;
  a.set_robot("worm5");
  a.set_generations(20);
  a.set_seed(1);
  a.set_name("a");
  v1::ExperimentSpec b = a;
  b.set_seed(2);
  b.set_name("b");
  v1::ExperimentSpec c = a;
  c.set_generations(40);
  ExperimentRow ra, rb, rc;
  FillFromSpec(a, &ra);
  FillFromSpec(b, &rb);
  FillFromSpec(c, &rc);
  EXPECT_EQ(ra.group(), rb.group());
  EXPECT_NE(ra.group(), rc.group());
  EXPECT_NE(ra.group_label(), rc.group_label()) << "the label tells the budgets apart";
}

TEST(DashboardRows, TheFilterKeepsRowsHoldingEveryWordInAnyCase) {
  const std::vector<ExperimentRow> rows = {Row("exp-a", "worm5", 1), Row("exp-b", "spider17", 2),
                                           Row("run:x/worm5-seed1", "worm5", 3)};
  ListQuery q;
  q.filter = "WORM5 run:";
  auto list = Query(rows, q);
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(Ids(*list), (std::vector<std::string>{"run:x/worm5-seed1"}));
  EXPECT_EQ(list->matched(), 1u);
  EXPECT_EQ(list->total(), 3u);
}

TEST(DashboardRows, SortsByAnyColumnNumbersAsNumbersAndUnsetValuesLast) {
  const std::vector<ExperimentRow> rows = {Row("a", "worm5", 9.5, 0.5), Row("b", "worm5", 10.25), Row("c", "worm5", 2, 0.9)};
  ListQuery q;
  q.sort = "best_distance_cm";
  EXPECT_EQ(Ids(*Query(rows, q)), (std::vector<std::string>{"c", "a", "b"}));
  q.descending = true;
  EXPECT_EQ(Ids(*Query(rows, q)), (std::vector<std::string>{"b", "a", "c"}));
  q.sort = "kept_fraction";
  q.descending = false;
  EXPECT_EQ(Ids(*Query(rows, q)), (std::vector<std::string>{"a", "c", "b"}));
}

TEST(DashboardRows, PagesThousandsOfRows) {
  std::vector<ExperimentRow> rows;
  for (int i = 0; i < 2500; ++i) rows.push_back(Row("exp-" + std::to_string(i), "worm5", i));
  ListQuery q;
  q.offset = 2450;
  q.limit = 100;
  auto list = Query(rows, q);
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->rows_size(), 50);
  EXPECT_EQ(list->rows(0).id(), "exp-2450");
  EXPECT_EQ(list->matched(), 2500u);
}

TEST(DashboardRows, ABadQueryIsRefusedNamingItsField) {
  ListQuery q;
  q.sort = "colour";
  EXPECT_NE(ValidateQuery(q).message().find("sort"), std::string::npos);
  q = {};
  q.offset = -1;
  EXPECT_NE(ValidateQuery(q).message().find("offset"), std::string::npos);
  q = {};
  q.limit = 0;
  EXPECT_NE(ValidateQuery(q).message().find("limit"), std::string::npos);
  q.limit = 1001;
  EXPECT_FALSE(ValidateQuery(q).ok());
}

TEST(DashboardRows, HistoryAfterACursorComesAsAColumnPerPopulation) {
  std::vector<v1::GenerationStats> rows;
  for (int g = 0; g < 3; ++g) {
    for (auto p : {v1::POPULATION_CONFIGURATION, v1::POPULATION_CONTROLLERS}) {
      v1::GenerationStats r;
      r.set_population(p);
      r.set_generation(g);
      r.set_evaluations(40 * (g + 1));
      r.set_best(g + (p == v1::POPULATION_CONTROLLERS ? 0.5 : 0));
      rows.push_back(r);
    }
  }
  HistoryPage page;
  AppendSeries(rows, 2, &page);  // the first generation's two rows are already shown
  ASSERT_EQ(page.series_size(), 2);
  EXPECT_EQ(page.series(0).population(), "configuration");
  EXPECT_EQ(page.series(1).population(), "controllers");
  EXPECT_EQ(page.series(1).generation_size(), 2);
  EXPECT_EQ(page.series(1).generation(0), 1u);
  EXPECT_EQ(page.series(1).best(1), 2.5);
}

TEST(DashboardRows, TheRateIsTheChangeOverTheWindowAndTheTimeLeftFollowsFromIt) {
  RateMeter meter(/*window_s=*/10);
  EXPECT_FALSE(meter.Rate().has_value());
  meter.Add(100, 0);
  meter.Add(102, 40);
  meter.Add(104, 80);
  ASSERT_TRUE(meter.Rate().has_value());
  EXPECT_DOUBLE_EQ(*meter.Rate(), 20.0);
  meter.Add(120, 100);  // the window drops the samples older than 10 s
  EXPECT_DOUBLE_EQ(*meter.Rate(), 20.0 / 16.0);
  EXPECT_FALSE(meter.history().empty());

  ExperimentRow row;
  row.set_state("running");
  row.set_evaluations(100);
  row.set_evaluation_budget(900);
  EXPECT_DOUBLE_EQ(*TimeLeft(row, 20.0), 40.0);
  row.set_evaluation_budget(0);
  row.set_generation(5);
  row.set_generations(10);
  EXPECT_DOUBLE_EQ(*TimeLeft(row, 20.0), 5 * 20 / 20.0);  // 20 evaluations a generation
  row.set_state("completed");
  EXPECT_FALSE(TimeLeft(row, 20.0).has_value());
}

}  // namespace
}  // namespace coevo::dashboard
