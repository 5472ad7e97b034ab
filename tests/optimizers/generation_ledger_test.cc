// The bookkeeping shared by the generational optimizers and the co-evolution.
#include "optimizers/generation_ledger.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;

Budget Evaluations(std::int64_t e) {
  Budget b;
  b.max_generations = 0;
  b.max_evaluations = e;
  return b;
}

TEST(GenerationLedger, IdsStartAtOneAndGrowByEachGenerationsSize) {
  GenerationLedger ledger;
  EXPECT_EQ(ledger.first_id(), 1u);
  ledger.StartGeneration(1, 6);
  EXPECT_EQ(ledger.first_id(), 7u);
  EXPECT_EQ(ledger.generation(), 1);
  ledger.StartGeneration(2, 4);
  EXPECT_EQ(ledger.first_id(), 11u);
  ledger.Restart();
  EXPECT_EQ(ledger.first_id(), 1u);
  EXPECT_EQ(ledger.generation(), 0);
}

TEST(GenerationLedger, AnEvaluationBudgetHandsOutOnlyWhatIsLeftOfIt) {
  GenerationLedger ledger(Evaluations(10));
  EXPECT_EQ(ledger.Askable(6), 6);
  for (int i = 0; i < 6; ++i) ledger.CountTold();
  ledger.StartGeneration(1, 6);
  EXPECT_EQ(ledger.Askable(6), 4) << "10 - 6 told before this generation";
  EXPECT_FALSE(ledger.EvaluationBudgetSpent());
  for (int i = 0; i < 4; ++i) ledger.CountTold();
  EXPECT_TRUE(ledger.EvaluationBudgetSpent());
  EXPECT_EQ(ledger.EvaluationBudgetMessage(), "10 evaluations, the budget");
  ledger.StartGeneration(2, 6);
  EXPECT_EQ(ledger.Askable(6), 0);
}

TEST(GenerationLedger, AGenerationBudgetOfGEndsAfterGenerationGMinusOne) {
  Budget b;
  b.max_generations = 2;
  GenerationLedger ledger(b);
  EXPECT_FALSE(ledger.LastGeneration());
  ledger.StartGeneration(1, 4);
  EXPECT_TRUE(ledger.LastGeneration());
  EXPECT_EQ(ledger.GenerationBudgetMessage(), "2 generations, the budget");
  EXPECT_EQ(ledger.Askable(4), 4) << "no evaluation budget";
}

TEST(GenerationLedger, StopsOnceAndThenRefusesTells) {
  GenerationLedger ledger;
  EXPECT_THAT(std::string(ledger.CheckTellsAccepted("the run", "pair").message()),
              HasSubstr("no pair has been handed out"));
  ledger.NoteAsked();
  EXPECT_TRUE(ledger.CheckTellsAccepted("the run", "pair").ok());
  EXPECT_TRUE(ledger.Stop(v1::STOP_REASON_CANCELLED, "cancelled"));
  EXPECT_FALSE(ledger.Stop(v1::STOP_REASON_ERROR, "later")) << "the first reason stays";
  EXPECT_EQ(ledger.stop_reason(), v1::STOP_REASON_CANCELLED);
  EXPECT_EQ(ledger.stop_message(), "cancelled");
  EXPECT_THAT(std::string(ledger.CheckTellsAccepted("the run", "pair").message()),
              HasSubstr("the run has stopped"));
}

TEST(GenerationLedger, RowsCarryEachPopulationsBestSoFarAndSaveAndRestore) {
  GenerationLedger ledger;
  ledger.Record(v1::POPULATION_CONFIGURATION, 0, {1.0, 3.0}, {false, false});
  ledger.Record(v1::POPULATION_CONTROLLERS, 1, {2.0}, {false});
  ledger.Record(v1::POPULATION_CONTROLLERS, 1, {}, {});  // nothing told: no row
  ledger.StartGeneration(1, 3);
  ledger.Record(v1::POPULATION_CONFIGURATION, 0, {2.0}, {false});
  ASSERT_EQ(ledger.history().size(), 3u);
  EXPECT_EQ(ledger.history()[2].best, 2.0);
  EXPECT_EQ(ledger.history()[2].best_so_far, 3.0);
  EXPECT_EQ(ledger.best_so_far(1), 2.0);

  v1::OptimizerState state;
  ledger.NoteAsked();
  ledger.CountTold();
  ledger.SaveTo(&state);
  GenerationLedger restored;
  restored.RestoreFrom(state);
  EXPECT_EQ(restored.generation(), 1);
  EXPECT_EQ(restored.first_id(), 4u);
  EXPECT_EQ(restored.evaluations(), 1);
  EXPECT_EQ(restored.history().size(), 3u);
  EXPECT_TRUE(restored.CheckTellsAccepted("the optimizer", "candidate").ok());
}

}  // namespace
}  // namespace coevo::opt
