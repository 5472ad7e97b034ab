// The parallel evaluator: results by index, bit-identical for any thread count, bad genomes
// refused for the whole batch with the pair and field named.
#include "eval/local_evaluator.h"

#include <atomic>
#include <chrono>
#include <limits>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/random.h"

namespace coevo::eval {
namespace {

using ::testing::HasSubstr;

std::vector<v1::EvaluationPair> RandomPairs(const model::Robot& robot, int count, std::uint64_t seed) {
  std::vector<v1::EvaluationPair> pairs(count);
  for (int i = 0; i < count; ++i) {
    model::Rng rng(model::DeriveSeed({seed, static_cast<std::uint64_t>(i)}));
    *pairs[i].mutable_motions() = model::RandomMotionSequence(rng, robot.module_count());
    *pairs[i].mutable_controller() = model::RandomController(rng, model::kDefaultHiddenSize);
  }
  return pairs;
}

std::unique_ptr<LocalEvaluator> Make(const char* name, int threads, int steps = 30, int robust_samples = 1,
                                      v1::Engine engine = v1::ENGINE_BULLET_HINGE) {
  auto robot = model::BuiltinRobot(name);
  EXPECT_TRUE(robot.ok());
  v1::SimulationParams params;
  params.set_engine(engine);
  params.set_control_steps(steps);
  params.set_robust_samples(robust_samples);
  EvaluatorOptions options;
  options.max_threads = threads;
  auto evaluator = LocalEvaluator::Create(*robot, params, options);
  EXPECT_TRUE(evaluator.ok()) << evaluator.status();
  return *std::move(evaluator);
}

std::vector<std::string> Bits(const std::vector<v1::Evaluation>& evals) {
  std::vector<std::string> out;
  for (const auto& e : evals) out.push_back(e.SerializeAsString());
  return out;
}

TEST(LocalEvaluator, GivesIdenticalBitsWithOneAndTwoThreads) {
  auto one = Make("quadruped16", 1);
  auto two = Make("quadruped16", 2);
  const auto pairs = RandomPairs(one->base(), 6, 7);
  auto a = one->Evaluate(pairs);
  auto b = two->Evaluate(pairs);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(Bits(*a), Bits(*b));
}

TEST(LocalEvaluator, GivesIdenticalMujocoBitsWithOneAndTwoThreadsAndRunAfterRun) {
  auto one = Make("spider17", 1, 30, 1, v1::ENGINE_MUJOCO);
  auto two = Make("spider17", 2, 30, 1, v1::ENGINE_MUJOCO);
  const auto pairs = RandomPairs(one->base(), 6, 7);
  auto a = one->Evaluate(pairs);
  auto b = two->Evaluate(pairs);
  auto c = two->Evaluate(pairs);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(Bits(*a), Bits(*b));
  EXPECT_EQ(Bits(*b), Bits(*c));
  for (const auto& e : *a) {
    EXPECT_EQ(e.params().engine(), v1::ENGINE_MUJOCO);  // every result says which engine made it
    EXPECT_FALSE(e.failed()) << e.failure_reason();
  }
}

TEST(LocalEvaluator, TheTwoEnginesGiveDifferentDistancesForTheSamePairs) {
  auto bullet = Make("worm5", 0, 30);
  auto mujoco = Make("worm5", 0, 30, 1, v1::ENGINE_MUJOCO);
  const auto pairs = RandomPairs(bullet->base(), 4, 11);
  auto a = bullet->Evaluate(pairs);
  auto b = mujoco->Evaluate(pairs);
  ASSERT_TRUE(a.ok() && b.ok());
  int moving = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_NE((*a)[i].distance_cm(), (*b)[i].distance_cm()) << i;
    moving += (*b)[i].distance_cm() > 0.1;
  }
  EXPECT_GT(moving, 0);  // MuJoCo's robots move
}

TEST(LocalEvaluator, GivesIdenticalBitsRunAfterRun) {
  auto evaluator = Make("worm5", 0);
  const auto pairs = RandomPairs(evaluator->base(), 4, 3);
  auto a = evaluator->Evaluate(pairs);
  auto b = evaluator->Evaluate(pairs);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(Bits(*a), Bits(*b));
}

TEST(LocalEvaluator, ResultIBelongsToPairI) {
  auto evaluator = Make("worm5", 2);
  const auto pairs = RandomPairs(evaluator->base(), 4, 11);
  auto batch = evaluator->Evaluate(pairs);
  ASSERT_TRUE(batch.ok());
  for (size_t i = 0; i < pairs.size(); ++i) {
    auto single = EvaluatePair(evaluator->base(), pairs[i], evaluator->params());
    ASSERT_TRUE(single.ok());
    EXPECT_EQ((*batch)[i].SerializeAsString(), single->SerializeAsString()) << "pair " << i;
    EXPECT_EQ((*batch)[i].actions_applied() + (*batch)[i].actions_skipped(),
              static_cast<uint32_t>(pairs[i].motions().actions_size()));
  }
}

TEST(LocalEvaluator, DifferentGenomesGiveDifferentDistances) {
  auto evaluator = Make("worm5", 2);
  auto batch = evaluator->Evaluate(RandomPairs(evaluator->base(), 4, 5));
  ASSERT_TRUE(batch.ok());
  EXPECT_NE((*batch)[0].distance_cm(), (*batch)[1].distance_cm());
}

TEST(LocalEvaluator, RefusesAControllerOfTheWrongLengthNamingThePair) {
  auto evaluator = Make("worm5", 1);
  auto pairs = RandomPairs(evaluator->base(), 3, 1);
  pairs[2].mutable_controller()->mutable_weights()->RemoveLast();
  auto result = evaluator->Evaluate(pairs);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("pairs[2].controller.weights"));
}

TEST(LocalEvaluator, RefusesANaNWeight) {
  auto evaluator = Make("worm5", 1);
  auto pairs = RandomPairs(evaluator->base(), 1, 1);
  pairs[0].mutable_controller()->set_weights(4, std::numeric_limits<double>::quiet_NaN());
  auto result = evaluator->Evaluate(pairs);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("pairs[0].controller.weights[4]"));
}

TEST(LocalEvaluator, RefusesAnActionOnAnUnknownModule) {
  auto evaluator = Make("worm5", 1);
  auto pairs = RandomPairs(evaluator->base(), 1, 1);
  auto* action = pairs[0].mutable_motions()->add_actions();
  action->set_code(v1::Action::ROTATE);
  action->set_module(5);
  auto result = evaluator->Evaluate(pairs);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("pairs[0].motions.actions["));
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("unknown module 5"));
}

TEST(LocalEvaluator, RefusesANonPositiveTimestepAtCreation) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  v1::SimulationParams params;
  params.set_timestep_s(0);
  auto evaluator = LocalEvaluator::Create(*robot, params);
  EXPECT_EQ(evaluator.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(evaluator.status().message()), HasSubstr("params.timestep_s"));
}

TEST(LocalEvaluator, EchoesTheResolvedParametersWithEveryResult) {
  auto evaluator = Make("worm5", 1, 5);
  auto batch = evaluator->Evaluate(RandomPairs(evaluator->base(), 2, 1));
  ASSERT_TRUE(batch.ok());
  for (const auto& e : *batch) {
    EXPECT_EQ(e.params().control_steps(), 5u);
    EXPECT_TRUE(e.params().has_timestep_s());
  }
}


TEST(LocalEvaluator, ARobustFitnessIsTheMeanOverSamplesTheFirstBeingTheNominalPhysics) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  const auto pairs = RandomPairs(*robot, 3, 21);
  auto nominal = Make("worm5", 1, 20, 1)->Evaluate(pairs);
  auto robust = Make("worm5", 1, 20, 4)->Evaluate(pairs);
  ASSERT_TRUE(nominal.ok() && robust.ok());
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& e = (*robust)[i];
    EXPECT_TRUE((*nominal)[i].sample_distances_cm().empty());
    ASSERT_EQ(e.sample_distances_cm_size(), 4);
    EXPECT_EQ(e.sample_distances_cm(0), (*nominal)[i].distance_cm());
    if (e.failed()) continue;
    double sum = 0;
    for (double d : e.sample_distances_cm()) sum += d;
    EXPECT_DOUBLE_EQ(e.distance_cm(), sum / 4);
    EXPECT_NE(e.sample_distances_cm(1), e.sample_distances_cm(0)) << "the samples perturb the physics";
    EXPECT_NEAR(e.simulated_s(), 4 * (*nominal)[i].simulated_s(), 0.05);
  }
}

TEST(LocalEvaluator, GivesIdenticalRobustBitsWithOneAndTwoThreads) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  const auto pairs = RandomPairs(*robot, 4, 22);
  auto one = Make("worm5", 1, 20, 3)->Evaluate(pairs);
  auto two = Make("worm5", 2, 20, 3)->Evaluate(pairs);
  ASSERT_TRUE(one.ok() && two.ok());
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ((*one)[i].SerializeAsString(), (*two)[i].SerializeAsString()) << "pair " << i;
  }
}

TEST(LocalEvaluator, AStopFlagEndsABatchOfLongPairsWithinAPhysicsStep) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  v1::SimulationParams params;
  params.set_control_steps(5000);  // about a minute a pair on one core
  std::atomic<bool> stop{false};
  EvaluatorOptions options;
  options.max_threads = 1;
  options.stop = &stop;
  auto evaluator = LocalEvaluator::Create(*robot, params, options);
  ASSERT_TRUE(evaluator.ok()) << evaluator.status();
  const auto start = std::chrono::steady_clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop.store(true);
  });
  auto results = (*evaluator)->Evaluate(RandomPairs(*robot, 4, 1));
  stopper.join();
  EXPECT_EQ(results.status().code(), absl::StatusCode::kCancelled) << results.status();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
}

}  // namespace
}  // namespace coevo::eval
