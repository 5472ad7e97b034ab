// The ask/tell contract every optimizer shares (optimizers/optimizer.h), exercised through the
// controller GA (the configuration GA and NLopt share the same bookkeeping, and their own tests
// cover what differs).
#include "optimizers/optimizer.h"

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "optimizer_test_support.h"
#include "optimizers/configuration_ga.h"
#include "optimizers/controller_ga.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::Bowl;
using testing::Drive;
using testing::ExpectSameHistory;

std::unique_ptr<ControllerGa> MakeGa(int population = 10, int generations = 5,
                                     std::int64_t evaluations = 0, std::uint64_t seed = 7) {
  ControllerGaOptions options;
  options.population_size = population;
  options.hidden_size = 1;
  options.budget.max_generations = generations;
  options.budget.max_evaluations = evaluations;
  options.seed = seed;
  absl::StatusOr<std::unique_ptr<ControllerGa>> ga = ControllerGa::Create(options);
  EXPECT_TRUE(ga.ok()) << ga.status();
  return *std::move(ga);
}

std::vector<Result> TellAll(const std::vector<Candidate>& asked) {
  std::vector<Result> results;
  for (const Candidate& c : asked) results.push_back({c.id, Bowl(c.genome), false});
  return results;
}

TEST(Budget, NeedsAtLeastOneLimit) {
  Budget budget;
  budget.max_generations = 0;
  budget.max_evaluations = 0;
  EXPECT_EQ(budget.Validate().code(), absl::StatusCode::kInvalidArgument);
  budget.max_evaluations = 100;
  EXPECT_TRUE(budget.Validate().ok());
}

TEST(AskTell, AskHandsOutAtMostTheGenerationThenWaitsForItsResults) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> first = ga->Ask(4);
  ASSERT_EQ(first.size(), 4u);
  const std::vector<Candidate> rest = ga->Ask(100);
  ASSERT_EQ(rest.size(), 6u);
  EXPECT_TRUE(ga->Ask(100).empty()) << "the generation awaits its results";
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(first[i].generation, 0);
    EXPECT_EQ(first[i].index, i);
  }
  // Half the results: still nothing to ask.
  ASSERT_TRUE(ga->Tell(TellAll(first)).ok());
  EXPECT_TRUE(ga->Ask(100).empty());
  ASSERT_TRUE(ga->Tell(TellAll(rest)).ok());
  const std::vector<Candidate> next = ga->Ask(100);
  ASSERT_EQ(next.size(), 10u);
  EXPECT_EQ(next[0].generation, 1);
  EXPECT_EQ(ga->generation(), 1);
  EXPECT_EQ(ga->evaluations(), 10);
}

TEST(AskTell, IdsAreUniqueAcrossGenerations) {
  auto ga = MakeGa(10, 3);
  std::set<std::uint64_t> ids;
  while (ga->running()) {
    const std::vector<Candidate> asked = ga->Ask(100);
    for (const Candidate& c : asked) EXPECT_TRUE(ids.insert(c.id).second) << c.id;
    ASSERT_TRUE(ga->Tell(TellAll(asked)).ok());
  }
  EXPECT_EQ(ids.size(), 30u);
  EXPECT_EQ(ids.count(0), 0u) << "0 never names a candidate";
}

TEST(AskTell, TellBeforeAnyAskIsAFailedPrecondition) {
  auto ga = MakeGa();
  const absl::Status status = ga->Tell({{1, 1.0, false}});
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
}

TEST(AskTell, AnIdNeverHandedOutIsRefused) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(3);
  for (std::uint64_t id : {std::uint64_t{0}, asked.back().id + 1, std::uint64_t{999}}) {
    const absl::Status status = ga->Tell({{id, 1.0, false}});
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << id;
    EXPECT_THAT(std::string(status.message()), HasSubstr("results[0].id"));
  }
}

TEST(AskTell, ARepeatedIdIsRefusedWhetherToldBeforeOrTwiceInOneBatch) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(10);
  ASSERT_TRUE(ga->Tell({{asked[0].id, 1.0, false}}).ok());
  absl::Status again = ga->Tell({{asked[0].id, 1.0, false}});
  EXPECT_EQ(again.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(again.message()), HasSubstr("already told"));
  absl::Status twice = ga->Tell({{asked[1].id, 1.0, false}, {asked[1].id, 2.0, false}});
  EXPECT_EQ(twice.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(twice.message()), HasSubstr("repeated"));
}

TEST(AskTell, AnIdOfAFinishedGenerationIsRefused) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(10);
  ASSERT_TRUE(ga->Tell(TellAll(asked)).ok());
  ga->Ask(10);
  const absl::Status status = ga->Tell({{asked[0].id, 1.0, false}});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("generation is over"));
}

TEST(AskTell, ARefusedBatchChangesNothing) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(10);
  const std::string before = ga->SaveState().SerializeAsString();
  // A good result followed by a bad one: neither is applied.
  EXPECT_FALSE(ga->Tell({{asked[0].id, 1.0, false}, {12345, 1.0, false}}).ok());
  EXPECT_EQ(ga->SaveState().SerializeAsString(), before);
  EXPECT_EQ(ga->evaluations(), 0);
}

TEST(AskTell, ANonFiniteFitnessIsRefusedUnlessTheResultIsMarkedFailed) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(10);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    const absl::Status status = ga->Tell({{asked[0].id, bad, false}});
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(status.message()), HasSubstr("results[0].fitness"));
  }
  EXPECT_TRUE(ga->Tell({{asked[0].id, std::numeric_limits<double>::quiet_NaN(), true}}).ok());
}

TEST(AskTell, FailedResultsRankLastAndDoNotStopTheRun) {
  auto ga = MakeGa(10, 3);
  int round = 0;
  while (ga->running()) {
    const std::vector<Candidate> asked = ga->Ask(100);
    std::vector<Result> results;
    for (const Candidate& c : asked) {
      // Every other individual fails, and in generation 1 all of them do.
      const bool failed = round == 1 || c.index % 2 == 1;
      results.push_back({c.id, failed ? 0.0 : Bowl(c.genome), failed});
    }
    ASSERT_TRUE(ga->Tell(results).ok());
    ++round;
  }
  EXPECT_EQ(ga->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  ASSERT_EQ(ga->history().size(), 3u);
  EXPECT_EQ(ga->history()[0].failed, 5);
  EXPECT_EQ(ga->history()[1].failed, 10);
  EXPECT_EQ(ga->history()[1].best_so_far, ga->history()[0].best_so_far);
  ASSERT_TRUE(ga->best().has_value());
  EXPECT_LT(ga->best()->fitness, 0.0) << "a failure (told as 0) never becomes the best";
}

TEST(AskTell, ResultsInAnyOrderAndAnyBatchesGiveTheSameRun) {
  auto in_order = MakeGa(12, 6);
  auto shuffled = MakeGa(12, 6);
  auto in_pieces = MakeGa(12, 6);
  Drive(*in_order, Bowl);
  Drive(*shuffled, Bowl, /*shuffle_seed=*/99);
  Drive(*in_pieces, Bowl, /*shuffle_seed=*/5, /*batch=*/5);
  ExpectSameHistory(in_order->history(), shuffled->history());
  ExpectSameHistory(in_order->history(), in_pieces->history());
  EXPECT_EQ(in_order->SaveState().SerializeAsString(), shuffled->SaveState().SerializeAsString());
  EXPECT_EQ(in_order->SaveState().SerializeAsString(),
            in_pieces->SaveState().SerializeAsString());
}

TEST(AskTell, TheGenerationBudgetEvaluatesExactlyThatManyGenerations) {
  auto ga = MakeGa(10, 4);
  Drive(*ga, Bowl);
  EXPECT_EQ(ga->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(ga->history().size(), 4u);
  EXPECT_EQ(ga->evaluations(), 40);
  EXPECT_TRUE(ga->Ask(10).empty());
}

TEST(AskTell, TheEvaluationBudgetStopsMidGenerationAfterExactlyThatMany) {
  auto ga = MakeGa(10, 0, /*evaluations=*/25);
  Drive(*ga, Bowl);
  EXPECT_EQ(ga->stop_reason(), v1::STOP_REASON_EVALUATION_BUDGET);
  EXPECT_EQ(ga->evaluations(), 25);
  ASSERT_EQ(ga->history().size(), 3u);
  EXPECT_EQ(ga->history()[2].individuals, 5) << "the last row covers the 5 told";
  EXPECT_EQ(ga->history()[2].evaluations, 25);
}

TEST(AskTell, AskNeverHandsOutMoreThanTheEvaluationBudget) {
  auto ga = MakeGa(10, 0, /*evaluations=*/7);
  EXPECT_EQ(ga->Ask(100).size(), 7u);
  EXPECT_TRUE(ga->Ask(100).empty());
}

TEST(AskTell, CancelStopsAskingAndRefusesTells) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(5);
  ga->Cancel();
  EXPECT_EQ(ga->stop_reason(), v1::STOP_REASON_CANCELLED);
  EXPECT_TRUE(ga->Ask(5).empty());
  EXPECT_EQ(ga->Tell(TellAll(asked)).code(), absl::StatusCode::kFailedPrecondition);
  ga->Cancel();  // idempotent
  EXPECT_EQ(ga->stop_reason(), v1::STOP_REASON_CANCELLED);
}

TEST(AskTell, PendingListsTheCandidatesAskedAndNotYetTold) {
  auto ga = MakeGa(10);
  const std::vector<Candidate> asked = ga->Ask(4);
  ASSERT_TRUE(ga->Tell({{asked[1].id, 1.0, false}}).ok());
  const std::vector<Candidate> pending = ga->Pending();
  ASSERT_EQ(pending.size(), 3u);
  EXPECT_EQ(pending[0].id, asked[0].id);
  EXPECT_EQ(pending[1].id, asked[2].id);
  EXPECT_EQ(pending[0].genome.SerializeAsString(), asked[0].genome.SerializeAsString())
      << "same id, same genome";
}

TEST(AskTell, ASavedStateRestoredMidGenerationContinuesBitIdentically) {
  auto original = MakeGa(10, 6);
  Drive(*original, Bowl, 0, 0, /*max_rounds=*/2);
  // Mid-generation: some asked and told, some asked only, some not asked.
  const std::vector<Candidate> asked = original->Ask(6);
  ASSERT_TRUE(original->Tell(absl::MakeConstSpan(TellAll(asked)).subspan(0, 3)).ok());
  std::string bytes;
  ASSERT_TRUE(original->SaveState().SerializeToString(&bytes));

  auto restored = MakeGa(10, 6);
  v1::OptimizerState state;
  ASSERT_TRUE(state.ParseFromString(bytes));
  ASSERT_TRUE(restored->RestoreState(state).ok());
  EXPECT_EQ(restored->Pending().size(), 3u);

  for (Optimizer* o : {static_cast<Optimizer*>(original.get()),
                       static_cast<Optimizer*>(restored.get())}) {
    ASSERT_TRUE(o->Tell(absl::MakeConstSpan(TellAll(asked)).subspan(3)).ok());
    Drive(*o, Bowl);
  }
  ExpectSameHistory(original->history(), restored->history());
  EXPECT_EQ(original->SaveState().SerializeAsString(), restored->SaveState().SerializeAsString());
}

TEST(AskTell, RestoreRefusesAStateOfAnotherOptimizerOrSeed) {
  auto ga = MakeGa(10, 5, 0, /*seed=*/7);
  auto other_seed = MakeGa(10, 5, 0, /*seed=*/8);
  absl::Status status = other_seed->RestoreState(ga->SaveState());
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("state.seed"));

  ConfigurationGaOptions options;
  options.module_count = 5;
  options.seed = 7;
  auto configuration = *ConfigurationGa::Create(options);
  status = configuration->RestoreState(ga->SaveState());
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("state.kind"));
}

// A checkpoint is read from disk: a slot handed out without its genome, a genome of the other
// population or a told fitness that is not a number is refused, naming the slot, before anything
// of the optimizer changes.
TEST(AskTell, RestoreRefusesASlotWithoutItsGenomeOrWithANonFiniteFitnessAndKeepsItsState) {
  auto original = MakeGa(10, 6);
  Drive(*original, Bowl, 0, 0, /*max_rounds=*/2);
  const std::vector<Candidate> asked = original->Ask(6);
  ASSERT_TRUE(original->Tell(absl::MakeConstSpan(TellAll(asked)).subspan(0, 3)).ok());
  const v1::OptimizerState saved = original->SaveState();
  int told = -1, asked_only = -1;
  for (int j = 0; j < saved.slots_size(); ++j) {
    if (saved.slots(j).told() && told < 0) told = j;
    if (saved.slots(j).asked() && !saved.slots(j).told() && asked_only < 0) asked_only = j;
  }
  ASSERT_GE(told, 0);
  ASSERT_GE(asked_only, 0);

  struct Tampering {
    std::function<void(v1::OptimizerState&)> apply;
    std::string message;
  };
  const std::vector<Tampering> tamperings = {
      {[&](v1::OptimizerState& s) { s.mutable_slots(asked_only)->clear_genome(); },
       absl::StrCat("state.slots[", asked_only, "].genome: missing")},
      {[&](v1::OptimizerState& s) { s.mutable_slots(told)->mutable_genome()->mutable_motions(); },
       absl::StrCat("state.slots[", told, "].genome: not a genome of this population")},
      {[&](v1::OptimizerState& s) { s.mutable_slots(told)->set_fitness(std::nan("")); },
       absl::StrCat("state.slots[", told, "].fitness: nan is not a finite number")},
  };
  for (const Tampering& t : tamperings) {
    v1::OptimizerState state = saved;
    t.apply(state);
    auto restored = MakeGa(10, 6);
    const std::string before = restored->SaveState().SerializeAsString();
    const absl::Status status = restored->RestoreState(state);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << t.message;
    EXPECT_EQ(std::string(status.message()), t.message);
    EXPECT_EQ(restored->SaveState().SerializeAsString(), before) << "a refused state changes nothing";
  }
}

TEST(Summarize, GivesBestMeanPopulationStddevOverTheIndividualsThatDidNotFail) {
  GenerationStats stats;
  double best_so_far = 0;
  bool has_best = false;
  Summarize({1.0, 3.0, 100.0, 5.0}, {false, false, true, false}, &stats, &best_so_far, &has_best);
  EXPECT_EQ(stats.individuals, 4);
  EXPECT_EQ(stats.failed, 1);
  EXPECT_EQ(stats.best, 5.0);
  EXPECT_EQ(stats.mean, 3.0);
  EXPECT_DOUBLE_EQ(stats.stddev, std::sqrt(8.0 / 3.0));
  EXPECT_EQ(stats.best_so_far, 5.0);
  Summarize({2.0}, {false}, &stats, &best_so_far, &has_best);
  EXPECT_EQ(stats.best_so_far, 5.0) << "best so far keeps the earlier best";
}

TEST(Summarize, StaysFiniteForFitnessesWhoseSumOrSquaresWouldOverflow) {
  GenerationStats stats;
  double best_so_far = 0;
  bool has_best = false;
  const double huge = 1e308;
  Summarize({huge, huge, -huge, huge}, {false, false, false, false}, &stats, &best_so_far, &has_best);
  EXPECT_TRUE(std::isfinite(stats.mean)) << stats.mean;
  EXPECT_TRUE(std::isfinite(stats.stddev)) << stats.stddev;
  EXPECT_DOUBLE_EQ(stats.mean, 0.5 * huge);
  EXPECT_DOUBLE_EQ(stats.stddev, std::sqrt(0.75) * huge);
  // At the bound of a told distance, the plain sums: exact as before.
  Summarize({1e6, -1e6}, {false, false}, &stats, &best_so_far, &has_best);
  EXPECT_EQ(stats.mean, 0.0);
  EXPECT_EQ(stats.stddev, 1e6);
}

}  // namespace
}  // namespace coevo::opt
