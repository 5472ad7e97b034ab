// The co-evolution coordinator with a FakeEvaluator: pairing, credit, budgets, faults, order
// independence and save/restore.
#include "optimizers/coevolution.h"

#include <atomic>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "model/controller.h"
#include "coevolution_test_support.h"
#include "optimizer_test_support.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::DrivePairs;
using testing::ExpectSameHistory;
using testing::FakeDistance;
using testing::FakeEvaluator;
using testing::EvaluatePairs;
using testing::MakeCoevolution;

constexpr int kModules = 5;

CoevolutionOptions SmallOptions(CoevolutionMode mode = CoevolutionMode::kCoevolution,
                                int generations = 5) {
  CoevolutionOptions options;
  options.mode = mode;
  options.seed = 2014;
  options.budget.max_generations = generations;
  options.configuration.module_count = kModules;
  options.configuration.population_size = 12;
  options.controller_ga.population_size = 10;
  options.controller_ga.hidden_size = 1;
  options.nlopt.hidden_size = 1;
  options.nlopt.generation_size = 10;
  return options;
}

std::string Bytes(const google::protobuf::Message& m) { return m.SerializeAsString(); }

TEST(CoevolutionOptions, AreRefusedNamingTheField) {
  CoevolutionOptions options = SmallOptions();
  options.seed.reset();
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("seed"));
  options = SmallOptions();
  options.configuration.module_count = 0;
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()),
              HasSubstr("module_count"));
  options.mode = CoevolutionMode::kControllers;  // no configuration population: not needed
  EXPECT_TRUE(Coevolution::Create(options).ok());
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "LD_MMA";
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()),
              HasSubstr("gradient"));
}

TEST(ControllerOptimizers, EveryRowMakesTheControllerOptimizerItsSavedStateNames) {
  ASSERT_EQ(ControllerOptimizers().size(), 4u);
  for (const auto& row : ControllerOptimizers()) {
    CoevolutionOptions options = SmallOptions();
    options.controller_optimizer = row.kind;
    auto c = Coevolution::Create(options);
    ASSERT_TRUE(c.ok()) << row.name << ": " << c.status();
    EXPECT_EQ((*c)->SaveState().controller_optimizer_kind(), row.name);
    EXPECT_EQ((*FindControllerOptimizer(row.kind))->name, row.name);
    // A state saved by one optimizer is refused by a co-evolution of another.
    CoevolutionOptions other = options;
    other.controller_optimizer =
        row.kind == v1::CONTROLLER_OPTIMIZER_GA ? v1::CONTROLLER_OPTIMIZER_NLOPT : v1::CONTROLLER_OPTIMIZER_GA;
    auto d = Coevolution::Create(other);
    ASSERT_TRUE(d.ok());
    EXPECT_THAT(std::string((*d)->RestoreState((*c)->SaveState()).message()), HasSubstr("controller_optimizer_kind"));
  }
  const CoevolutionOptions defaults;
  EXPECT_EQ(defaults.controller_optimizer, v1::CONTROLLER_OPTIMIZER_GA);
}

// The spec side of the table: a spec resolved by every row reads back as the options structs'
// own defaults (the defaults live there alone), whichever optimizer it selects.
TEST(ControllerOptimizers, ASpecResolvedByEveryRowReadsBackAsTheOptionsDefaults) {
  v1::ExperimentSpec spec;
  spec.set_hidden_size(model::kDefaultHiddenSize);
  for (const auto& row : ControllerOptimizers()) {
    ASSERT_TRUE(row.resolve && row.population && row.set_population && row.read && row.validate && row.create)
        << row.name;
    row.resolve(&spec);
  }
  CoevolutionOptions read;
  // So that read must set them.
  read.controller_ga.population_size = read.nlopt.generation_size = read.external_controllers.population_size = 0;
  for (const auto& row : ControllerOptimizers()) row.read(spec, &read);
  const CoevolutionOptions d;
  EXPECT_EQ(read.controller_ga.population_size, d.controller_ga.population_size);
  EXPECT_EQ(read.controller_ga.hidden_size, d.controller_ga.hidden_size);
  EXPECT_EQ(read.controller_ga.mutation_rate, d.controller_ga.mutation_rate);
  EXPECT_EQ(read.controller_ga.weight_bound, d.controller_ga.weight_bound);
  EXPECT_EQ(read.controller_ga.centre, d.controller_ga.centre);
  EXPECT_EQ(read.controller_ga.min_stddev, d.controller_ga.min_stddev);
  EXPECT_EQ(read.controller_ga.elite_count, d.controller_ga.elite_count);
  EXPECT_EQ(read.nlopt.algorithm, d.nlopt.algorithm);
  EXPECT_EQ(read.nlopt.local_algorithm, d.nlopt.local_algorithm);
  EXPECT_EQ(read.nlopt.hidden_size, d.nlopt.hidden_size);
  EXPECT_EQ(read.nlopt.weight_bound, d.nlopt.weight_bound);
  EXPECT_EQ(read.nlopt.instances, d.nlopt.instances);
  EXPECT_EQ(read.nlopt.generation_size, d.nlopt.generation_size);
  EXPECT_EQ(read.nlopt.nlopt_population, d.nlopt.nlopt_population);
  EXPECT_EQ(read.nlopt.xtol_rel, d.nlopt.xtol_rel);
  EXPECT_EQ(read.nlopt.ftol_rel, d.nlopt.ftol_rel);
  EXPECT_EQ(read.nlopt.restart, d.nlopt.restart);
  EXPECT_EQ(read.external_controllers.population_size, d.external_controllers.population_size);
  EXPECT_EQ(read.external_controllers.hidden_size, d.external_controllers.hidden_size);
  EXPECT_EQ(read.external_controllers.weight_bound, d.external_controllers.weight_bound);
  // Each row's population, as --population sets it.
  for (const auto& row : ControllerOptimizers()) {
    row.set_population(7, &spec);
    EXPECT_EQ(row.population(spec), 7u) << row.population_field;
  }
}

TEST(ControllerOptimizers, AnAlgorithmNameChoosesARowByItsNameOrAnAlgorithmOfTheFamilyRow) {
  v1::ExperimentSpec spec;
  ASSERT_TRUE(ChooseControllerOptimizer("ga", &spec).ok());
  EXPECT_EQ(spec.controller_optimizer(), v1::CONTROLLER_OPTIMIZER_GA);
  EXPECT_EQ(ControllerOptimizerLabel(spec), "ga");
  ASSERT_TRUE(ChooseControllerOptimizer("LN_COBYLA", &spec).ok());
  EXPECT_EQ(spec.controller_optimizer(), v1::CONTROLLER_OPTIMIZER_NLOPT);
  EXPECT_EQ(spec.nlopt().algorithm(), "LN_COBYLA");
  EXPECT_EQ(ControllerOptimizerLabel(spec), "LN_COBYLA");
  // A family row is taken by its algorithms only: "nlopt" is an (unknown) NLopt algorithm, which
  // the spec's validation refuses naming nlopt.algorithm.
  ASSERT_TRUE(ChooseControllerOptimizer("nlopt", &spec).ok());
  EXPECT_EQ(spec.nlopt().algorithm(), "nlopt");
}

TEST(ControllerOptimizers, AnUnknownKindIsRefusedNamingTheField) {
  CoevolutionOptions options = SmallOptions();
  options.controller_optimizer = static_cast<v1::ControllerOptimizer>(7);
  EXPECT_EQ(std::string(Coevolution::Create(options).status().message()),
            "controller_optimizer: unknown value 7; expected one of ga (1), nlopt (2), external (3), random_search (4)");
}

TEST(CoevolutionOptions, PolicyNamesRoundTrip) {
  EXPECT_EQ(*ParseMode("controllers"), CoevolutionMode::kControllers);
  EXPECT_EQ(*ParseCollaboratorPolicy("best_and_random"), CollaboratorPolicy::kBestAndRandom);
  EXPECT_EQ(*ParseCreditPolicy("mean"), CreditPolicy::kMean);
  EXPECT_THAT(std::string(ParseCreditPolicy("median").status().message()),
              HasSubstr("expected one of max, mean"));
}

TEST(Coevolution, ControllersModePairsEveryControllerWithTheEmptyMotionSequence) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kControllers));
  EXPECT_EQ(c->configuration_optimizer(), nullptr);
  const std::vector<PairCandidate> pairs = c->AskPairs(1000);
  ASSERT_EQ(pairs.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(pairs[i].population, v1::POPULATION_CONTROLLERS);
    EXPECT_EQ(pairs[i].index, i);
    EXPECT_EQ(pairs[i].pair.motions().actions_size(), 0);
    EXPECT_EQ(pairs[i].pair.controller().weights_size(), 8);
  }
  EXPECT_TRUE(c->AskPairs(1000).empty()) << "the generation awaits its results";
}

TEST(Coevolution, RandomCollaboratorsComeFromTheOtherPopulationsCurrentGeneration) {
  auto c = MakeCoevolution(SmallOptions());
  const std::vector<PairCandidate> pairs = c->AskPairs(1000);
  ASSERT_EQ(pairs.size(), 22u) << "10 controllers and 12 configurations, one pair each";
  std::set<std::string> controllers, configurations;
  for (const PairCandidate& p : pairs) {
    if (p.population == v1::POPULATION_CONTROLLERS) controllers.insert(Bytes(p.pair.controller()));
    if (p.population == v1::POPULATION_CONFIGURATION) configurations.insert(Bytes(p.pair.motions()));
  }
  EXPECT_EQ(controllers.size(), 10u);
  for (const PairCandidate& p : pairs) {
    if (p.population == v1::POPULATION_CONTROLLERS) {
      EXPECT_EQ(configurations.count(Bytes(p.pair.motions())), 1u);
    } else {
      EXPECT_EQ(controllers.count(Bytes(p.pair.controller())), 1u);
    }
  }
  // Pairs come controllers first, and their ids follow pair order.
  EXPECT_EQ(pairs[0].population, v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(pairs[10].population, v1::POPULATION_CONFIGURATION);
  for (std::size_t i = 1; i < pairs.size(); ++i) EXPECT_EQ(pairs[i].id, pairs[0].id + i);
}

// Per individual, the distances of every pair it took part in (as primary or collaborator).
std::map<std::pair<int, int>, std::vector<double>> Participations(
    const std::vector<PairCandidate>& pairs) {
  std::map<std::string, int> controller_index, configuration_index;
  for (const PairCandidate& p : pairs) {
    if (p.population == v1::POPULATION_CONTROLLERS) {
      controller_index[Bytes(p.pair.controller())] = p.index;
    } else {
      configuration_index[Bytes(p.pair.motions())] = p.index;
    }
  }
  std::map<std::pair<int, int>, std::vector<double>> out;
  for (const PairCandidate& p : pairs) {
    const double d = FakeDistance(p.pair);
    out[{v1::POPULATION_CONTROLLERS, controller_index.at(Bytes(p.pair.controller()))}].push_back(d);
    out[{v1::POPULATION_CONFIGURATION, configuration_index.at(Bytes(p.pair.motions()))}].push_back(
        d);
  }
  return out;
}

TEST(Coevolution, MaxCreditIsTheBestAnIndividualScoredAsPrimaryOrCollaborator) {
  auto c = MakeCoevolution(SmallOptions());
  const std::vector<PairCandidate> pairs = c->AskPairs(1000);
  std::vector<PairResult> results = EvaluatePairs(pairs);
  results.pop_back();  // keep the generation open to read the credits
  ASSERT_TRUE(c->TellPairs(results).ok());
  std::vector<PairCandidate> told(pairs.begin(), pairs.end() - 1);
  int checked_with_two = 0;
  for (const auto& [who, distances] : Participations(told)) {
    const auto credit = c->CreditOf(static_cast<v1::Population>(who.first), who.second);
    ASSERT_TRUE(credit.has_value());
    EXPECT_EQ(*credit, *std::max_element(distances.begin(), distances.end()));
    checked_with_two += distances.size() >= 2;
  }
  EXPECT_GT(checked_with_two, 5) << "collaborators are credited too";
}

TEST(Coevolution, MeanCreditIsTheMeanOfAnIndividualsEvaluations) {
  CoevolutionOptions options = SmallOptions();
  options.credit = CreditPolicy::kMean;
  auto c = MakeCoevolution(options);
  const std::vector<PairCandidate> pairs = c->AskPairs(1000);
  std::vector<PairResult> results = EvaluatePairs(pairs);
  results.pop_back();
  ASSERT_TRUE(c->TellPairs(results).ok());
  std::vector<PairCandidate> told(pairs.begin(), pairs.end() - 1);
  for (const auto& [who, distances] : Participations(told)) {
    double sum = 0;
    for (double d : distances) sum += d;
    EXPECT_NEAR(*c->CreditOf(static_cast<v1::Population>(who.first), who.second),
                sum / distances.size(), 1e-12);
  }
}

TEST(Coevolution, TheGaIsToldTheCreditsOfTheWholeGeneration) {
  auto c = MakeCoevolution(SmallOptions());
  const std::vector<PairCandidate> pairs = c->AskPairs(1000);
  const auto participations = Participations(pairs);
  ASSERT_TRUE(c->TellPairs(EvaluatePairs(pairs)).ok());
  double best_controller = -1;
  for (const auto& [who, distances] : participations) {
    if (who.first != v1::POPULATION_CONTROLLERS) continue;
    best_controller = std::max(best_controller, *std::max_element(distances.begin(), distances.end()));
  }
  ASSERT_EQ(c->controller_optimizer()->history().size(), 1u);
  EXPECT_EQ(c->controller_optimizer()->history()[0].best, best_controller);
  ASSERT_EQ(c->history().size(), 2u);
  EXPECT_EQ(c->history()[1].population, v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(c->history()[1].best, best_controller);
}

TEST(Coevolution, BestPolicyPairsWithTheOtherPopulationsPreviousBest) {
  CoevolutionOptions options = SmallOptions();
  options.collaborators = CollaboratorPolicy::kBest;
  auto c = MakeCoevolution(options);
  const std::vector<PairCandidate> first = c->AskPairs(1000);
  ASSERT_EQ(first.size(), 22u);
  const auto participations = Participations(first);
  ASSERT_TRUE(c->TellPairs(EvaluatePairs(first)).ok());
  // In generation 0 there is no previous best: random collaborators, credited as such.
  int best_configuration = -1;
  double best = -1;
  for (const auto& [who, distances] : participations) {
    const double m = *std::max_element(distances.begin(), distances.end());
    if (who.first == v1::POPULATION_CONFIGURATION && m > best) {
      best = m;
      best_configuration = who.second;
    }
  }
  std::string best_motions;
  for (const PairCandidate& p : first) {
    if (p.population == v1::POPULATION_CONFIGURATION && p.index == best_configuration) {
      best_motions = Bytes(p.pair.motions());
    }
  }
  const std::vector<PairCandidate> second = c->AskPairs(1000);
  ASSERT_EQ(second.size(), 22u);
  for (const PairCandidate& p : second) {
    if (p.population == v1::POPULATION_CONTROLLERS) {
      EXPECT_EQ(Bytes(p.pair.motions()), best_motions) << "controller " << p.index;
    }
  }
}

TEST(Coevolution, BestAndRandomGivesTwoPairsPerIndividual) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 3);
  options.collaborators = CollaboratorPolicy::kBestAndRandom;
  auto c = MakeCoevolution(options);
  EXPECT_EQ(c->AskPairs(1000).size(), 44u);
  c = MakeCoevolution(options);
  DrivePairs(*c);
  EXPECT_EQ(c->evaluations(), 3 * 44);
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
}

TEST(Coevolution, RunRecordsARowPerGenerationAndPopulationUpToTheBudget) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kCoevolution, 6));
  FakeEvaluator evaluator;
  std::vector<GenerationStats> streamed;
  RunOptions run;
  run.on_generation = [&](const GenerationStats& row) { streamed.push_back(row); };
  ASSERT_TRUE(c->Run(evaluator, run).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(c->generation(), 5);
  ASSERT_EQ(c->history().size(), 12u);
  ExpectSameHistory(streamed, c->history());
  for (int g = 0; g < 6; ++g) {
    const GenerationStats& configuration = c->history()[2 * g];
    const GenerationStats& controllers = c->history()[2 * g + 1];
    EXPECT_EQ(configuration.population, v1::POPULATION_CONFIGURATION);
    EXPECT_EQ(controllers.population, v1::POPULATION_CONTROLLERS);
    EXPECT_EQ(configuration.generation, g);
    EXPECT_EQ(configuration.individuals, 12);
    EXPECT_EQ(controllers.individuals, 10);
    EXPECT_EQ(controllers.evaluations, 22 * (g + 1));
    EXPECT_GE(controllers.best_so_far, controllers.best);
    EXPECT_GE(controllers.best, controllers.mean);
  }
  EXPECT_EQ(evaluator.evaluated, 6 * 22);
}

TEST(Coevolution, TheEvaluationBudgetStopsAfterExactlyThatManyEvaluations) {
  CoevolutionOptions options = SmallOptions();
  options.budget.max_generations = 0;
  options.budget.max_evaluations = 50;  // two generations of 22, then 6
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_EVALUATION_BUDGET);
  EXPECT_EQ(c->evaluations(), 50);
  EXPECT_EQ(evaluator.evaluated, 50);
  // Partial rows for generation 2: its first 6 pairs are controllers 0..5 with random
  // configurations, which are credited as collaborators.
  ASSERT_EQ(c->history().size(), 6u);
  const GenerationStats& configurations = c->history()[4];
  const GenerationStats& controllers = c->history()[5];
  EXPECT_EQ(controllers.generation, 2);
  EXPECT_EQ(controllers.population, v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(controllers.individuals, 6);
  EXPECT_EQ(configurations.population, v1::POPULATION_CONFIGURATION);
  EXPECT_GE(configurations.individuals, 1);
  EXPECT_LE(configurations.individuals, 6);
  EXPECT_EQ(controllers.evaluations, 50);
}

TEST(Coevolution, TheBestPairIsTheHighestDistanceEvaluatedWithItsEvaluation) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kCoevolution, 4));
  double best = -1;
  while (c->running()) {
    const std::vector<PairCandidate> asked = c->AskPairs(1000);
    for (const PairCandidate& p : asked) best = std::max(best, FakeDistance(p.pair));
    ASSERT_TRUE(c->TellPairs(EvaluatePairs(asked)).ok());
  }
  ASSERT_TRUE(c->best_pair().has_value());
  EXPECT_EQ(c->best_pair()->evaluation.distance_cm(), best);
  EXPECT_EQ(FakeDistance(c->best_pair()->pair), best);
  EXPECT_EQ(c->history().back().best_so_far, std::max(c->history()[c->history().size() - 2].best_so_far,
                                                      c->history().back().best_so_far));
}

TEST(Coevolution, FailingEvaluationsDoNotStopARun) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kCoevolution, 5));
  FakeEvaluator evaluator;
  evaluator.fail_one_in = 3;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(c->evaluations(), 5 * 22);
  ASSERT_TRUE(c->best_pair().has_value());
  EXPECT_FALSE(c->best_pair()->evaluation.failed());
}

TEST(Coevolution, ARunWhereEveryEvaluationFailsStillEnds) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kControllers, 3));
  FakeEvaluator evaluator;
  evaluator.fail_everything = true;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  ASSERT_EQ(c->history().size(), 3u);
  EXPECT_EQ(c->history()[0].failed, 10);
  EXPECT_FALSE(c->best_pair().has_value());
}

TEST(Coevolution, ANanDistanceFromTheEvaluatorIsToldAsFailed) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kControllers, 3));
  FakeEvaluator evaluator;
  evaluator.nan_one_in = 2;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  int failed = 0;
  for (const GenerationStats& row : c->history()) {
    failed += row.failed;
    EXPECT_TRUE(std::isfinite(row.mean));
  }
  EXPECT_GT(failed, 0);
}

TEST(Coevolution, ADistanceBeyondTenKilometresFromTheEvaluatorIsToldAsFailed) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kCoevolution, 3));
  FakeEvaluator evaluator;
  evaluator.huge_one_in = 3;
  ASSERT_TRUE(c->Run(evaluator).ok());
  int failed = 0;
  for (const GenerationStats& row : c->history()) {
    failed += row.failed;
    EXPECT_TRUE(std::isfinite(row.mean) && std::isfinite(row.stddev));
    EXPECT_LE(row.best, eval::kMaxDistanceCm);
  }
  EXPECT_GT(failed, 0);
  ASSERT_TRUE(c->best_pair().has_value());
  EXPECT_LE(c->best_pair()->evaluation.distance_cm(), eval::kMaxDistanceCm);
}

TEST(Coevolution, AThrowingEvaluatorIsReportedAndTheRunResumesWhereItWas) {
  const CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 4);
  auto reference = MakeCoevolution(options);
  FakeEvaluator good;
  ASSERT_TRUE(reference->Run(good).ok());

  auto c = MakeCoevolution(options);
  FakeEvaluator flaky;
  flaky.throw_on_call = 2;
  const absl::Status thrown = c->Run(flaky);
  EXPECT_EQ(thrown.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(thrown.message()), HasSubstr("fake evaluator exploded"));
  EXPECT_TRUE(c->running());
  EXPECT_FALSE(c->PendingPairs().empty()) << "the batch stays pending";
  flaky.error_on_call = 3;
  const absl::Status error = c->Run(flaky);
  EXPECT_EQ(error.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(error.message()), HasSubstr("fake evaluator is down"));
  ASSERT_TRUE(c->Run(flaky).ok());
  ExpectSameHistory(c->history(), reference->history());
  EXPECT_EQ(Bytes(c->SaveState()), Bytes(reference->SaveState()));
}

TEST(Coevolution, TellPairsRefusesUnknownRepeatedNonFiniteAndUnboundedResults) {
  auto c = MakeCoevolution(SmallOptions());
  PairResult early;
  early.id = 1;
  EXPECT_EQ(c->TellPairs({early}).code(), absl::StatusCode::kFailedPrecondition);
  const std::vector<PairCandidate> asked = c->AskPairs(3);
  std::vector<PairResult> results = EvaluatePairs(asked);
  PairResult unknown = results[0];
  unknown.id = 999;
  EXPECT_EQ(c->TellPairs({unknown}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c->TellPairs({results[0], results[0]}).code(), absl::StatusCode::kInvalidArgument);
  PairResult nan = results[1];
  nan.evaluation.set_distance_cm(std::numeric_limits<double>::quiet_NaN());
  const absl::Status status = c->TellPairs({nan});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("distance_cm"));
  // Two told distances of 1e308 would sum to infinity in a mean credit: refused as the service does.
  PairResult huge = results[1];
  huge.evaluation.set_distance_cm(1e308);
  const absl::Status beyond = c->TellPairs({huge});
  EXPECT_EQ(beyond.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(beyond.message()), HasSubstr("results[0].evaluation.distance_cm: 1e+308 is beyond the bound"));
  EXPECT_EQ(c->evaluations(), 0) << "refused batches change nothing";
  ASSERT_TRUE(c->TellPairs({results[0]}).ok());
  EXPECT_EQ(c->TellPairs({results[0]}).code(), absl::StatusCode::kInvalidArgument);
}

TEST(Coevolution, TheSameSeedGivesTheSameRunWhateverTheOrderAndBatchingOfTells) {
  testing::ExpectTheSameRunWhateverTheOrderAndBatchingOfTells(SmallOptions(CoevolutionMode::kCoevolution, 6));
}

TEST(Coevolution, TheSameSeedGivesTheSameRunWhateverTheEvaluatorsBatchSize) {
  const CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 5);
  auto whole = MakeCoevolution(options);
  auto small = MakeCoevolution(options);
  FakeEvaluator e1, e2;
  ASSERT_TRUE(whole->Run(e1).ok());
  RunOptions run;
  run.max_batch = 3;
  ASSERT_TRUE(small->Run(e2, run).ok());
  EXPECT_GT(e2.calls, e1.calls);
  ExpectSameHistory(whole->history(), small->history());
  EXPECT_EQ(Bytes(whole->SaveState()), Bytes(small->SaveState()));
}

TEST(Coevolution, ADifferentSeedGivesADifferentRun) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 3);
  auto a = MakeCoevolution(options);
  options.seed = 2015;
  auto b = MakeCoevolution(options);
  DrivePairs(*a);
  DrivePairs(*b);
  EXPECT_NE(ToProto(a->history().back()).SerializeAsString(),
            ToProto(b->history().back()).SerializeAsString());
}

void ExpectRestoredRunContinuesBitIdentically(const CoevolutionOptions& options,
                                              int rounds_before_save) {
  auto original = MakeCoevolution(options);
  // Some generations, then half of one more generation's pairs asked and a third told.
  DrivePairs(*original, 0, 0, rounds_before_save);
  const std::vector<PairCandidate> asked = original->AskPairs(1 << 20);
  ASSERT_FALSE(asked.empty());
  const std::vector<PairResult> results = EvaluatePairs(asked);
  const std::size_t told = results.size() / 3;
  ASSERT_TRUE(original->TellPairs(absl::MakeConstSpan(results).subspan(0, told)).ok());

  std::string bytes;
  ASSERT_TRUE(original->SaveState().SerializeToString(&bytes));
  v1::CoevolutionState state;
  ASSERT_TRUE(state.ParseFromString(bytes));
  auto restored = MakeCoevolution(options);
  const absl::Status status = restored->RestoreState(state);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(restored->PendingPairs().size(), original->PendingPairs().size());

  for (Coevolution* c : {original.get(), restored.get()}) {
    ASSERT_TRUE(c->TellPairs(absl::MakeConstSpan(results).subspan(told)).ok());
    FakeEvaluator evaluator;
    ASSERT_TRUE(c->Run(evaluator).ok());
  }
  EXPECT_EQ(original->stop_reason(), restored->stop_reason());
  ExpectSameHistory(original->history(), restored->history());
  EXPECT_EQ(Bytes(original->SaveState()), Bytes(restored->SaveState()));
  ASSERT_TRUE(original->best_pair().has_value());
  EXPECT_EQ(Bytes(original->best_pair()->evaluation), Bytes(restored->best_pair()->evaluation));
}

TEST(Coevolution, ARunSavedMidGenerationAndRestoredContinuesBitIdentically) {
  ExpectRestoredRunContinuesBitIdentically(SmallOptions(CoevolutionMode::kCoevolution, 6), 3);
}

TEST(Coevolution, ARunWithBestAndMeanSavedAndRestoredContinuesBitIdentically) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 5);
  options.collaborators = CollaboratorPolicy::kBestAndRandom;
  options.credit = CreditPolicy::kMean;
  ExpectRestoredRunContinuesBitIdentically(options, 2);
}

TEST(Coevolution, AnNloptRunSavedMidGenerationAndRestoredContinuesBitIdentically) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 5);
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "GN_CRS2_LM";
  options.nlopt.instances = 2;
  ExpectRestoredRunContinuesBitIdentically(options, 17);
}

TEST(Coevolution, RestoreRefusesAStateFromOtherOptions) {
  auto c = MakeCoevolution(SmallOptions());
  CoevolutionOptions other = SmallOptions();
  other.credit = CreditPolicy::kMean;
  auto d = MakeCoevolution(other);
  const absl::Status status = d->RestoreState(c->SaveState());
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("state.credit"));
}

// A checkpoint is read from disk: a task that names a member or a partner outside this run's
// populations, a partner that was never saved, or a distance that is not a number is refused,
// naming the task, before anything of the run changes.
TEST(Coevolution, RestoreRefusesATaskOutsideThePopulationsOrANonFiniteDistanceAndKeepsItsState) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 6);
  options.collaborators = CollaboratorPolicy::kBestAndRandom;
  auto original = MakeCoevolution(options);
  DrivePairs(*original, 0, 0, 3);
  const std::vector<PairCandidate> asked = original->AskPairs(1 << 20);
  ASSERT_FALSE(asked.empty());
  const std::vector<PairResult> results = EvaluatePairs(asked);
  ASSERT_TRUE(original->TellPairs(absl::MakeConstSpan(results).subspan(0, results.size() / 3)).ok());
  const v1::CoevolutionState saved = original->SaveState();
  int random_told = -1, best_partner = -1;
  for (int t = 0; t < saved.tasks_size(); ++t) {
    const v1::CoevolutionTask& task = saved.tasks(t);
    if (task.partner() == v1::CoevolutionTask::PARTNER_RANDOM && task.told() && random_told < 0) random_told = t;
    if (task.partner() == v1::CoevolutionTask::PARTNER_PREVIOUS_BEST && best_partner < 0) best_partner = t;
  }
  ASSERT_GE(random_told, 0);
  ASSERT_GE(best_partner, 0);
  const auto size_of = [&](v1::Population p) {
    return p == v1::POPULATION_CONFIGURATION ? options.configuration.population_size
                                             : options.controller_ga.population_size;
  };
  const auto other = [](v1::Population p) {
    return p == v1::POPULATION_CONTROLLERS ? v1::POPULATION_CONFIGURATION : v1::POPULATION_CONTROLLERS;
  };
  const int first_size = size_of(saved.tasks(0).population());
  const int partner_size = size_of(other(saved.tasks(random_told).population()));
  const v1::Population other_of_best = other(saved.tasks(best_partner).population());

  struct Tampering {
    std::function<void(v1::CoevolutionState&)> apply;
    std::string message;
  };
  const std::vector<Tampering> tamperings = {
      {[](v1::CoevolutionState& s) { s.mutable_tasks(0)->set_index(1000); },
       absl::StrCat("state.tasks[0].index: 1000 is outside a population of ", first_size)},
      {[](v1::CoevolutionState& s) { s.mutable_tasks(0)->set_population(static_cast<v1::Population>(99)); },
       "state.tasks[0].population: unknown value 99"},
      {[&](v1::CoevolutionState& s) { s.mutable_tasks(random_told)->set_partner_index(partner_size); },
       absl::StrCat("state.tasks[", random_told, "].partner_index: ", partner_size,
                    " is outside the partner's population of ", partner_size)},
      {[&](v1::CoevolutionState& s) { s.mutable_tasks(random_told)->set_partner_index(-1); },
       absl::StrCat("state.tasks[", random_told, "].partner_index: -1 is outside the partner's population of ",
                    partner_size)},
      {[&](v1::CoevolutionState& s) {
         if (other_of_best == v1::POPULATION_CONFIGURATION) {
           s.clear_configuration_previous_best();
         } else {
           s.clear_controllers_previous_best();
         }
       },
       absl::StrCat("state.tasks[", best_partner, "].partner: PARTNER_PREVIOUS_BEST with no previous best saved")},
      {[&](v1::CoevolutionState& s) { s.mutable_tasks(random_told)->mutable_evaluation()->set_distance_cm(std::nan("")); },
       absl::StrCat("state.tasks[", random_told, "].evaluation.distance_cm: nan is not a finite number")},
  };
  for (const Tampering& t : tamperings) {
    v1::CoevolutionState state = saved;
    t.apply(state);
    auto restored = MakeCoevolution(options);
    const std::string before = Bytes(restored->SaveState());
    const absl::Status status = restored->RestoreState(state);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << t.message;
    EXPECT_EQ(std::string(status.message()), t.message);
    EXPECT_EQ(Bytes(restored->SaveState()), before) << "a refused state changes nothing";
  }
}

TEST(Coevolution, ControllersCanUseAnNloptAlgorithm) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kControllers, 8);
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "LN_SBPLX";
  auto c = MakeCoevolution(options);
  EXPECT_TRUE(c->controller_optimizer()->sequential());
  EXPECT_EQ(c->AskPairs(100).size(), 1u) << "one NLopt instance, one point at a time";
  c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET) << c->stop_message();
  EXPECT_EQ(c->evaluations(), 80);
  ASSERT_EQ(c->history().size(), 8u);
  EXPECT_GT(c->history().back().best_so_far, c->history().front().best);
}

TEST(Coevolution, CoevolutionWithNloptControllersIsOrderIndependent) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kCoevolution, 4);
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "GN_ISRES";
  options.nlopt.instances = 3;
  auto in_order = MakeCoevolution(options);
  auto shuffled = MakeCoevolution(options);
  DrivePairs(*in_order);
  DrivePairs(*shuffled, /*shuffle_seed=*/5, /*batch=*/2);
  EXPECT_EQ(in_order->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(in_order->evaluations(), 4 * 22);
  ExpectSameHistory(in_order->history(), shuffled->history());
  EXPECT_EQ(Bytes(in_order->SaveState()), Bytes(shuffled->SaveState()));
}

TEST(Coevolution, AConvergedNloptRunEndsTheRunConverged) {
  CoevolutionOptions options = SmallOptions(CoevolutionMode::kControllers, 1000);
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "LN_BOBYQA";
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_CONVERGED) << c->stop_message();
  EXPECT_THAT(c->stop_message(), HasSubstr("controllers: LN_BOBYQA finished"));
  EXPECT_NEAR(c->best_pair()->evaluation.distance_cm(), 80.0, 1e-6) << "the fake's optimum";
}

TEST(Coevolution, ACancelFlagStopsTheRunBetweenBatches) {
  auto c = MakeCoevolution(SmallOptions(CoevolutionMode::kCoevolution, 50));
  FakeEvaluator evaluator;
  std::atomic<bool> cancel{false};
  RunOptions run;
  run.cancel = &cancel;
  run.on_generation = [&](const GenerationStats& row) {
    if (row.generation == 2) cancel = true;
  };
  ASSERT_TRUE(c->Run(evaluator, run).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_CANCELLED);
  EXPECT_EQ(c->history().size(), 6u);
  EXPECT_TRUE(c->AskPairs(10).empty());
}

}  // namespace
}  // namespace coevo::opt

namespace coevo::opt {
namespace {

TEST(Coevolution, ThePapersFullSizeRunCompletesWithTheDefaults) {
  // Table I and II: 60 + 60 individuals, 100 generations, one random collaborator each.
  CoevolutionOptions options;
  options.seed = 1;
  options.configuration.module_count = kModules;
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(c->evaluations(), 100 * 120);
  EXPECT_EQ(c->history().size(), 200u);
}

TEST(Coevolution, AFullSizeNloptControllersRunCompletes) {
  CoevolutionOptions options;
  options.seed = 1;
  options.mode = CoevolutionMode::kControllers;
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  options.nlopt.algorithm = "GN_CRS2_LM";
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET) << c->stop_message();
  EXPECT_EQ(c->evaluations(), 100 * 60);
}

}  // namespace
}  // namespace coevo::opt
