// The controller GA: Table II's counts and Fig. 4's process (best, spread, sampling, mutation).
#include "optimizers/controller_ga.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "model/controller.h"
#include "optimizer_test_support.h"

namespace coevo::opt {
namespace {

using testing::Bowl;
using testing::kMeanTolerance;
using testing::kRateTolerance;
using testing::kStddevTolerance;

ControllerGaOptions Options(int population = 60, int generations = 100) {
  ControllerGaOptions options;
  options.population_size = population;
  options.budget.max_generations = generations;
  options.seed = 3;
  return options;
}

std::vector<double> Weights(const v1::Genome& genome) {
  return {genome.controller().weights().begin(), genome.controller().weights().end()};
}

// Tells generation 0 with fitness = index (so the best is the last one) and returns both
// generations.
std::pair<std::vector<Candidate>, std::vector<Candidate>> OneGeneration(ControllerGa& ga) {
  std::vector<Candidate> first = ga.Ask(1000);
  std::vector<Result> results;
  for (const Candidate& c : first) results.push_back({c.id, static_cast<double>(c.index), false});
  EXPECT_TRUE(ga.Tell(results).ok());
  return {first, ga.Ask(1000)};
}

TEST(ControllerGa, DefaultsAreThePapersTableII) {
  const ControllerGaOptions options;
  EXPECT_EQ(options.population_size, 60);
  EXPECT_EQ(options.budget.max_generations, 100);
  EXPECT_EQ(options.genome_length(), 32) << "3-5-2 network, weights and biases";
  EXPECT_DOUBLE_EQ(options.effective_mutation_rate(), 1.0 / 32);
}

TEST(ControllerGa, GenomesHaveTheControllersLengthAndStayInsideTheBound) {
  auto ga = *ControllerGa::Create(Options(60, 4));
  while (ga->running()) {
    const std::vector<Candidate> asked = ga->Ask(100);
    std::vector<Result> results;
    for (const Candidate& c : asked) {
      EXPECT_EQ(c.genome.controller().hidden_size(), 5u);
      EXPECT_EQ(c.genome.controller().weights_size(), model::ControllerGenomeLength(5));
      for (double w : c.genome.controller().weights()) EXPECT_LE(std::abs(w), 2.0);
      EXPECT_TRUE(model::Controller::Create(c.genome.controller()).ok());
      results.push_back({c.id, Bowl(c.genome), false});
    }
    ASSERT_TRUE(ga->Tell(results).ok());
  }
}

TEST(ControllerGa, TheBestIndividualIsKeptUnchanged) {
  auto ga = *ControllerGa::Create(Options());
  const auto [first, second] = OneGeneration(*ga);
  EXPECT_EQ(second[0].genome.SerializeAsString(), first[59].genome.SerializeAsString());
  for (int i = 1; i < 60; ++i) {
    EXPECT_NE(second[i].genome.SerializeAsString(), first[59].genome.SerializeAsString());
  }
}

TEST(ControllerGa, FollowsFigureFourBestThenSpreadThenSamplingThenMutation) {
  // Fig. 4 step by step with the exposed operators, bit for bit: the best individual, the
  // population's per-gene spread, new individuals sampled around the best, then mutation.
  ControllerGaOptions options = Options();
  options.min_stddev = 0.2;  // large enough to bite on some genes
  auto ga = *ControllerGa::Create(options);
  const auto [first, second] = OneGeneration(*ga);
  std::vector<std::vector<double>> parents;
  for (const Candidate& c : first) parents.push_back(Weights(c.genome));
  const std::vector<double> best = parents.back();  // fitness = index
  std::vector<double> sigma = PerGeneStddev(parents);
  for (double& s : sigma) s = std::max(s, options.min_stddev);
  ASSERT_EQ(Weights(second[0].genome), best) << "elitism";
  for (int i = 1; i < 60; ++i) {
    model::Rng rng(model::DeriveSeed({*options.seed, v1::POPULATION_CONTROLLERS, 1,
                                      static_cast<std::uint64_t>(i), kStreamBreed}));
    std::vector<double> expected = SampleAround(best, sigma, options.weight_bound, rng);
    MutateUniform(&expected, 1.0 / 32, options.weight_bound, rng);
    EXPECT_EQ(Weights(second[i].genome), expected) << "individual " << i;
  }
}

TEST(ControllerGa, CentreMeanSamplesAroundThePopulationMean) {
  ControllerGaOptions options = Options();
  options.centre = SamplingCentre::kMean;
  auto ga = *ControllerGa::Create(options);
  const auto [first, second] = OneGeneration(*ga);
  std::vector<std::vector<double>> parents;
  for (const Candidate& c : first) parents.push_back(Weights(c.genome));
  const std::vector<double> centre = PerGeneMean(parents);
  std::vector<double> sigma = PerGeneStddev(parents);
  for (double& s : sigma) s = std::max(s, options.min_stddev);
  for (int i = 1; i < 60; ++i) {
    model::Rng rng(model::DeriveSeed({*options.seed, v1::POPULATION_CONTROLLERS, 1,
                                      static_cast<std::uint64_t>(i), kStreamBreed}));
    std::vector<double> expected = SampleAround(centre, sigma, options.weight_bound, rng);
    MutateUniform(&expected, 1.0 / 32, options.weight_bound, rng);
    EXPECT_EQ(Weights(second[i].genome), expected) << "individual " << i;
  }
}

TEST(ControllerGa, SamplingDrawsEachGeneFromANormalAroundTheCentre) {
  const std::vector<double> centre = {0.5, -1.0, 3.0};
  const std::vector<double> sigma = {0.1, 1.0, 2.0};
  constexpr int kSamples = 20000;
  std::vector<std::vector<double>> samples;
  model::Rng rng(4);
  for (int i = 0; i < kSamples; ++i) samples.push_back(SampleAround(centre, sigma, 1000, rng));
  const std::vector<double> mean = PerGeneMean(samples);
  const std::vector<double> spread = PerGeneStddev(samples);
  for (std::size_t j = 0; j < centre.size(); ++j) {
    EXPECT_NEAR(mean[j], centre[j], kMeanTolerance * sigma[j]) << "gene " << j;
    EXPECT_NEAR(spread[j] / sigma[j], 1.0, kStddevTolerance) << "gene " << j;
  }
}

TEST(ControllerGa, PerGeneStatisticsAreThePopulationMeanAndStddev) {
  const std::vector<std::vector<double>> rows = {{1, 10}, {3, 10}, {5, 40}};
  EXPECT_EQ(PerGeneMean(rows), (std::vector<double>{3, 20}));
  const std::vector<double> s = PerGeneStddev(rows);
  EXPECT_DOUBLE_EQ(s[0], std::sqrt(8.0 / 3));
  EXPECT_DOUBLE_EQ(s[1], std::sqrt(600.0 / 3));
}

TEST(ControllerGa, SamplingIsClampedToTheBox) {
  model::Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    for (double x : SampleAround({1.9, -1.9}, {10, 10}, 2.0, rng)) EXPECT_LE(std::abs(x), 2.0);
  }
}

TEST(ControllerGa, MutationRedrawsOneGeneInGenomeLengthOnAverage) {
  model::Rng rng(9);
  int changed = 0;
  constexpr int kGenes = 32;
  constexpr int kTrials = 4000;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<double> genes(kGenes, 7.0);  // outside the box, so a redraw always shows
    MutateUniform(&genes, 1.0 / kGenes, 2.0, rng);
    for (double g : genes) {
      if (g != 7.0) {
        ++changed;
        EXPECT_LE(std::abs(g), 2.0);
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(changed) / (kTrials * kGenes), 1.0 / kGenes,
              kRateTolerance / 4);
}

TEST(ControllerGa, AGenerationThatAllFailedIsDrawnAfresh) {
  auto ga = *ControllerGa::Create(Options(20, 3));
  const std::vector<Candidate> first = ga->Ask(100);
  std::vector<Result> results;
  for (const Candidate& c : first) results.push_back({c.id, 0, true});
  ASSERT_TRUE(ga->Tell(results).ok());
  const std::vector<Candidate> second = ga->Ask(100);
  ASSERT_EQ(second.size(), 20u);
  const std::vector<double> spread = [&] {
    std::vector<std::vector<double>> rows;
    for (const Candidate& c : second) rows.push_back(Weights(c.genome));
    return PerGeneStddev(rows);
  }();
  for (double s : spread) EXPECT_GT(s, 0.5) << "uniform in [-2, 2] has sigma 1.15";
}

TEST(ControllerGa, BestSoFarNeverDecreasesAndTheBowlIsClimbed) {
  auto ga = *ControllerGa::Create(Options(60, 40));
  testing::Drive(*ga, Bowl);
  ASSERT_EQ(ga->history().size(), 40u);
  for (std::size_t g = 1; g < ga->history().size(); ++g) {
    EXPECT_GE(ga->history()[g].best, ga->history()[g - 1].best) << "elitism, generation " << g;
  }
  EXPECT_GT(ga->history().back().best, ga->history().front().best / 2);
}

TEST(ControllerGa, OptionsThatCannotWorkAreRefusedNamingTheField) {
  ControllerGaOptions options = Options();
  options.elite_count = 60;
  EXPECT_THAT(std::string(ControllerGa::Create(options).status().message()),
              ::testing::HasSubstr("elite_count"));
  options = Options();
  options.weight_bound = 0;
  EXPECT_THAT(std::string(ControllerGa::Create(options).status().message()),
              ::testing::HasSubstr("weight_bound"));
}

}  // namespace
}  // namespace coevo::opt
