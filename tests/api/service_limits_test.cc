// The service against careless and hostile requests that are well formed (issue 14): values
// beyond what physics allows, and strings echoed back.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/service_test_support.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

v1::PairFitness Fitness(std::uint64_t id, double distance, bool failed = false) {
  v1::PairFitness r;
  r.set_id(id);
  r.set_distance_cm(distance);
  r.set_failed(failed);
  return r;
}

// One pair on worm5 whose simulation takes long: `control_steps` of the default physics (5000:
// about a minute on one core).
v1::EvaluateRequest LongEvaluation(int control_steps) {
  v1::EvaluateRequest request;
  request.set_robot("worm5");
  request.mutable_physics()->set_control_steps(control_steps);
  auto* controller = request.add_pairs()->mutable_controller();
  controller->set_hidden_size(5);
  for (int i = 0; i < 32; ++i) controller->add_weights(0.3 * std::sin(i));
  return request;
}

// --- Values -----------------------------------------------------------------------------------

TEST(ServiceLimits, ATellBeyondTenKilometresIsRefusedNamingTheResultAndHistoriesStayFinite) {
  TestServer t;
  auto& c = *t.client;
  auto e = c.CreateExperiment(SmallSpec(1, 4));
  ASSERT_TRUE(e.ok()) << e.status();
  auto tasks = c.AskPairs(e->id(), 100);
  ASSERT_TRUE(tasks.ok() && tasks->size() == 8u);

  auto refused = c.Tell(e->id(), {Fitness((*tasks)[0].id(), 1.0), Fitness((*tasks)[1].id(), 1e308)});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("results[1].distance_cm: 1e+308 is beyond the bound"));
  EXPECT_EQ(c.Tell(e->id(), {Fitness((*tasks)[0].id(), -2e6)}).status().code(), absl::StatusCode::kInvalidArgument);
  auto after = c.GetExperiment(e->id());
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->evaluations(), 0u) << "a refused batch tells nothing";

  // At the bound, and a failed result whatever its value, are accepted; the statistics are finite.
  std::vector<v1::PairFitness> results;
  for (size_t i = 0; i < tasks->size(); ++i) {
    results.push_back(i == 3 ? Fitness((*tasks)[i].id(), 1e308, /*failed=*/true)
                             : Fitness((*tasks)[i].id(), i % 2 ? 1e6 : -1e6));
  }
  auto told = c.Tell(e->id(), results);
  ASSERT_TRUE(told.ok()) << told.status();
  auto finished = c.GetExperiment(e->id(), true);
  ASSERT_TRUE(finished.ok());
  ASSERT_EQ(finished->history_size(), 2);
  for (const auto& row : finished->history()) {
    EXPECT_TRUE(std::isfinite(row.mean()) && std::isfinite(row.stddev())) << row.ShortDebugString();
  }
}

// --- Echoes -----------------------------------------------------------------------------------

TEST(ServiceLimits, AnUnknownIdOfAMegabyteIsNotFoundWithAShortMessage) {
  TestServer t;
  auto& c = *t.client;
  const std::string huge(1 << 20, 'x');
  auto expect_short = [&](const absl::Status& s, const char* call) {
    EXPECT_EQ(s.code(), absl::StatusCode::kNotFound) << call << ": " << s.ToString().substr(0, 200);
    EXPECT_LT(s.message().size(), 200u) << call;
    EXPECT_THAT(std::string(s.message()), HasSubstr("experiment_id: no experiment 'xxxx")) << call;
    EXPECT_THAT(std::string(s.message()), HasSubstr("(1048576 bytes)")) << call;
  };
  expect_short(c.GetExperiment(huge).status(), "GetExperiment");
  expect_short(c.Tell(huge, {Fitness(1, 1)}).status(), "Tell");
  expect_short(c.AskPairs(huge, 1).status(), "AskPairs");
  expect_short(c.CancelExperiment(huge).status(), "CancelExperiment");
  expect_short(c.DeleteExperiment(huge), "DeleteExperiment");
  expect_short(c.GetBest(huge).status(), "GetBest");
  v1::EvaluateRequest evaluate = LongEvaluation(1);
  evaluate.set_experiment_id(huge);
  evaluate.clear_robot();
  expect_short(c.Evaluate(evaluate).status(), "Evaluate");
  // A short unknown id is quoted whole.
  EXPECT_THAT(std::string(c.GetExperiment("exp-404").status().message()), HasSubstr("'exp-404'"));
}

TEST(ServiceLimits, EveryMessageStaysShortWhateverTheRequestEchoes) {
  TestServer t;
  // A robot name of a megabyte, echoed by the Evaluate RPC's refusal: cut.
  v1::EvaluateRequest evaluate = LongEvaluation(1);
  evaluate.set_robot(std::string(1 << 20, 'r'));
  auto evaluated = t.client->Evaluate(evaluate);
  EXPECT_EQ(evaluated.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(evaluated.status().message()), HasSubstr("unknown built-in robot 'rrrr"));
  EXPECT_LT(evaluated.status().message().size(), 1100u);
  v1::ExperimentSpec spec = SmallSpec();
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
  spec.mutable_nlopt()->set_algorithm(std::string(60, 'G'));  // under the size limit, unknown
  auto created = t.client->CreateExperiment(spec);
  EXPECT_EQ(created.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(created.status().message()), HasSubstr("nlopt.algorithm"));
  EXPECT_LT(created.status().message().size(), 1100u);
}

TEST(ServiceLimits, ACountOverTheLimitIsNamedWithTheValueSent) {
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  v1::AskRequest request;
  request.set_experiment_id(e->id());
  request.set_count(2147483648u);  // 2^31: beyond int
  auto channel = grpc::CreateChannel(t.target(), grpc::InsecureChannelCredentials());
  auto stub = v1::CoevoService::NewStub(channel);
  for (bool pairs : {true, false}) {
    grpc::ClientContext context;
    v1::AskResponse response;
    request.set_population(pairs ? v1::POPULATION_UNSPECIFIED : v1::POPULATION_CONTROLLERS);
    const grpc::Status s = pairs ? stub->AskPairs(&context, request, &response) : stub->Ask(&context, request, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_EQ(s.error_message(), "count: 2147483648 is more than the limit of 4096");
  }
}

}  // namespace
}  // namespace coevo::api
