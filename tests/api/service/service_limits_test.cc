// The service against careless and hostile requests that are well formed (issue 14): values
// beyond what physics allows, strings echoed back, quotas on what is stored and listed, and calls
// whose caller went away or whose server is shutting down.
#include <chrono>
#include <cmath>
#include <future>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/escaping.h"

#include "api/service/service_test_support.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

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
  // A robot name of a megabyte, through the Evaluate RPC and a spec.
  v1::EvaluateRequest evaluate = LongEvaluation(1);
  evaluate.set_robot(std::string(1 << 20, 'r'));
  auto evaluated = t.client->Evaluate(evaluate);
  EXPECT_EQ(evaluated.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(evaluated.status().message()), HasSubstr("robot: 1048576 bytes is more than the limit"));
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
  auto key = t.client->AskPairs(e->id(), 1, std::string(100000, 'k'));
  EXPECT_EQ(key.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(key.status().message()), HasSubstr("client_key: 100000 bytes"));
}

// --- Quotas -----------------------------------------------------------------------------------

TEST(ServiceLimits, NoMoreExperimentsAreStoredThanTheLimitWhateverTheirState) {
  ServeOptions options;
  options.max_stored_experiments = 3;
  TestServer t(options);
  auto& c = *t.client;
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    auto e = c.CreateExperiment(SmallSpec());
    ASSERT_TRUE(e.ok()) << e.status();
    ASSERT_TRUE(c.CancelExperiment(e->id()).ok());  // no longer counted as created or running
    ids.push_back(e->id());
  }
  auto refused = c.CreateExperiment(SmallSpec());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("experiments: 3 are stored, the limit"));
  ASSERT_TRUE(c.DeleteExperiment(ids[0]).ok());
  EXPECT_TRUE(c.CreateExperiment(SmallSpec()).ok()) << "a deleted experiment frees its place";
}

TEST(ServiceLimits, AStoredExperimentsNameAndSpecAreBoundedInSize) {
  TestServer t;
  auto spec = SmallSpec();
  spec.set_name(std::string(10 << 20, 'n'));
  auto refused = t.client->CreateExperiment(spec);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("spec: 10485"));
  spec.set_name(std::string(300, 'n'));
  refused = t.client->CreateExperiment(spec);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(refused.status().message(), "spec.name: 300 bytes is more than the limit of 256 bytes");
  spec.set_name(std::string(256, 'n'));
  EXPECT_TRUE(t.client->CreateExperiment(spec).ok());
}

TEST(ServiceLimits, ListExperimentsPagesSoThatNoReplyExceedsTheMessageLimit) {
  ServeOptions options;
  options.max_message_bytes = 32 << 10;
  options.server.max_experiments = 100;
  TestServer t(options);
  auto& c = *t.client;
  std::vector<std::string> created;
  for (int i = 0; i < 60; ++i) {
    auto spec = SmallSpec();
    spec.set_name(std::string(250, static_cast<char>('a' + i % 26)));
    auto e = c.CreateExperiment(spec);
    ASSERT_TRUE(e.ok()) << e.status();
    created.push_back(e->id());
  }
  // An old client's request (no page size, no token): the first page, as large as fits.
  auto first = c.ListExperimentsPage({});
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_LT(first->ByteSizeLong(), static_cast<size_t>(options.max_message_bytes));
  EXPECT_GT(first->experiments_size(), 10);
  EXPECT_LT(first->experiments_size(), 60) << "60 experiments of about 1 KB do not fit in 32 KB";
  EXPECT_FALSE(first->next_page_token().empty());
  // The client follows the pages: every experiment once, oldest first.
  auto all = c.ListExperiments();
  ASSERT_TRUE(all.ok()) << all.status();
  std::vector<std::string> listed;
  for (const auto& e : *all) listed.push_back(e.id());
  EXPECT_EQ(listed, created);
  // page_size; and a page whose last experiment was deleted meanwhile continues after it.
  v1::ListExperimentsRequest request;
  request.set_page_size(7);
  auto page = c.ListExperimentsPage(request);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->experiments_size(), 7);
  EXPECT_FALSE(page->next_page_token().empty());
  ASSERT_TRUE(c.DeleteExperiment(created[6]).ok());
  request.set_page_token(page->next_page_token());
  page = c.ListExperimentsPage(request);
  ASSERT_TRUE(page.ok()) << page.status();
  ASSERT_GE(page->experiments_size(), 1);
  EXPECT_EQ(page->experiments(0).id(), created[7]);
  // Only the form the server writes is a token: no sign, space, newline, leading zero or overflow.
  const std::string written = request.page_token();  // the first page's
  ASSERT_EQ(written.rfind("after:", 0), 0u) << written;
  const std::string number = written.substr(6);
  for (const std::string& bad : std::vector<std::string>{"not a token", "after:", "after:+" + number, "after: " + number,
                                 "after:" + number + "\n", "after:0" + number, "after:-1",
                                 "after:99999999999999999999", "after:1x", "AFTER:" + number}) {
    request.set_page_token(bad);
    const auto refused = c.ListExperimentsPage(request);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << "token " << absl::CEscape(bad);
  }
  request.set_page_token(written);
  EXPECT_TRUE(c.ListExperimentsPage(request).ok());
}

// --- Calls whose caller went away -------------------------------------------------------------

TEST(ServiceLimits, AnEvaluateWhoseDeadlinePassesStopsItsSimulations) {
  ServeOptions options;
  options.server.engine_workers = 1;  // one request at a time: the next waits for the first
  options.server.threads = 1;
  TestServer t(options);
  auto stub = v1::CoevoService::NewStub(grpc::CreateChannel(t.target(), grpc::InsecureChannelCredentials()));
  const auto start = Clock::now();
  {
    grpc::ClientContext impatient;
    impatient.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
    v1::EvaluateResponse response;
    // About a minute of simulation on one core of the machine this was written on.
    const grpc::Status gone = stub->Evaluate(&impatient, LongEvaluation(5000), &response);
    EXPECT_EQ(gone.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << gone.error_message();
  }
  // The engine is free again at once: a short request is not queued behind the abandoned one.
  auto next = t.client->Evaluate(LongEvaluation(2));
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_LT(Seconds(Clock::now() - start), 5.0);
}

TEST(ServiceLimits, AShutdownEndsWithinItsGraceWhileAnEvaluateAndARunSimulate) {
  TestServer t;
  // A server-driven run whose every batch simulates for long, and a long Evaluate.
  auto spec = SmallSpec(2, 4);
  spec.mutable_physics()->set_control_steps(5000);
  auto e = t.client->CreateExperiment(spec);
  ASSERT_TRUE(e.ok()) << e.status();
  auto run = std::async(std::launch::async, [&] {
    client::Client c(t.target());
    return c.Run(e->id(), [](const v1::Progress&) { return true; });
  });
  auto evaluate = std::async(std::launch::async, [&] {
    client::Client c(t.target(), 600);
    return c.Evaluate(LongEvaluation(5000)).status();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto start = Clock::now();
  t.server->Shutdown(1.0);
  const double took = Seconds(Clock::now() - start);
  EXPECT_LT(took, 4.0) << "the grace is 1 s";
  EXPECT_FALSE(evaluate.get().ok());
  EXPECT_FALSE(run.get().ok());
}

}  // namespace
// --- Undecodable requests ---------------------------------------------------------------------

// `bytes` sent as the request of `method`, whatever message it expects.
grpc::Status CallWithRawBytes(const std::string& target, const std::string& method, const std::string& bytes) {
  std::string response;
  return RawUnaryCall(target, method, bytes, &response);
}

TEST(ServiceLimits, ARequestWhoseBytesAreNotItsMessageIsInvalidArgumentNamingTheMethod) {
  TestServer t;
  // A field 1 of length 100 with 3 bytes after it, and a tag of field number 0: neither parses.
  for (const std::string& bytes : {std::string("\x0a\x64" "abc"), std::string("\x00\x01", 2)}) {
    // Tell and Ask use gRPC's callback API, CreateExperiment and Evaluate its synchronous one.
    for (const char* method : {"Tell", "AskPairs", "CreateExperiment", "Evaluate"}) {
      const std::string path = std::string("/coevo.v1.CoevoService/") + method;
      const grpc::Status status = CallWithRawBytes(t.target(), path, bytes);
      EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << method << ": " << status.error_message();
      EXPECT_THAT(status.error_message(), HasSubstr("request: "));
      EXPECT_THAT(status.error_message(), HasSubstr(path));
    }
  }
  // A request that parses goes through untouched, and the server is still there.
  const grpc::Status unknown = CallWithRawBytes(t.target(), "/coevo.v1.CoevoService/GetExperiment", "");
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::NOT_FOUND) << unknown.error_message();
  EXPECT_THAT(unknown.error_message(), HasSubstr("experiment_id"));
}

}  // namespace coevo::api
