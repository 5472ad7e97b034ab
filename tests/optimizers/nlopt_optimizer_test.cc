// The NLopt adapter: algorithms by name, ask/tell equal to nlopt_optimize itself, cancel,
// exceptions, several instances, and save/restore by replay.
#include "optimizers/nlopt_optimizer.h"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <set>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "optimizer_test_support.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::Bowl;
using testing::Drive;
using testing::ExpectSameHistory;

constexpr int kHidden = 1;  // 8 weights: small and quick
constexpr int kDimension = 8;

NloptOptions Options(const std::string& algorithm, std::int64_t evaluations = 200,
                     int generation_size = 20) {
  NloptOptions options;
  options.algorithm = algorithm;
  options.hidden_size = kHidden;
  options.generation_size = generation_size;
  options.budget.max_generations = 0;
  options.budget.max_evaluations = evaluations;
  options.seed = 21;
  return options;
}

std::unique_ptr<NloptOptimizer> Make(const NloptOptions& options) {
  absl::StatusOr<std::unique_ptr<NloptOptimizer>> o = NloptOptimizer::Create(options);
  EXPECT_TRUE(o.ok()) << o.status();
  return o.ok() ? *std::move(o) : nullptr;
}

std::vector<double> Weights(const v1::Genome& genome) {
  return {genome.controller().weights().begin(), genome.controller().weights().end()};
}

double BowlOf(const std::vector<double>& x) {
  v1::Genome g;
  for (double w : x) g.mutable_controller()->add_weights(w);
  return Bowl(g);
}

// nlopt_optimize called directly, configured as the adapter configures a run.
struct DirectRun {
  std::vector<std::vector<double>> points;
  double best = 0;
};

double RecordingObjective(unsigned n, const double* x, double* gradient, void* data) {
  (void)gradient;
  auto* run = static_cast<DirectRun*>(data);
  run->points.emplace_back(x, x + n);
  return BowlOf(run->points.back());
}

DirectRun RunNloptDirectly(const NloptOptions& options, int max_evaluations) {
  DirectRun run;
  const nlopt_algorithm a = nlopt_algorithm_from_string(options.algorithm.c_str());
  nlopt_opt opt = nlopt_create(a, kDimension);
  nlopt_set_lower_bounds1(opt, -options.weight_bound);
  nlopt_set_upper_bounds1(opt, options.weight_bound);
  nlopt_set_xtol_rel(opt, options.xtol_rel);
  nlopt_set_max_objective(opt, &RecordingObjective, &run);
  nlopt_set_maxeval(opt, max_evaluations);
  nlopt_srand(NloptRunSeed(options, 0, 0));
  std::vector<double> x = NloptStartPoint(options, 0, 0);
  nlopt_optimize(opt, x.data(), &run.best);
  nlopt_destroy(opt);
  return run;
}

TEST(NloptAlgorithms, ListsTheRequiredDerivativeFreeAlgorithmsAndNoGradientBasedOne) {
  std::set<std::string> names;
  for (const NloptAlgorithmInfo& info : ListNloptAlgorithms()) {
    names.insert(info.name);
    EXPECT_FALSE(info.description.empty());
    EXPECT_NE(info.name[1], 'D') << info.name << " needs a gradient";
    EXPECT_THAT(info.description, ::testing::Not(HasSubstr("NOT COMPILED")));
  }
  for (const char* required : {"GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_DIRECT_L", "LN_BOBYQA",
                               "LN_COBYLA", "LN_SBPLX", "LN_NELDERMEAD"}) {
    EXPECT_EQ(names.count(required), 1u) << required;
  }
  EXPECT_FALSE(NloptVersion().empty());
}

TEST(NloptOptions, AnUnknownAlgorithmIsRefusedWithTheAvailableOnes) {
  const absl::Status status = Options("GN_NO_SUCH_THING").Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("nlopt.algorithm"));
  EXPECT_THAT(std::string(status.message()), HasSubstr("LN_BOBYQA"));
}

TEST(NloptOptions, AGradientBasedAlgorithmIsRefused) {
  const absl::Status status = Options("LD_LBFGS").Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("gradient"));
}

TEST(NloptOptions, NamesAreCaseInsensitiveAndMayCarryTheNloptPrefix) {
  EXPECT_TRUE(Options("ln_bobyqa").Validate().ok());
  EXPECT_TRUE(Options("NLOPT_GN_CRS2_LM").Validate().ok());
}

class NloptAskTellVersusDirect : public ::testing::TestWithParam<const char*> {};

TEST_P(NloptAskTellVersusDirect, VisitsTheSamePointsAsNloptOptimizeWithTheSameSeed) {
  constexpr int kEvaluations = 150;
  const NloptOptions options = Options(GetParam(), kEvaluations);
  const DirectRun direct = RunNloptDirectly(options, kEvaluations);

  auto optimizer = Make(options);
  ASSERT_NE(optimizer, nullptr);
  std::vector<std::vector<double>> points;
  while (optimizer->running()) {
    const std::vector<Candidate> asked = optimizer->Ask(10);
    ASSERT_EQ(asked.size(), 1u) << "one instance: one point at a time";
    points.push_back(Weights(asked[0].genome));
    ASSERT_TRUE(optimizer->Tell({{asked[0].id, BowlOf(points.back()), false}}).ok());
  }
  // NLopt may overshoot maxeval a little (CRS2 finishes its step); the budget does not.
  ASSERT_EQ(points.size(), std::min<std::size_t>(kEvaluations, direct.points.size()))
      << optimizer->stop_message();
  double best = -1e300;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(points[i], direct.points[i]) << "evaluation " << i;  // bit for bit
    best = std::max(best, BowlOf(direct.points[i]));
  }
  ASSERT_TRUE(optimizer->best().has_value());
  EXPECT_EQ(optimizer->best()->fitness, best);
  if (direct.points.size() == points.size()) {
    EXPECT_EQ(best, direct.best);
  }
}

INSTANTIATE_TEST_SUITE_P(RequiredAlgorithms, NloptAskTellVersusDirect,
                         ::testing::Values("GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_DIRECT_L",
                                           "LN_BOBYQA", "LN_COBYLA", "LN_SBPLX",
                                           "LN_NELDERMEAD"));

TEST(NloptAskTell, EveryListedAlgorithmRunsThroughAskTellWithoutError) {
  for (const NloptAlgorithmInfo& info : ListNloptAlgorithms()) {
    auto optimizer = Make(Options(info.name, /*evaluations=*/40, /*generation_size=*/10));
    ASSERT_NE(optimizer, nullptr) << info.name;
    Drive(*optimizer, Bowl);
    EXPECT_NE(optimizer->stop_reason(), v1::STOP_REASON_ERROR)
        << info.name << ": " << optimizer->stop_message();
    EXPECT_GT(optimizer->evaluations(), 0) << info.name;
  }
}

TEST(NloptAskTell, CancelInTheMiddleStopsCleanly) {
  auto optimizer = Make(Options("GN_CRS2_LM", 1000));
  for (int i = 0; i < 30; ++i) {
    const std::vector<Candidate> asked = optimizer->Ask(1);
    ASSERT_TRUE(optimizer->Tell({{asked[0].id, Bowl(asked[0].genome), false}}).ok());
  }
  const std::vector<Candidate> pending = optimizer->Ask(1);  // NLopt now blocks on this point
  ASSERT_EQ(pending.size(), 1u);
  const auto start = std::chrono::steady_clock::now();
  optimizer->Cancel();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  EXPECT_EQ(optimizer->stop_reason(), v1::STOP_REASON_CANCELLED);
  EXPECT_TRUE(optimizer->Ask(1).empty());
  EXPECT_EQ(optimizer->Tell({{pending[0].id, 1.0, false}}).code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(optimizer->evaluations(), 30);
}

TEST(NloptAskTell, DestroyingItWhileNloptWaitsForAPointDoesNotHang) {
  const auto start = std::chrono::steady_clock::now();
  {
    NloptOptions options = Options("LN_SBPLX", 1000);
    options.instances = 4;
    auto optimizer = Make(options);
    ASSERT_EQ(optimizer->Ask(10).size(), 4u);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
}

TEST(NloptAskTell, AnExceptionInTheObjectiveStopsNloptAndComesBackAsAStatus) {
  int calls = 0;
  const auto throwing = [&](const std::vector<double>& x) -> double {
    if (++calls == 5) throw std::runtime_error("objective exploded");
    return BowlOf(x);
  };
  absl::StatusOr<NloptRunResult> result = NloptMaximize(Options("LN_BOBYQA"), throwing, 100);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("objective exploded"));
  EXPECT_EQ(calls, 5) << "NLopt stopped at once";

  // The thread's NLopt is fine afterwards.
  absl::StatusOr<NloptRunResult> again =
      NloptMaximize(Options("LN_BOBYQA"), [](const std::vector<double>& x) { return BowlOf(x); },
                    100);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_GT(again->evaluations, 5);
  EXPECT_GT(again->fitness, -1e-6) << "the bowl's top is 0";
}

TEST(NloptAskTell, SeveralInstancesHandOutOnePointEachFromIndependentSeeds) {
  NloptOptions options = Options("GN_CRS2_LM", 400, 6);
  options.instances = 3;
  auto optimizer = Make(options);
  const std::vector<Candidate> asked = optimizer->Ask(10);
  ASSERT_EQ(asked.size(), 3u) << "one pending point per instance";
  std::set<std::vector<double>> distinct;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(asked[i].index, i) << "slot i belongs to instance i";
    distinct.insert(Weights(asked[i].genome));
  }
  EXPECT_EQ(distinct.size(), 3u);
  // Telling instance 1 gives its next slot, 1 + 3.
  ASSERT_TRUE(optimizer->Tell({{asked[1].id, Bowl(asked[1].genome), false}}).ok());
  const std::vector<Candidate> next = optimizer->Ask(10);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].index, 4);
}

TEST(NloptAskTell, TheOrderOfTellsAcrossInstancesDoesNotChangeTheRun) {
  NloptOptions options = Options("GN_ISRES", 300, 12);
  options.instances = 4;
  auto in_order = Make(options);
  auto shuffled = Make(options);
  Drive(*in_order, Bowl);
  Drive(*shuffled, Bowl, /*shuffle_seed=*/17, /*batch=*/1);
  ExpectSameHistory(in_order->history(), shuffled->history());
  EXPECT_EQ(in_order->SaveState().SerializeAsString(), shuffled->SaveState().SerializeAsString());
}

TEST(NloptAskTell, ASavedStateRestoresByReplayAndContinuesIdentically) {
  NloptOptions options = Options("GN_CRS2_LM", 500, 20);
  options.instances = 2;
  auto original = Make(options);
  Drive(*original, Bowl, 0, 0, /*max_rounds=*/55);  // mid-generation, a point pending
  const std::vector<Candidate> pending = original->Ask(1);
  ASSERT_EQ(pending.size(), 1u);
  std::string bytes;
  ASSERT_TRUE(original->SaveState().SerializeToString(&bytes));
  v1::OptimizerState state;
  ASSERT_TRUE(state.ParseFromString(bytes));

  auto restored = Make(options);
  const absl::Status status = restored->RestoreState(state);
  ASSERT_TRUE(status.ok()) << status;
  ASSERT_EQ(restored->Pending().size(), original->Pending().size());
  for (NloptOptimizer* o : {original.get(), restored.get()}) {
    ASSERT_TRUE(o->Tell({{pending[0].id, Bowl(pending[0].genome), false}}).ok());
    Drive(*o, Bowl);
  }
  EXPECT_EQ(original->stop_reason(), v1::STOP_REASON_EVALUATION_BUDGET);
  ExpectSameHistory(original->history(), restored->history());
  EXPECT_EQ(original->SaveState().SerializeAsString(), restored->SaveState().SerializeAsString());
}

TEST(NloptAskTell, RestoreRefusesAHistoryThatDoesNotReplay) {
  auto original = Make(Options("LN_BOBYQA", 100));
  Drive(*original, Bowl, 0, 0, /*max_rounds=*/10);
  v1::OptimizerState state = original->SaveState();
  state.mutable_nlopt_instances(0)->mutable_told(3)->set_point_fingerprint(42);
  auto restored = Make(Options("LN_BOBYQA", 100));
  const absl::Status status = restored->RestoreState(state);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("replay diverged at value 3"));
  EXPECT_FALSE(restored->running());
}

TEST(NloptAskTell, ARunThatMeetsItsStoppingCriteriaEndsConverged) {
  NloptOptions options = Options("LN_BOBYQA", 0, 20);
  options.budget.max_generations = 100;
  auto optimizer = Make(options);
  Drive(*optimizer, Bowl);
  EXPECT_EQ(optimizer->stop_reason(), v1::STOP_REASON_CONVERGED) << optimizer->stop_message();
  EXPECT_THAT(optimizer->stop_message(), HasSubstr("LN_BOBYQA finished"));
  EXPECT_LT(optimizer->evaluations(), 2000);
  EXPECT_GT(optimizer->best()->fitness, -1e-6) << "the bowl's top is 0";
}

TEST(NloptAskTell, RestartKeepsGoingFromANewSeededPointAfterConvergence) {
  NloptOptions options = Options("LN_BOBYQA", 0, 20);
  options.budget.max_generations = 100;
  options.restart = true;
  auto optimizer = Make(options);
  bool saw_second_start = false;
  const std::vector<double> second_start = NloptStartPoint(options, 0, 1);
  Drive(*optimizer, [&](const v1::Genome& g) {
    saw_second_start |= Weights(g) == second_start;
    return Bowl(g);
  });
  EXPECT_EQ(optimizer->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(optimizer->evaluations(), 2000);
  EXPECT_TRUE(saw_second_start);
}

TEST(NloptAskTell, AFailedEvaluationIsToldToNloptAsTheFailureFitness) {
  NloptOptions options = Options("LN_COBYLA");
  options.failure_fitness = -5;
  auto optimizer = Make(options);
  const std::vector<Candidate> asked = optimizer->Ask(1);
  ASSERT_TRUE(optimizer->Tell({{asked[0].id, 0.0, true}}).ok());
  EXPECT_TRUE(optimizer->running()) << "a failure does not stop the run";
  EXPECT_EQ(optimizer->SaveState().nlopt_instances(0).told(0).value(), -5);
  EXPECT_EQ(optimizer->history().size(), 0u);
  EXPECT_FALSE(optimizer->best().has_value());
}

}  // namespace
}  // namespace coevo::opt
