// Random search: each generation drawn anew in the weight box, learning nothing; the floor the
// GA must clear. And, through it, the table seam: an optimizer whose options have no field of
// their own in CoevolutionOptions (CoevolutionOptions::row_options).
#include "optimizers/random_search.h"

#include <cmath>
#include <memory>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coevo/v1/experiment.pb.h"
#include "model/controller.h"
#include "optimizer_test_support.h"
#include "optimizers/coevolution.h"
#include "optimizers/controller_ga.h"
#include "optimizers/controller_optimizer_row.h"
#include "optimizers/controller_optimizers.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::Bowl;
using testing::TellAndAsk;

RandomSearchOptions Options(int population = 20, int generations = 10, std::uint64_t seed = 3) {
  RandomSearchOptions options;
  options.population_size = population;
  options.budget.max_generations = generations;
  options.seed = seed;
  return options;
}

// Tells a generation with `fitness` per candidate and returns the next one.
TEST(RandomSearch, DefaultsAreTheControllerGasPopulationAndBox) {
  const RandomSearchOptions r;
  const ControllerGaOptions ga;
  EXPECT_EQ(r.population_size, ga.population_size);
  EXPECT_EQ(r.hidden_size, ga.hidden_size);
  EXPECT_EQ(r.weight_bound, ga.weight_bound);
}

TEST(RandomSearch, GenerationZeroIsTheControllerGasGenerationZeroBitForBit) {
  ControllerGaOptions ga_options;
  ga_options.population_size = 20;
  ga_options.seed = 3;
  auto ga = *ControllerGa::Create(ga_options);
  auto search = *RandomSearch::Create(Options());
  const std::vector<Candidate> a = ga->Ask(1000);
  const std::vector<Candidate> b = search->Ask(1000);
  ASSERT_EQ(a.size(), 20u);
  ASSERT_EQ(b.size(), 20u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(a[i].genome.SerializeAsString(), b[i].genome.SerializeAsString()) << i;
}

TEST(RandomSearch, EachGenerationIsDrawnAnewInsideTheBoxWhateverTheLastScored) {
  RandomSearchOptions options = Options();
  options.weight_bound = 0.5;
  auto one = *RandomSearch::Create(options);
  auto other = *RandomSearch::Create(options);
  const std::vector<Candidate> first = one->Ask(1000);
  other->Ask(1000);
  const std::vector<Candidate> next_one = TellAndAsk(*one, first, [](const Candidate& c) { return 1.0 * c.index; });
  const std::vector<Candidate> next_other = TellAndAsk(*other, first, [](const Candidate& c) { return -1.0 * c.index; });
  ASSERT_EQ(next_one.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(next_one[i].generation, 1);
    // The same draw whatever generation 0 scored, and not generation 0's individual again.
    EXPECT_EQ(next_one[i].genome.SerializeAsString(), next_other[i].genome.SerializeAsString()) << i;
    EXPECT_NE(next_one[i].genome.SerializeAsString(), first[i].genome.SerializeAsString()) << i;
    EXPECT_EQ(next_one[i].genome.controller().weights_size(), model::ControllerGenomeLength(5));
    for (double w : next_one[i].genome.controller().weights()) EXPECT_LE(std::abs(w), 0.5);
  }
}

TEST(RandomSearch, KeepsItsBestSoFarAndRunsItsBudget) {
  auto search = *RandomSearch::Create(Options(20, 6));
  testing::Drive(*search, Bowl);
  EXPECT_FALSE(search->running());
  EXPECT_EQ(search->history().size(), 6u);
  EXPECT_EQ(search->evaluations(), 120);
  double best = -1e300;
  for (const GenerationStats& g : search->history()) {
    EXPECT_GE(g.best_so_far, best);
    best = g.best_so_far;
  }
  ASSERT_TRUE(search->best().has_value());
  EXPECT_EQ(search->best()->fitness, best);
}

// What it is for: on the fake bowl the GA beats it at equal evaluations, on every seed tried. A
// broken GA (or a random search that learned) would not.
TEST(RandomSearch, TheControllerGaBeatsItAtEqualEvaluations) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    auto search = *RandomSearch::Create(Options(20, 15, seed));
    ControllerGaOptions ga_options;
    ga_options.population_size = 20;
    ga_options.budget.max_generations = 15;
    ga_options.seed = seed;
    auto ga = *ControllerGa::Create(ga_options);
    testing::Drive(*search, Bowl);
    testing::Drive(*ga, Bowl);
    ASSERT_EQ(search->evaluations(), ga->evaluations());
    EXPECT_GT(ga->best()->fitness, search->best()->fitness) << "seed " << seed;
  }
}

TEST(RandomSearch, ASavedStateRestoresToTheSameNextGeneration) {
  auto search = *RandomSearch::Create(Options());
  TellAndAsk(*search, search->Ask(1000), [](const Candidate& c) { return 1.0 * c.index; });
  const v1::OptimizerState state = search->SaveState();
  EXPECT_EQ(state.kind(), "random_search");
  auto restored = *RandomSearch::Create(Options());
  ASSERT_TRUE(restored->RestoreState(state).ok());
  const std::vector<Candidate> a = search->Ask(1000);
  const std::vector<Candidate> b = restored->Ask(1000);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].genome.SerializeAsString(), b[i].genome.SerializeAsString());
  // Another seed's state is refused.
  auto other = *RandomSearch::Create(Options(20, 10, 4));
  EXPECT_FALSE(other->RestoreState(state).ok());
}

TEST(RandomSearch, RefusalsNameTheSpecField) {
  RandomSearchOptions options = Options();
  options.population_size = 0;
  EXPECT_THAT(std::string(RandomSearch::Create(options).status().message()), HasSubstr("random_search.population_size"));
  options = Options();
  options.weight_bound = std::nan("");
  EXPECT_THAT(std::string(RandomSearch::Create(options).status().message()), HasSubstr("random_search.weight_bound"));
  options = Options();
  options.seed.reset();
  EXPECT_THAT(std::string(RandomSearch::Create(options).status().message()), HasSubstr("random_search.seed"));
}

CoevolutionOptions ControllersOnly() {
  CoevolutionOptions options;
  options.mode = CoevolutionMode::kControllers;
  options.seed = 2014;
  options.budget.max_generations = 3;
  options.controller_optimizer = v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH;
  return options;
}

// The seam: a row whose options live in CoevolutionOptions::row_options, read from its spec
// message, and its struct's defaults when nothing was read.
TEST(RandomSearchRow, ItsSpecMessageReachesTheOptimizerThroughRowOptions) {
  auto row = FindControllerOptimizer(v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH);
  ASSERT_TRUE(row.ok()) << row.status();
  EXPECT_EQ((*row)->name, "random_search");
  v1::ExperimentSpec spec;
  spec.set_hidden_size(2);
  for (const auto& r : ControllerOptimizers()) r.resolve(&spec);
  EXPECT_EQ(spec.random_search().population_size(), 60u) << "the controller GA's, resolved before";
  spec.mutable_random_search()->set_population_size(7);
  spec.mutable_random_search()->set_weight_bound(0.25);
  CoevolutionOptions options = ControllersOnly();
  for (const auto& r : ControllerOptimizers()) r.read(spec, &options);
  auto c = Coevolution::Create(options);
  ASSERT_TRUE(c.ok()) << c.status();
  const std::vector<PairCandidate> pairs = (*c)->AskPairs(1000);
  ASSERT_EQ(pairs.size(), 7u);
  for (const PairCandidate& p : pairs) {
    EXPECT_EQ(p.pair.controller().weights_size(), model::ControllerGenomeLength(2));
    for (double w : p.pair.controller().weights()) EXPECT_LE(std::abs(w), 0.25);
  }
  EXPECT_EQ((*c)->SaveState().controller_optimizer_kind(), "random_search");
}

TEST(RandomSearchRow, WithNothingReadItsOptimizerTakesItsStructsDefaults) {
  auto c = Coevolution::Create(ControllersOnly());
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ((*c)->AskPairs(1000).size(), static_cast<std::size_t>(RandomSearchOptions{}.population_size));
}

TEST(RandomSearchRow, OptionsOfAnotherTypeAreRefusedNamingTheField) {
  CoevolutionOptions options = ControllersOnly();
  SetRowOptions(v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH, ControllerGaOptions{}, &options);
  EXPECT_THAT(std::string(Coevolution::Create(options).status().message()), HasSubstr("controller_optimizer"));
}

}  // namespace
}  // namespace coevo::opt
