// The configuration GA: Table I's counts and the operators over variable-length motion sequences.
#include "optimizers/configuration_ga.h"

#include <cmath>
#include <limits>
#include <memory>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "model/motion.h"
#include "optimizer_test_support.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;
using testing::kRateTolerance;

constexpr int kModules = 5;  // worm5

ConfigurationGaOptions PaperOptions() {
  ConfigurationGaOptions options;
  options.module_count = kModules;
  options.seed = 11;
  return options;
}

v1::Action Rotate(int module, int connector, double angle) {
  v1::Action a;
  a.set_code(v1::Action::ROTATE);
  a.set_module(module);
  a.set_connector(connector);
  a.set_angle_deg(angle);
  return a;
}

v1::MotionSequence Sequence(std::initializer_list<int> modules) {
  v1::MotionSequence s;
  for (int m : modules) *s.add_actions() = Rotate(m, 0, 10);
  return s;
}

std::vector<int> Modules(const v1::MotionSequence& s) {
  std::vector<int> out;
  for (const v1::Action& a : s.actions()) out.push_back(static_cast<int>(a.module()));
  return out;
}

// A fitness that prefers long sequences, so that ranks are easy to predict.
double LengthFitness(const v1::Genome& g) { return g.motions().actions_size(); }

TEST(ConfigurationGa, DefaultsAreThePapersTableI) {
  const ConfigurationGaOptions options;
  EXPECT_EQ(options.population_size, 60);
  EXPECT_EQ(options.budget.max_generations, 100);
  EXPECT_DOUBLE_EQ(options.mutation_rate, 0.15);
  EXPECT_DOUBLE_EQ(options.elite_fraction, 0.40);
  EXPECT_EQ(EliteCount(60, 0.40), 24);
  auto ga = *ConfigurationGa::Create(PaperOptions());
  EXPECT_EQ(ga->elite_count(), 24);
  EXPECT_EQ(ga->generation_size(), 60);
  EXPECT_FALSE(ga->sequential());
}

TEST(ConfigurationGa, OptionsThatCannotWorkAreRefusedNamingTheField) {
  ConfigurationGaOptions options = PaperOptions();
  options.module_count = 0;
  EXPECT_THAT(std::string(ConfigurationGa::Create(options).status().message()),
              HasSubstr("module_count"));
  options = PaperOptions();
  options.seed.reset();
  EXPECT_THAT(std::string(ConfigurationGa::Create(options).status().message()),
              HasSubstr("seed"));
  options = PaperOptions();
  options.mutation_rate = 1.5;
  EXPECT_THAT(std::string(ConfigurationGa::Create(options).status().message()),
              HasSubstr("mutation_rate"));
}

TEST(ConfigurationGa, KeepsTheTwentyFourBestUnchangedInRankOrder) {
  auto ga = *ConfigurationGa::Create(PaperOptions());
  const std::vector<Candidate> first = ga->Ask(60);
  ASSERT_EQ(first.size(), 60u);
  std::vector<Result> results;
  for (const Candidate& c : first) results.push_back({c.id, static_cast<double>(c.index), false});
  ASSERT_TRUE(ga->Tell(results).ok());
  const std::vector<Candidate> second = ga->Ask(60);
  ASSERT_EQ(second.size(), 60u);
  // Fitness = index, so the elite are individuals 59, 58, ..., 36.
  for (int i = 0; i < 24; ++i) {
    EXPECT_EQ(second[i].genome.SerializeAsString(), first[59 - i].genome.SerializeAsString())
        << "elite " << i;
  }
}

TEST(ConfigurationGa, DrawnAnewItStartsAsTheGaAndThenDrawsAFreshValidGenerationWhateverTheLastScored) {
  ConfigurationGaOptions options = PaperOptions();
  options.draw_anew = true;
  auto ga = *ConfigurationGa::Create(PaperOptions());
  auto one = *ConfigurationGa::Create(options);
  auto other = *ConfigurationGa::Create(options);
  const std::vector<Candidate> evolved = ga->Ask(60);
  const std::vector<Candidate> first = one->Ask(60);
  other->Ask(60);
  ASSERT_EQ(first.size(), 60u);
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(first[i].genome.SerializeAsString(), evolved[i].genome.SerializeAsString()) << i;
  }
  const auto next_one = testing::TellAndAsk(*one, first, [](const Candidate& c) { return 1.0 * c.index; });
  const auto next_other = testing::TellAndAsk(*other, first, [](const Candidate& c) { return -1.0 * c.index; });
  ASSERT_EQ(next_one.size(), 60u);
  int unchanged = 0;
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(next_one[i].generation, 1);
    EXPECT_EQ(next_one[i].genome.SerializeAsString(), next_other[i].genome.SerializeAsString()) << i;
    unchanged += next_one[i].genome.SerializeAsString() == first[i].genome.SerializeAsString() ? 1 : 0;
    EXPECT_TRUE(model::ValidateMotionSequence(next_one[i].genome.motions(), kModules).ok()) << i;
  }
  EXPECT_LT(unchanged, 6);  // no elite: a short sequence may be drawn twice, by chance
  EXPECT_EQ(one->SaveState().kind(), "configuration_random");
}

TEST(ConfigurationGa, EveryGenomeItBreedsIsAValidMotionSequence) {
  ConfigurationGaOptions options = PaperOptions();
  options.budget.max_generations = 15;
  options.max_length = 12;
  auto ga = *ConfigurationGa::Create(options);
  int checked = 0;
  while (ga->running()) {
    const std::vector<Candidate> asked = ga->Ask(100);
    std::vector<Result> results;
    for (const Candidate& c : asked) {
      ASSERT_EQ(c.genome.kind_case(), v1::Genome::kMotions);
      const absl::Status valid = model::ValidateMotionSequence(c.genome.motions(), kModules);
      EXPECT_TRUE(valid.ok()) << valid;
      EXPECT_GE(c.genome.motions().actions_size(), options.min_length);
      EXPECT_LE(c.genome.motions().actions_size(), options.max_length);
      for (const v1::Action& a : c.genome.motions().actions()) {
        EXPECT_EQ(a.angle_deg(), std::round(a.angle_deg())) << "whole degrees";
        if (a.code() != v1::Action::ROTATE) {
          EXPECT_EQ(a.angle_deg(), 0.0);
        }
      }
      results.push_back({c.id, LengthFitness(c.genome), false});
      ++checked;
    }
    ASSERT_TRUE(ga->Tell(results).ok());
  }
  EXPECT_EQ(checked, 15 * 60);
}

TEST(ConfigurationGa, SelectionPressureLengthensSequencesWhenLengthIsRewarded) {
  ConfigurationGaOptions options = PaperOptions();
  options.budget.max_generations = 20;
  auto ga = *ConfigurationGa::Create(options);
  testing::Drive(*ga, LengthFitness);
  ASSERT_EQ(ga->history().size(), 20u);
  EXPECT_GT(ga->history().back().mean, ga->history().front().mean + 5);
  EXPECT_EQ(ga->history().back().best, options.max_length);
}

TEST(ConfigurationGa, OnePointCrossoverJoinsAPrefixOfOneParentToASuffixOfTheOther) {
  const v1::MotionSequence a = Sequence({0, 1, 2});
  const v1::MotionSequence b = Sequence({3, 4, 0, 1});
  EXPECT_EQ(Modules(OnePointCrossover(a, b, 2, 1)), (std::vector<int>{0, 1, 4, 0, 1}));
  EXPECT_EQ(Modules(OnePointCrossover(a, b, 0, 4)), (std::vector<int>{}));
  EXPECT_EQ(Modules(OnePointCrossover(a, b, 3, 0)), (std::vector<int>{0, 1, 2, 3, 4, 0, 1}));
}

TEST(ConfigurationGa, CrossoverChangesLengthsWithinTheBounds) {
  ConfigurationGaOptions options = PaperOptions();
  options.crossover_rate = 1.0;
  options.min_length = 1;
  options.max_length = 6;
  const v1::MotionSequence a = Sequence({0, 1, 2, 3, 4});
  const v1::MotionSequence b = Sequence({4, 3, 2, 1, 0});
  std::set<int> lengths;
  for (int i = 0; i < 500; ++i) {
    model::Rng rng(i);
    const v1::MotionSequence child = CrossoverMotions(a, b, options, rng);
    lengths.insert(child.actions_size());
    EXPECT_GE(child.actions_size(), 1);
    EXPECT_LE(child.actions_size(), 6);
  }
  EXPECT_EQ(lengths, (std::set<int>{1, 2, 3, 4, 5, 6}));
}

TEST(ConfigurationGa, MutatingAFieldChangesThatFieldAndNoOther) {
  const v1::Action original = Rotate(2, 3, 45);
  for (int seed = 0; seed < 50; ++seed) {
    model::Rng rng(seed);
    v1::Action a = original;
    MutateActionField(&a, ActionField::kModule, kModules, rng);
    EXPECT_NE(a.module(), original.module());
    EXPECT_LT(a.module(), static_cast<std::uint32_t>(kModules));
    EXPECT_EQ(a.connector(), original.connector());
    EXPECT_EQ(a.angle_deg(), original.angle_deg());

    a = original;
    MutateActionField(&a, ActionField::kConnector, kModules, rng);
    EXPECT_NE(a.connector(), original.connector());
    EXPECT_LT(a.connector(), 7u);
    EXPECT_EQ(a.module(), original.module());

    a = original;
    MutateActionField(&a, ActionField::kAngle, kModules, rng);
    EXPECT_NE(a.angle_deg(), original.angle_deg());
    EXPECT_LE(std::abs(a.angle_deg()), 120.0);
    EXPECT_EQ(a.code(), original.code());

    a = original;
    MutateActionField(&a, ActionField::kCode, kModules, rng);
    EXPECT_NE(a.code(), original.code());
    EXPECT_EQ(a.angle_deg(), 0.0) << "a CONNECT or DISCONNECT carries angle 0";
    EXPECT_EQ(a.module(), original.module());
  }
}

TEST(ConfigurationGa, MutatesAboutFifteenPercentOfTheActions) {
  ConfigurationGaOptions options = PaperOptions();
  options.min_length = options.max_length = 10;  // no insertion or deletion: positions align
  int changed = 0;
  int total = 0;
  for (int i = 0; i < 1000; ++i) {
    model::Rng rng(1000 + i);
    v1::MotionSequence s = model::RandomMotionSequence(rng, kModules, {10, 10});
    const v1::MotionSequence before = s;
    MutateMotions(&s, options, rng);
    ASSERT_EQ(s.actions_size(), 10);
    for (int k = 0; k < 10; ++k) {
      changed += s.actions(k).SerializeAsString() != before.actions(k).SerializeAsString();
      ++total;
    }
  }
  EXPECT_NEAR(static_cast<double>(changed) / total, 0.15, kRateTolerance);
}

TEST(ConfigurationGa, InsertsAndDeletesActionsAtTheMutationRate) {
  const ConfigurationGaOptions options = PaperOptions();
  int longer = 0;
  int shorter = 0;
  constexpr int kTrials = 4000;
  for (int i = 0; i < kTrials; ++i) {
    model::Rng rng(i);
    v1::MotionSequence s = model::RandomMotionSequence(rng, kModules, {5, 5});
    MutateMotions(&s, options, rng);
    longer += s.actions_size() == 6;
    shorter += s.actions_size() == 4;
  }
  // An insertion without a deletion, and the converse: 0.15 * 0.85 each.
  EXPECT_NEAR(static_cast<double>(longer) / kTrials, 0.15 * 0.85, kRateTolerance);
  EXPECT_NEAR(static_cast<double>(shorter) / kTrials, 0.15 * 0.85, kRateTolerance);
}

TEST(ConfigurationGa, TournamentPicksTheFitterAndNeverAFailedOneOverASuccessfulOne) {
  const double kFailed = -std::numeric_limits<double>::infinity();
  const std::vector<double> fitness = {kFailed, 3.0, kFailed, 1.0};
  int wins_of_3 = 0;
  for (int seed = 0; seed < 2000; ++seed) {
    model::Rng rng(seed);
    const int winner = TournamentSelect(fitness, 2, rng);
    // A failed individual wins only a tournament of failed individuals.
    if (fitness[winner] == kFailed) continue;
    wins_of_3 += winner == 1;
  }
  // Binary tournament: 1 - P(neither draw is 1) = 1 - (3/4)^2.
  EXPECT_NEAR(wins_of_3 / 2000.0, 1 - 0.75 * 0.75, 3 * kRateTolerance);
  const std::vector<double> ties = {2.0, 2.0, 2.0};
  model::Rng rng(1);
  EXPECT_EQ(TournamentSelect(ties, 50, rng), 0) << "ties go to the lower index";
}

TEST(ConfigurationGa, TheSameSeedBreedsTheSamePopulations) {
  auto a = *ConfigurationGa::Create(PaperOptions());
  auto b = *ConfigurationGa::Create(PaperOptions());
  ConfigurationGaOptions other = PaperOptions();
  other.seed = 12;
  auto c = *ConfigurationGa::Create(other);
  testing::Drive(*a, LengthFitness, 0, 0, 3);
  testing::Drive(*b, LengthFitness, 0, 0, 3);
  testing::Drive(*c, LengthFitness, 0, 0, 3);
  EXPECT_EQ(a->SaveState().SerializeAsString(), b->SaveState().SerializeAsString());
  EXPECT_NE(a->Ask(1)[0].genome.SerializeAsString(), c->Ask(1)[0].genome.SerializeAsString());
}

}  // namespace
}  // namespace coevo::opt
