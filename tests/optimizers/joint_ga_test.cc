// The joint GA (one GA over the (motion sequence, controller) genome): its breeding, and the
// co-evolution coordinator's joint mode that runs it pair by pair.
#include "optimizers/joint_ga.h"

#include <memory>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "model/motion.h"
#include "coevolution_test_support.h"
#include "optimizer_test_support.h"
#include "optimizers/coevolution.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::ExpectSameHistory;
using testing::FakeDistance;
using testing::DrivePairs;
using testing::EvaluatePairs;
using testing::FakeEvaluator;
using testing::MakeCoevolution;

constexpr int kModules = 5;
constexpr int kPopulation = 12;

std::string Bytes(const google::protobuf::Message& m) { return m.SerializeAsString(); }

JointGaOptions SmallJoint() {
  JointGaOptions o;
  o.configuration.seed = 2014;
  o.configuration.population = v1::POPULATION_CONFIGURATION;
  o.configuration.population_size = kPopulation;
  o.configuration.module_count = kModules;
  o.controllers.seed = 2014;
  o.controllers.population = v1::POPULATION_CONTROLLERS;
  o.controllers.population_size = kPopulation;
  return o;
}

CoevolutionOptions JointOptions(int generations = 5) {
  CoevolutionOptions options;
  options.mode = CoevolutionMode::kJoint;
  options.seed = 2014;
  options.budget.max_generations = generations;
  options.configuration.module_count = kModules;
  options.configuration.population_size = kPopulation;
  options.controller_ga.population_size = kPopulation;
  options.controller_ga.hidden_size = 1;
  return options;
}

double MeanWeight(const v1::ControllerGenome& controller) {
  double sum = 0;
  for (double w : controller.weights()) sum += w;
  return sum / controller.weights_size();
}

// --- the breeding ---

TEST(JointGa, GenerationZeroIsWhatTheTwoGasDrawFromTheSameSeed) {
  const JointGaOptions options = SmallJoint();
  const std::vector<JointIndividual> first = JointFirstGeneration(options);
  auto configurations = ConfigurationGa::Create(options.configuration);
  auto controllers = ControllerGa::Create(options.controllers);
  ASSERT_TRUE(configurations.ok() && controllers.ok());
  const std::vector<Candidate> motions = (*configurations)->Ask(kPopulation);
  const std::vector<Candidate> weights = (*controllers)->Ask(kPopulation);
  ASSERT_EQ(first.size(), static_cast<std::size_t>(kPopulation));
  for (int i = 0; i < kPopulation; ++i) {
    EXPECT_EQ(Bytes(first[i].motions), Bytes(motions[i].genome.motions())) << i;
    EXPECT_EQ(Bytes(first[i].controller), Bytes(weights[i].genome.controller())) << i;
  }
}

TEST(JointGa, TheElitePairsAreKeptWholeBestFirst) {
  const JointGaOptions options = SmallJoint();
  const std::vector<JointIndividual> first = JointFirstGeneration(options);
  std::vector<double> fitness(kPopulation);
  std::vector<bool> failed(kPopulation, false);
  for (int i = 0; i < kPopulation; ++i) fitness[i] = i;  // the last is the best
  const std::vector<JointIndividual> next = JointBreed(options, first, fitness, failed, 1).pairs;
  const int elites = EliteCount(kPopulation, options.configuration.elite_fraction);
  ASSERT_EQ(elites, 5);  // round(0.4 * 12)
  for (int r = 0; r < elites; ++r) {
    const JointIndividual& parent = first[kPopulation - 1 - r];
    EXPECT_EQ(Bytes(next[r].motions), Bytes(parent.motions)) << "elite " << r;
    EXPECT_EQ(Bytes(next[r].controller), Bytes(parent.controller)) << "elite " << r << ": its own controller";
  }
}

TEST(JointGa, AChildIsItsParentsMotionsCrossedAndMutatedWithItsFirstParentsControllerSampledAround) {
  // The child's draws replayed from its seed, operator by operator, as joint_ga.h specifies them.
  const JointGaOptions options = SmallJoint();
  const std::vector<JointIndividual> first = JointFirstGeneration(options);
  std::vector<double> fitness(kPopulation);
  for (int i = 0; i < kPopulation; ++i) fitness[i] = (i * 5) % 7;
  const std::vector<bool> failed(kPopulation, false);
  const std::vector<JointIndividual> next = JointBreed(options, first, fitness, failed, 1).pairs;
  std::vector<std::vector<double>> rows;
  for (const JointIndividual& pair : first) rows.emplace_back(pair.controller.weights().begin(), pair.controller.weights().end());
  std::vector<double> stddev = PerGeneStddev(rows);
  for (double& sd : stddev) sd = std::max(sd, options.controllers.min_stddev);
  int first_parent_not_best = 0;
  for (int i = EliteCount(kPopulation, options.configuration.elite_fraction); i < kPopulation; ++i) {
    model::Rng rng(model::DeriveSeed({2014, kJointPopulationTag, 1, static_cast<std::uint64_t>(i), kStreamBreed}));
    const int a = TournamentSelect(fitness, options.configuration.tournament_size, rng);
    const int b = TournamentSelect(fitness, options.configuration.tournament_size, rng);
    v1::MotionSequence motions = CrossoverMotions(first[a].motions, first[b].motions, options.configuration, rng);
    MutateMotions(&motions, options.configuration, rng);
    const auto& parent = first[a].controller.weights();
    std::vector<double> x = SampleAround({parent.begin(), parent.end()}, stddev, options.controllers.weight_bound, rng);
    MutateUniform(&x, options.controllers.effective_mutation_rate(), options.controllers.weight_bound, rng);
    EXPECT_EQ(Bytes(next[i].motions), Bytes(motions)) << "child " << i;
    ASSERT_EQ(next[i].controller.weights_size(), static_cast<int>(x.size()));
    for (std::size_t j = 0; j < x.size(); ++j) EXPECT_EQ(next[i].controller.weights(j), x[j]) << "child " << i;
    first_parent_not_best += fitness[a] < 6;
  }
  EXPECT_GT(first_parent_not_best, 0) << "some child's first parent is not the best pair, so the centre is told apart";
}

TEST(JointGa, UnderAllOutSelectionEveryChildIsBredFromTheBestPair) {
  // A tournament far larger than the generation always picks the best pair, so every child's
  // parents are that pair: its motion sequence (no mutation) is made of the best pair's actions,
  // and its controller lies around the best pair's weights (all +1.9) rather than the others'
  // (all -1.9).
  JointGaOptions options = SmallJoint();
  options.configuration.tournament_size = 200;  // misses the best with probability (11/12)^200
  options.configuration.mutation_rate = 0;
  std::vector<JointIndividual> generation = JointFirstGeneration(options);
  std::vector<double> fitness(kPopulation, 1.0);
  const int best = 7;
  fitness[best] = 50;
  for (int i = 0; i < kPopulation; ++i) {
    for (double& w : *generation[i].controller.mutable_weights()) w = i == best ? 1.9 : -1.9;
  }
  std::set<std::string> best_actions;
  for (const v1::Action& a : generation[best].motions.actions()) best_actions.insert(Bytes(a));
  const std::vector<JointIndividual> next = JointBreed(options, generation, fitness, std::vector<bool>(kPopulation), 1).pairs;
  const int elites = EliteCount(kPopulation, options.configuration.elite_fraction);
  for (int i = elites; i < kPopulation; ++i) {
    EXPECT_GT(MeanWeight(next[i].controller), 0.9) << "child " << i;
    for (const v1::Action& a : next[i].motions.actions()) {
      EXPECT_TRUE(best_actions.count(Bytes(a)) == 1 || next[i].motions.actions_size() <= options.configuration.min_length)
          << "child " << i << " has an action of neither parent";
    }
  }
}

TEST(JointGa, ChildrenAreValidOnTheRobotAndInsideTheBox) {
  const JointGaOptions options = SmallJoint();
  std::vector<JointIndividual> generation = JointFirstGeneration(options);
  model::Rng rng(5);
  for (int g = 1; g <= 30; ++g) {
    std::vector<double> fitness(kPopulation);
    for (double& f : fitness) f = rng.Uniform(0, 10);
    std::vector<bool> failed(kPopulation, false);
    failed[g % kPopulation] = true;
    generation = JointBreed(options, generation, fitness, failed, g).pairs;
    for (const JointIndividual& pair : generation) {
      ASSERT_TRUE(model::ValidateMotionSequence(pair.motions, kModules).ok()) << "generation " << g;
      ASSERT_GE(pair.motions.actions_size(), options.configuration.min_length);
      ASSERT_LE(pair.motions.actions_size(), options.configuration.max_length);
      ASSERT_EQ(pair.controller.weights_size(), options.controllers.genome_length());
      for (double w : pair.controller.weights()) ASSERT_LE(std::abs(w), options.controllers.weight_bound);
    }
  }
}

TEST(JointGa, BreedingIsAFunctionOfTheSeedTheGenerationAndTheIndex) {
  const JointGaOptions options = SmallJoint();
  const std::vector<JointIndividual> first = JointFirstGeneration(options);
  std::vector<double> fitness(kPopulation);
  for (int i = 0; i < kPopulation; ++i) fitness[i] = (i * 7) % 5;
  const std::vector<bool> failed(kPopulation, false);
  const auto a = JointBreed(options, first, fitness, failed, 3).pairs;
  const auto b = JointBreed(options, first, fitness, failed, 3).pairs;
  const auto c = JointBreed(options, first, fitness, failed, 4).pairs;
  JointGaOptions reseeded = options;
  reseeded.configuration.seed = reseeded.controllers.seed = 2015;
  const auto d = JointBreed(reseeded, first, fitness, failed, 3).pairs;
  int other_generation = 0, other_seed = 0;
  std::set<std::string> children;
  const int elites = EliteCount(kPopulation, options.configuration.elite_fraction);
  for (int i = 0; i < kPopulation; ++i) {
    EXPECT_EQ(Bytes(a[i].controller), Bytes(b[i].controller));
    EXPECT_EQ(Bytes(a[i].motions), Bytes(b[i].motions));
    other_generation += Bytes(a[i].controller) != Bytes(c[i].controller);
    other_seed += Bytes(a[i].controller) != Bytes(d[i].controller);
    if (i >= elites) children.insert(Bytes(a[i].controller));
  }
  EXPECT_EQ(other_generation, kPopulation - elites) << "every child differs, no elite does";
  EXPECT_EQ(other_seed, kPopulation - elites);
  EXPECT_EQ(children.size(), static_cast<std::size_t>(kPopulation - elites)) << "each index draws its own child";
}

TEST(JointGa, FailedPairsAreNeverKeptAndAllFailedDrawsTheGenerationAnew) {
  const JointGaOptions options = SmallJoint();
  const std::vector<JointIndividual> first = JointFirstGeneration(options);
  std::vector<double> fitness(kPopulation, 0.0);
  std::vector<bool> failed(kPopulation, true);
  fitness[4] = 3;
  failed[4] = false;  // one pair alone did not fail
  const auto one = JointBreed(options, first, fitness, failed, 1).pairs;
  EXPECT_EQ(Bytes(one[0].controller), Bytes(first[4].controller)) << "the one that did not fail is kept";
  std::set<std::string> parents;
  for (const JointIndividual& pair : first) parents.insert(Bytes(pair.controller));
  for (int i = 1; i < kPopulation; ++i) {
    EXPECT_EQ(parents.count(Bytes(one[i].controller)), 0u) << "slot " << i << " copies a pair unchanged";
  }
  const auto none = JointBreed(options, first, fitness, std::vector<bool>(kPopulation, true), 2).pairs;
  for (int i = 0; i < kPopulation; ++i) {
    model::Rng motions(model::DeriveSeed({2014, v1::POPULATION_CONFIGURATION, 2, static_cast<std::uint64_t>(i), kStreamBreed}));
    EXPECT_EQ(Bytes(none[i].motions), Bytes(model::RandomMotionSequence(motions, kModules, options.configuration.initial)))
        << "drawn as generation 0 is, from generation 2's seeds: " << i;
  }
}

TEST(JointGaOptions, AreRefusedNamingTheField) {
  JointGaOptions options = SmallJoint();
  options.controllers.population_size = kPopulation + 1;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("controller_ga.population_size"));
  options = SmallJoint();
  options.controllers.seed = 1;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("controller_ga.seed"));
  options = SmallJoint();
  options.configuration.elite_fraction = 1;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("configuration_ga.elite_fraction"));
  options = SmallJoint();
  options.configuration.elite_fraction = 0.99;  // valid for the configuration GA: 12 of 12 kept
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("would breed no child"));
}

// --- the coordinator's joint mode ---

TEST(CoevolutionJointMode, PairIIsMotionSequenceIWithControllerIAskedOnce) {
  auto c = MakeCoevolution(JointOptions());
  const std::vector<PairCandidate> asked = c->AskPairs(1 << 20);
  ASSERT_EQ(asked.size(), static_cast<std::size_t>(kPopulation)) << "one pair an index, not one per population";
  JointGaOptions breeding = SmallJoint();
  breeding.controllers.hidden_size = 1;
  const std::vector<JointIndividual> first = JointFirstGeneration(breeding);
  for (int i = 0; i < kPopulation; ++i) {
    EXPECT_EQ(asked[i].population, v1::POPULATION_CONTROLLERS);
    EXPECT_EQ(asked[i].index, i);
    EXPECT_EQ(asked[i].id, static_cast<std::uint64_t>(i + 1));
    EXPECT_EQ(Bytes(asked[i].pair.motions()), Bytes(first[i].motions)) << i;
    EXPECT_EQ(Bytes(asked[i].pair.controller()), Bytes(first[i].controller)) << i;
  }
}

TEST(CoevolutionJointMode, BothPartsOfAPairAreCreditedItsDistance) {
  auto c = MakeCoevolution(JointOptions(3));
  DrivePairs(*c);
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  const int elites = EliteCount(kPopulation, 0.4);
  EXPECT_EQ(c->evaluations(), kPopulation + 2 * (kPopulation - elites)) << "kept elites are not evaluated again";
  ASSERT_EQ(c->history().size(), 6u);  // a row per generation and part
  for (std::size_t g = 0; g < 3; ++g) {
    const GenerationStats& motions = c->history()[2 * g];
    const GenerationStats& weights = c->history()[2 * g + 1];
    EXPECT_EQ(motions.population, v1::POPULATION_CONFIGURATION);
    EXPECT_EQ(weights.population, v1::POPULATION_CONTROLLERS);
    EXPECT_EQ(motions.individuals, kPopulation);
    EXPECT_EQ(motions.best, weights.best);
    EXPECT_EQ(motions.mean, weights.mean);
  }
}

TEST(CoevolutionJointMode, TheNextGenerationIsWhatJointBreedMakesOfTheLast) {
  auto c = MakeCoevolution(JointOptions(3));
  const std::vector<PairCandidate> asked = c->AskPairs(1 << 20);
  const std::vector<PairResult> results = EvaluatePairs(asked);
  ASSERT_TRUE(c->TellPairs(results).ok());
  JointGaOptions breeding = SmallJoint();
  breeding.controllers.hidden_size = 1;
  std::vector<JointIndividual> first(kPopulation);
  std::vector<double> fitness(kPopulation);
  for (int i = 0; i < kPopulation; ++i) {
    first[i].motions = asked[i].pair.motions();
    first[i].controller = asked[i].pair.controller();
    fitness[i] = results[i].evaluation.distance_cm();
  }
  const JointGeneration expected = JointBreed(breeding, first, fitness, std::vector<bool>(kPopulation), 1);
  const int elites = EliteCount(kPopulation, 0.4);
  // Only the children are asked; each kept elite is credited the distance its pair made before.
  const std::vector<PairCandidate> next = c->AskPairs(1 << 20);
  ASSERT_EQ(next.size(), static_cast<std::size_t>(kPopulation - elites));
  for (int k = 0; k < kPopulation - elites; ++k) {
    const int i = elites + k;
    EXPECT_EQ(next[k].generation, 1);
    EXPECT_EQ(next[k].index, i);
    EXPECT_EQ(Bytes(next[k].pair.motions()), Bytes(expected.pairs[i].motions)) << i;
    EXPECT_EQ(Bytes(next[k].pair.controller()), Bytes(expected.pairs[i].controller)) << i;
  }
  for (int i = 0; i < elites; ++i) {
    ASSERT_GE(expected.kept_from[i], 0);
    const std::optional<double> credit = c->CreditOf(v1::POPULATION_CONTROLLERS, i);
    ASSERT_TRUE(credit.has_value()) << "elite " << i << " is credited before any tell";
    EXPECT_EQ(*credit, fitness[expected.kept_from[i]]);
    EXPECT_EQ(c->CreditOf(v1::POPULATION_CONFIGURATION, i), credit);
  }
  EXPECT_EQ(c->evaluations(), kPopulation);
  EXPECT_EQ(c->PendingPairs().size(), static_cast<std::size_t>(kPopulation - elites));
}

TEST(CoevolutionJointMode, TheSameSeedGivesTheSameRunWhateverTheOrderAndBatchingOfTells) {
  testing::ExpectTheSameRunWhateverTheOrderAndBatchingOfTells(JointOptions(6));
}

TEST(CoevolutionJointMode, ARunSavedMidGenerationAndRestoredContinuesBitIdentically) {
  const CoevolutionOptions options = JointOptions(6);
  auto original = MakeCoevolution(options);
  DrivePairs(*original, 0, 0, 3);
  const std::vector<PairResult> results = EvaluatePairs(original->AskPairs(1 << 20));
  ASSERT_FALSE(results.empty());
  const std::size_t told = results.size() / 3;
  ASSERT_TRUE(original->TellPairs(absl::MakeConstSpan(results).subspan(0, told)).ok());
  v1::CoevolutionState state;
  ASSERT_TRUE(state.ParseFromString(Bytes(original->SaveState())));
  auto restored = MakeCoevolution(options);
  const absl::Status status = restored->RestoreState(state);
  ASSERT_TRUE(status.ok()) << status;
  for (Coevolution* c : {original.get(), restored.get()}) {
    ASSERT_TRUE(c->TellPairs(absl::MakeConstSpan(results).subspan(told)).ok());
    FakeEvaluator evaluator;
    ASSERT_TRUE(c->Run(evaluator).ok());
  }
  ExpectSameHistory(original->history(), restored->history());
  EXPECT_EQ(Bytes(original->SaveState()), Bytes(restored->SaveState()));
}

TEST(CoevolutionJointMode, TheEvaluationBudgetStopsAfterExactlyThatManyPairs) {
  CoevolutionOptions options = JointOptions(100);
  options.budget.max_evaluations = 2 * kPopulation + 5;
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_EVALUATION_BUDGET);
  EXPECT_EQ(c->evaluations(), 2 * kPopulation + 5);
}

TEST(CoevolutionJointMode, ItsBestSoFarClimbsOnTheFakeLandscape) {
  auto c = MakeCoevolution(JointOptions(30));
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  const GenerationStats& first = c->history()[1];
  const GenerationStats& last = c->history().back();
  // Measured: best 74.7 -> 78.2 cm, the generation's mean 59.4 -> 73.6 over 30 generations of 12.
  EXPECT_GT(last.best_so_far, first.best + 2) << "first best " << first.best << ", last " << last.best_so_far;
  EXPECT_GT(last.mean, first.mean + 10) << "selection lifts the whole generation";
}

TEST(CoevolutionJointMode, AMinimumLengthAboveTheFirstGenerationsShortestStillStarts) {
  // Generation 0 is drawn with 1..initial_max_actions actions, as the configuration GA's is; only
  // children are padded to min_length.
  CoevolutionOptions options = JointOptions(3);
  options.configuration.min_length = 4;
  auto c = MakeCoevolution(options);
  ASSERT_NE(c, nullptr);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
}

TEST(CoevolutionJointMode, ABudgetThatEndsPartWayRecordsBothPartsOverThePairsTold) {
  CoevolutionOptions options = JointOptions(100);
  options.budget.max_evaluations = kPopulation + 5;
  auto c = MakeCoevolution(options);
  FakeEvaluator evaluator;
  ASSERT_TRUE(c->Run(evaluator).ok());
  ASSERT_EQ(c->history().size(), 4u);
  const int elites = EliteCount(kPopulation, 0.4);
  EXPECT_EQ(c->evaluations(), kPopulation + 5);
  EXPECT_EQ(c->history()[2].individuals, 5 + elites) << "the children told and the elites kept";
  EXPECT_EQ(c->history()[3].individuals, 5 + elites);
  EXPECT_EQ(c->history()[2].mean, c->history()[3].mean);
}

TEST(CoevolutionJointMode, NoClientCanProposeToItsParts) {
  auto c = MakeCoevolution(JointOptions());
  EXPECT_FALSE(c->external(v1::POPULATION_CONFIGURATION));
  EXPECT_FALSE(c->external(v1::POPULATION_CONTROLLERS));
  EXPECT_TRUE(c->AwaitedProposals().empty());
  v1::Genome genome;
  genome.mutable_controller()->add_weights(0.5);
  const auto outcome = c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, {genome});
  EXPECT_EQ(outcome.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(outcome.status().message()), HasSubstr("not external"));
  EXPECT_EQ(c->ResultsOf(v1::POPULATION_CONFIGURATION, 0).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(CoevolutionJointMode, AnythingOnlyACoevolutionHasIsRefusedNamingTheField) {
  CoevolutionOptions options = JointOptions();
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_NLOPT;
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("controller_optimizer"));
  options = JointOptions();
  options.configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_RANDOM;
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("configuration_optimizer"));
  options = JointOptions();
  options.collaborators = CollaboratorPolicy::kBest;
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("collaborators"));
  options = JointOptions();
  options.controller_ga.population_size = kPopulation - 2;
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("controller_ga.population_size"));
}

TEST(CoevolutionJointMode, ItsModeNameRoundTrips) {
  EXPECT_EQ(ModeName(CoevolutionMode::kJoint), "joint");
  auto parsed = ParseMode("joint");
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(*parsed, CoevolutionMode::kJoint);
}

}  // namespace
}  // namespace coevo::opt
