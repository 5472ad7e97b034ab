// The cost estimate that the server's memory and store bounds rest on: every controller optimizer
// is counted by its own population, as its row names it.
#include "api/experiments/experiment_cost.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/experiments/experiment_spec.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

v1::ExperimentSpec ControllersOnly(v1::ControllerOptimizer optimizer) {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_mode(v1::MODE_CONTROLLERS);
  spec.set_controller_optimizer(optimizer);
  spec.set_generations(10);
  spec.mutable_controller_ga()->set_population_size(60);
  return spec;
}

TEST(ExperimentCost, ARandomSearchIsCostedByItsOwnPopulationNotTheGas) {
  v1::ExperimentSpec spec = ControllersOnly(v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH);
  spec.mutable_random_search()->set_population_size(10000);
  const ExperimentCost big = EstimateExperimentCost(ResolveSpec(spec));
  EXPECT_EQ(big.pairs_per_generation, 10000u);
  EXPECT_EQ(big.evaluations, 100000u);
  EXPECT_THAT(big.fields, HasSubstr("random_search.population_size 10000"));
  spec.mutable_random_search()->set_population_size(60);
  const ExperimentCost small = EstimateExperimentCost(ResolveSpec(spec));
  EXPECT_GT(big.bytes, 100 * small.bytes / 2);  // grows with the population it holds
  EXPECT_GT(big.stored_bytes, small.stored_bytes);
}

TEST(ExperimentCost, AJointModeGenerationIsOnePairAnIndexNotOneAPopulation) {
  v1::ExperimentSpec spec = ControllersOnly(v1::CONTROLLER_OPTIMIZER_GA);
  spec.mutable_configuration_ga()->set_population_size(60);
  spec.set_mode(v1::MODE_COEVOLUTION);
  EXPECT_EQ(EstimateExperimentCost(ResolveSpec(spec)).pairs_per_generation, 120u);
  spec.set_mode(v1::MODE_JOINT);
  const ExperimentCost joint = EstimateExperimentCost(ResolveSpec(spec));
  EXPECT_EQ(joint.pairs_per_generation, 60u);
  EXPECT_EQ(joint.evaluations, 600u);
}

TEST(ExperimentCost, EveryControllerOptimizerNamesTheFieldOfItsPopulation) {
  const struct {
    v1::ControllerOptimizer optimizer;
    const char* field;
  } rows[] = {{v1::CONTROLLER_OPTIMIZER_GA, "controller_ga.population_size 60"},
              {v1::CONTROLLER_OPTIMIZER_NLOPT, "nlopt.generation_size"},
              {v1::CONTROLLER_OPTIMIZER_EXTERNAL, "external_controllers.population_size"},
              {v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH, "random_search.population_size"}};
  for (const auto& row : rows) {
    EXPECT_THAT(EstimateExperimentCost(ResolveSpec(ControllersOnly(row.optimizer))).fields, HasSubstr(row.field))
        << v1::ControllerOptimizer_Name(row.optimizer);
  }
}

}  // namespace
}  // namespace coevo::api
