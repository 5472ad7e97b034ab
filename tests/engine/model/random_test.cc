// Seeded randomness (engine/model/random.h): seed derivation, the generator, and the random
// genomes it draws.
#include "model/random.h"

#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/model/tolerances.h"
#include "model/controller.h"
#include "model/geometry.h"
#include "model/motion.h"

namespace coevo::model {
namespace {

using testing::kMeanTolerance;
using testing::kMomentSamples;
using testing::kVarianceTolerance;

TEST(DeriveSeed, IsStableForTheSameTuple) {
  EXPECT_EQ(DeriveSeed({1, 2, 3}), DeriveSeed({1, 2, 3}));
  // Pinned values: a change here changes every experiment's random draws, which breaks
  // resuming an experiment run by an older build.
  EXPECT_EQ(DeriveSeed({1, 2, 3}), 8157911895043981667ull);
  EXPECT_EQ(DeriveSeed({}), 11400714819323198485ull);
  EXPECT_EQ(DeriveSeed({0}), 12403274948917563253ull);
  EXPECT_EQ(DeriveSeed({2014, 0, 0, 0}), 14958185540772589412ull);
}

TEST(DeriveSeed, DiffersWhenAnyElementChanges) {
  const std::uint64_t base = DeriveSeed({1, 2, 3});
  EXPECT_NE(base, DeriveSeed({1, 2, 4}));
  EXPECT_NE(base, DeriveSeed({0, 2, 3}));
  EXPECT_NE(base, DeriveSeed({1, 3, 3}));
}

TEST(DeriveSeed, DependsOnTheOrderAndTheLengthOfTheTuple) {
  EXPECT_NE(DeriveSeed({1, 2, 3}), DeriveSeed({3, 2, 1}));
  EXPECT_NE(DeriveSeed({1, 2}), DeriveSeed({2, 1}));
  EXPECT_NE(DeriveSeed({1, 2}), DeriveSeed({1, 2, 0}));
  EXPECT_NE(DeriveSeed({}), DeriveSeed({0}));
}

TEST(DeriveSeed, GivesDistinctSeedsForEveryExperimentPopulationGenerationAndIndex) {
  std::set<std::uint64_t> seeds;
  int tuples = 0;
  for (std::uint64_t experiment : {0ull, 1ull, 42ull, 0xFFFFFFFFFFFFFFFFull}) {
    for (std::uint64_t population = 0; population < 2; ++population) {
      for (std::uint64_t generation = 0; generation < 16; ++generation) {
        for (std::uint64_t index = 0; index < 32; ++index) {
          seeds.insert(DeriveSeed({experiment, population, generation, index}));
          ++tuples;
        }
      }
    }
  }
  EXPECT_EQ(static_cast<int>(seeds.size()), tuples);
}

TEST(Rng, IsTheStandardMersenneTwister64) {
  // The C++ standard fixes the 10000th output of a default-seeded mt19937_64.
  Rng rng(5489);
  std::uint64_t value = 0;
  for (int i = 0; i < 10000; ++i) value = rng.Next();
  EXPECT_EQ(value, 9981545732273789042ull);
}

TEST(Rng, TheSameSeedGivesTheSameSequence) {
  Rng a(DeriveSeed({9, 1})), b(DeriveSeed({9, 1}));
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.Next(), b.Next()) << i;
    ASSERT_EQ(a.Uniform01(), b.Uniform01()) << i;
    ASSERT_EQ(a.Normal(), b.Normal()) << i;
    ASSERT_EQ(a.UniformInt(-5, 5), b.UniformInt(-5, 5)) << i;
  }
}

TEST(Rng, DifferentSeedsGiveDifferentSequences) {
  Rng a(DeriveSeed({9, 1})), b(DeriveSeed({9, 2}));
  int same = 0;
  for (int i = 0; i < 100; ++i) same += a.Next() == b.Next();
  EXPECT_EQ(same, 0);
}

TEST(Rng, Uniform01IsInTheHalfOpenUnitIntervalWithMeanOneHalfAndVarianceOneTwelfth) {
  Rng rng(DeriveSeed({1}));
  double sum = 0, sum_sq = 0;
  for (int i = 0; i < kMomentSamples; ++i) {
    const double u = rng.Uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
  }
  const double mean = sum / kMomentSamples;
  EXPECT_NEAR(mean, 0.5, kMeanTolerance);
  EXPECT_NEAR(sum_sq / kMomentSamples - mean * mean, 1.0 / 12.0, kVarianceTolerance);
}

TEST(Rng, Uniform01IsBuiltFromTheTop53BitsOfTheRawOutput) {
  Rng raw(77), uniform(77);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(uniform.Uniform01(), static_cast<double>(raw.Next() >> 11) / 9007199254740992.0);
  }
}

TEST(Rng, UniformStaysInItsHalfOpenRange) {
  Rng rng(DeriveSeed({2}));
  for (int i = 0; i < 10000; ++i) {
    const double x = rng.Uniform(-2.5, 4.0);
    ASSERT_GE(x, -2.5);
    ASSERT_LT(x, 4.0);
  }
}

TEST(Rng, UniformIntCoversItsInclusiveRangeAndNothingElse) {
  Rng rng(DeriveSeed({3}));
  std::set<int> seen;
  for (int i = 0; i < 10000; ++i) {
    const int k = rng.UniformInt(-3, 4);
    ASSERT_GE(k, -3);
    ASSERT_LE(k, 4);
    seen.insert(k);
  }
  EXPECT_EQ(seen.size(), 8u);
  EXPECT_EQ(rng.UniformInt(6, 6), 6);
}

TEST(Rng, NormalHasMeanZeroAndVarianceOne) {
  Rng rng(DeriveSeed({4}));
  double sum = 0, sum_sq = 0;
  for (int i = 0; i < kMomentSamples; ++i) {
    const double z = rng.Normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum_sq += z * z;
  }
  const double mean = sum / kMomentSamples;
  EXPECT_NEAR(mean, 0.0, kMeanTolerance);
  EXPECT_NEAR(sum_sq / kMomentSamples - mean * mean, 1.0, kVarianceTolerance);
}

TEST(Rng, BernoulliZeroNeverAndOneAlwaysSucceeds) {
  Rng rng(DeriveSeed({5}));
  for (int i = 0; i < 1000; ++i) {
    ASSERT_FALSE(rng.Bernoulli(0.0));
    ASSERT_TRUE(rng.Bernoulli(1.0));
  }
}

TEST(RandomMotionSequence, ProducesSequencesThatValidateMotionSequenceAccepts) {
  for (int modules : {1, 5, 17}) {
    for (std::uint64_t seed = 0; seed < 200; ++seed) {
      Rng rng(DeriveSeed({static_cast<std::uint64_t>(modules), seed}));
      const v1::MotionSequence motions = RandomMotionSequence(rng, modules);
      ASSERT_TRUE(ValidateMotionSequence(motions, modules).ok())
          << ValidateMotionSequence(motions, modules) << "\n" << motions.DebugString();
    }
  }
}

TEST(RandomMotionSequence, HasBetweenMinAndMaxActionsUsingEveryLength) {
  RandomMotionOptions options;
  options.min_actions = 2;
  options.max_actions = 5;
  Rng rng(DeriveSeed({6}));
  std::set<int> lengths;
  for (int i = 0; i < 500; ++i) {
    const int n = RandomMotionSequence(rng, 4, options).actions_size();
    ASSERT_GE(n, 2);
    ASSERT_LE(n, 5);
    lengths.insert(n);
  }
  EXPECT_EQ(lengths, (std::set<int>{2, 3, 4, 5}));
}

TEST(RandomMotionSequence, DrawsEveryCodeModuleAndConnectorAndWholeDegreeAnglesForRotateOnly) {
  Rng rng(DeriveSeed({7}));
  std::set<int> codes, modules, connectors;
  for (int i = 0; i < 300; ++i) {
    const v1::MotionSequence motions = RandomMotionSequence(rng, 5);
    for (const auto& a : motions.actions()) {
      codes.insert(a.code());
      modules.insert(a.module());
      connectors.insert(a.connector());
      if (a.code() == v1::Action::ROTATE) {
        EXPECT_EQ(a.angle_deg(), std::round(a.angle_deg()));
        EXPECT_LE(std::abs(a.angle_deg()), kJointLimitDeg);
      } else {
        EXPECT_EQ(a.angle_deg(), 0.0);
      }
    }
  }
  EXPECT_EQ(codes,
            (std::set<int>{v1::Action::ROTATE, v1::Action::CONNECT, v1::Action::DISCONNECT}));
  EXPECT_EQ(modules, (std::set<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(connectors, (std::set<int>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(RandomMotionSequence, FollowsTheCodeWeights) {
  RandomMotionOptions options;
  options.rotate_weight = 0;
  options.connect_weight = 0;
  options.disconnect_weight = 1;
  Rng rng(DeriveSeed({8}));
  for (int i = 0; i < 100; ++i) {
    const v1::MotionSequence motions = RandomMotionSequence(rng, 3, options);
    for (const auto& a : motions.actions()) {
      ASSERT_EQ(a.code(), v1::Action::DISCONNECT);
    }
  }
}

TEST(RandomMotionSequence, TheSameSeedGivesTheSameSequence) {
  Rng a(DeriveSeed({10, 3})), b(DeriveSeed({10, 3}));
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(RandomMotionSequence(a, 7).SerializeAsString(),
              RandomMotionSequence(b, 7).SerializeAsString());
  }
}

TEST(RandomController, HasTheGenomeLengthOfItsHiddenSize) {
  for (int hidden : {1, 5, 12}) {
    Rng rng(DeriveSeed({11, static_cast<std::uint64_t>(hidden)}));
    const v1::ControllerGenome genome = RandomController(rng, hidden);
    EXPECT_EQ(genome.hidden_size(), static_cast<uint32_t>(hidden));
    EXPECT_EQ(genome.weights_size(), ControllerGenomeLength(hidden));
    auto controller = Controller::Create(genome);
    ASSERT_TRUE(controller.ok()) << controller.status();
    EXPECT_EQ(controller->hidden_size(), hidden);
  }
}

TEST(RandomController, DrawsWeightsWithinTheScale) {
  for (double scale : {0.5, 2.0}) {
    Rng rng(DeriveSeed({12}));
    double max_abs = 0;
    for (int i = 0; i < 100; ++i) {
      const v1::ControllerGenome genome = RandomController(rng, 5, scale);
      for (double w : genome.weights()) {
        ASSERT_GE(w, -scale);
        ASSERT_LT(w, scale);
        max_abs = std::max(max_abs, std::abs(w));
      }
    }
    // ...and fill it, rather than a corner of it.
    EXPECT_GT(max_abs, 0.95 * scale);
  }
}

TEST(RandomController, DefaultsToAScaleOfTwo) {
  Rng rng(DeriveSeed({13}));
  double max_abs = 0;
  for (int i = 0; i < 100; ++i) {
    const v1::ControllerGenome genome = RandomController(rng, 5);
    for (double w : genome.weights()) max_abs = std::max(max_abs, std::abs(w));
  }
  EXPECT_LE(max_abs, 2.0);
  EXPECT_GT(max_abs, 1.9);
}

}  // namespace
}  // namespace coevo::model
