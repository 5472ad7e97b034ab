// The gRPC service end to end: a server on port 0, real clients, every status code of the
// service's table, concurrent clients, leases, and a restart that loses nothing acknowledged.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <google/protobuf/util/message_differencer.h>

#include "api/experiments/local_run.h"
#include "api/service/clock.h"
#include "api/service/service_test_support.h"
#include "api/store/sqlite_store.h"
#include "eval/local_evaluator.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> HistoryRows(const v1::Experiment& e) {
  std::vector<std::string> rows;
  for (const auto& r : e.history()) rows.push_back(r.SerializeAsString());
  return rows;
}

// Asks every pair of experiment `id`, has the server evaluate them and tells them, to the end;
// then its history is the local run's of the same spec, row for row.
void ExpectAskTellGivesTheHistoryOfALocalRun(const v1::ExperimentSpec& spec) {
  TestServer t;
  auto created = t.client->CreateExperiment(spec);
  ASSERT_TRUE(created.ok()) << created.status();
  for (;;) {
    auto tasks = t.client->AskPairs(created->id(), 5, "worker");
    ASSERT_TRUE(tasks.ok()) << tasks.status();
    if (tasks->empty()) break;
    v1::EvaluateRequest request;
    request.set_experiment_id(created->id());
    for (const auto& task : *tasks) *request.add_pairs() = task.pair();
    auto evals = t.client->Evaluate(request);
    ASSERT_TRUE(evals.ok()) << evals.status();
    std::vector<v1::PairFitness> results;
    for (size_t i = 0; i < tasks->size(); ++i) {
      v1::PairFitness r;
      r.set_id((*tasks)[i].id());
      r.set_distance_cm((*evals)[i].distance_cm());
      r.set_failed((*evals)[i].failed());
      results.push_back(r);
    }
    ASSERT_TRUE(t.client->Tell(created->id(), results).ok());
  }
  auto done = t.client->GetExperiment(created->id(), /*include_history=*/true);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state(), v1::COMPLETED);
  auto local = RunLocally(spec, {});
  ASSERT_TRUE(local.ok()) << local.status();
  ASSERT_EQ(done->history_size(), static_cast<int>(local->history.size()));
  for (int i = 0; i < done->history_size(); ++i) {
    EXPECT_EQ(done->history(i).SerializeAsString(), opt::ToProto(local->history[i]).SerializeAsString()) << "row " << i;
  }
}

TEST(Service, AskTellWithServerEvaluationsGivesTheHistoryOfALocalRun) {
  ASSERT_NO_FATAL_FAILURE(ExpectAskTellGivesTheHistoryOfALocalRun(SmallSpec()));
}

TEST(Service, AJointModeExperimentAsksEveryPairAsAControllerAndGivesTheHistoryOfALocalRun) {
  v1::ExperimentSpec spec = SmallSpec();
  spec.set_mode(v1::MODE_JOINT);
  ASSERT_NO_FATAL_FAILURE(ExpectAskTellGivesTheHistoryOfALocalRun(spec));
  TestServer t;
  auto e = t.client->CreateExperiment(spec);
  ASSERT_TRUE(e.ok()) << e.status();
  auto controllers = t.client->Ask(e->id(), v1::POPULATION_CONTROLLERS, 100, "k");
  ASSERT_TRUE(controllers.ok());
  EXPECT_EQ(controllers->size(), 4u) << "one pair an index";
  const auto configurations = t.client->Ask(e->id(), v1::POPULATION_CONFIGURATION, 100, "k");
  EXPECT_EQ(configurations.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(configurations.status().message()), HasSubstr("joint-mode experiment asks every pair"));
}

TEST(Service, ConcurrentClientsTellingAtOnceCountExactlyAndChangeNothing) {
  TestServer t;
  auto reference_id = t.client->CreateExperiment(SmallSpec(4, 16));
  ASSERT_TRUE(reference_id.ok());
  const int reference_tells = DriveWithFakeFitness(*t.client, reference_id->id(), "solo", 3);
  auto reference = t.client->GetExperiment(reference_id->id(), true);
  ASSERT_TRUE(reference.ok());

  auto shared = t.client->CreateExperiment(SmallSpec(4, 16));
  ASSERT_TRUE(shared.ok());
  std::atomic<int> told{0};
  std::vector<std::thread> clients;
  for (int k = 0; k < 8; ++k) {
    clients.emplace_back([&, k] {
      client::Client c(t.target());
      told += DriveWithFakeFitness(c, shared->id(), "client-" + std::to_string(k), 2);
    });
  }
  for (auto& c : clients) c.join();
  auto result = t.client->GetExperiment(shared->id(), true);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->state(), v1::COMPLETED);
  EXPECT_EQ(told.load(), reference_tells);                       // nothing lost, nothing twice
  EXPECT_EQ(result->evaluations(), static_cast<uint64_t>(reference_tells));
  EXPECT_EQ(HistoryRows(*result), HistoryRows(*reference));        // whatever the number of clients
}

TEST(Service, TellIsIdempotentAndRefusesAConflictingValue) {
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  auto tasks = t.client->AskPairs(e->id(), 1);
  ASSERT_TRUE(tasks.ok() && tasks->size() == 1);
  v1::PairFitness r;
  r.set_id((*tasks)[0].id());
  r.set_distance_cm(4.5);
  auto first = t.client->Tell(e->id(), {r});
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->accepted(), 1u);
  auto again = t.client->Tell(e->id(), {r});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), 1u);
  EXPECT_EQ(again->experiment().evaluations(), 1u);
  r.set_distance_cm(4.6);
  auto conflict = t.client->Tell(e->id(), {r});
  EXPECT_EQ(conflict.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(conflict.status().message()), HasSubstr("already told 4.5"));
}

TEST(Service, EveryStatusCodeOfTheTableIsProvokedAndNamesTheField) {
  ServeOptions options;
  options.server.max_experiments = 2;
  options.server.limits.max_population = 100;
  TestServer t(options);
  auto& c = *t.client;
  // INVALID_ARGUMENT: a bad spec.
  auto spec = SmallSpec();
  spec.mutable_configuration_ga()->set_mutation_rate(2);
  auto bad = c.CreateExperiment(spec);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("spec.configuration_ga.mutation_rate"));
  // RESOURCE_EXHAUSTED: a spec over the limits.
  spec = SmallSpec();
  spec.mutable_controller_ga()->set_population_size(500);
  auto big = c.CreateExperiment(spec);
  EXPECT_EQ(big.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(big.status().message()), HasSubstr("spec.controller_ga.population_size"));
  // NOT_FOUND: an unknown experiment.
  auto missing = c.GetExperiment("exp-404");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(missing.status().message()), HasSubstr("experiment_id"));

  auto e = c.CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  auto tasks = c.AskPairs(e->id(), 2);
  ASSERT_TRUE(tasks.ok() && tasks->size() == 2);
  // INVALID_ARGUMENT: NaN.
  v1::PairFitness nan;
  nan.set_id((*tasks)[0].id());
  nan.set_distance_cm(std::numeric_limits<double>::quiet_NaN());
  auto told_nan = c.Tell(e->id(), {nan});
  EXPECT_EQ(told_nan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(told_nan.status().message()), HasSubstr("results[0].distance_cm"));
  // NOT_FOUND: an unknown candidate.
  v1::PairFitness unknown;
  unknown.set_id(999999);
  unknown.set_distance_cm(1);
  auto told_unknown = c.Tell(e->id(), {unknown});
  EXPECT_EQ(told_unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(told_unknown.status().message()), HasSubstr("results[0].id"));
  // INVALID_ARGUMENT: a genome of the wrong length, through Evaluate.
  v1::EvaluateRequest evaluate;
  evaluate.set_robot("worm5");
  evaluate.add_pairs()->mutable_controller()->add_weights(1.0);
  auto evaluated = c.Evaluate(evaluate);
  EXPECT_EQ(evaluated.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(evaluated.status().message()), HasSubstr("pairs[0].controller.weights"));
  // INVALID_ARGUMENT: a bad count, a missing population.
  EXPECT_EQ(c.AskPairs(e->id(), 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c.Ask(e->id(), v1::POPULATION_UNSPECIFIED, 1).status().code(), absl::StatusCode::kInvalidArgument);
  // RESOURCE_EXHAUSTED: too many concurrent experiments.
  auto second = c.CreateExperiment(SmallSpec());
  ASSERT_TRUE(second.ok());
  auto third = c.CreateExperiment(SmallSpec());
  EXPECT_EQ(third.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(third.status().message()), HasSubstr("experiments"));
  // FAILED_PRECONDITION: a tell on a cancelled experiment.
  ASSERT_TRUE(c.CancelExperiment(e->id()).ok());
  v1::PairFitness late;
  late.set_id((*tasks)[1].id());
  late.set_distance_cm(1);
  auto told_late = c.Tell(e->id(), {late});
  EXPECT_EQ(told_late.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(told_late.status().message()), HasSubstr("CANCELLED"));
  // RESOURCE_EXHAUSTED from gRPC itself: a message over the size limit.
  v1::EvaluateRequest huge;
  huge.set_robot("worm5");
  auto* weights = huge.add_pairs()->mutable_controller()->mutable_weights();
  for (int i = 0; i < (17 << 20) / 8; ++i) weights->Add(0.0);
  EXPECT_EQ(c.Evaluate(huge).status().code(), absl::StatusCode::kResourceExhausted);
  // A bad request changed nothing stored.
  auto after = c.GetExperiment(second->id());
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->evaluations(), 0u);
}

TEST(Service, AnAskedPairNotToldWithinItsLeaseIsOfferedAgainUnchanged) {
  ManualClock clock;  // the lease runs out when the test moves the clock, not after a sleep
  ServeOptions options;
  options.server.lease_s = 60;
  options.server.clock = &clock;
  TestServer t(options);
  auto e = t.client->CreateExperiment(SmallSpec(2, 2));  // 2 + 2 pairs per generation
  ASSERT_TRUE(e.ok());
  auto a = t.client->AskPairs(e->id(), 4, "a");
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a->size(), 4u);
  auto b = t.client->AskPairs(e->id(), 4, "b");
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(b->empty());  // all leased to a
  auto a_again = t.client->AskPairs(e->id(), 4, "a");
  ASSERT_TRUE(a_again.ok());
  ASSERT_EQ(a_again->size(), 4u);  // the same key gets its own pending pairs back
  EXPECT_EQ((*a_again)[0].id(), (*a)[0].id());
  clock.Advance(std::chrono::seconds(59));
  auto b_within = t.client->AskPairs(e->id(), 4, "b");
  ASSERT_TRUE(b_within.ok());
  EXPECT_TRUE(b_within->empty()) << "a's lease, renewed by its second ask, has a second left";
  clock.Advance(std::chrono::seconds(2));
  auto b_later = t.client->AskPairs(e->id(), 4, "b");
  ASSERT_TRUE(b_later.ok());
  ASSERT_EQ(b_later->size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ((*b_later)[i].id(), (*a)[i].id());
    EXPECT_EQ((*b_later)[i].pair().SerializeAsString(), (*a)[i].pair().SerializeAsString());
  }
}

TEST(Service, AskForOnePopulationGivesOnlyItsPairs) {
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  auto controllers = t.client->Ask(e->id(), v1::POPULATION_CONTROLLERS, 100, "k");
  ASSERT_TRUE(controllers.ok());
  EXPECT_EQ(controllers->size(), 4u);
  for (const auto& task : *controllers) EXPECT_EQ(task.population(), v1::POPULATION_CONTROLLERS);
  auto configurations = t.client->Ask(e->id(), v1::POPULATION_CONFIGURATION, 100, "k");
  ASSERT_TRUE(configurations.ok());
  EXPECT_EQ(configurations->size(), 4u);
  for (const auto& task : *configurations) EXPECT_EQ(task.population(), v1::POPULATION_CONFIGURATION);
}

TEST(Service, RunDrivesTheExperimentOnTheServerAndStreamsEveryGeneration) {
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  std::vector<v1::Progress> seen;
  ASSERT_TRUE(t.client->Run(e->id(), [&](const v1::Progress& p) {
                seen.push_back(p);
                return true;
              }).ok());
  ASSERT_GE(seen.size(), 2u);
  EXPECT_TRUE(seen.back().done());
  EXPECT_EQ(seen.back().experiment().state(), v1::COMPLETED);
  int rows = 0;
  for (const auto& p : seen) rows += p.has_row();
  EXPECT_EQ(rows, 6);  // 3 generations x 2 populations
  auto local = RunLocally(SmallSpec(), {});
  ASSERT_TRUE(local.ok());
  auto best = t.client->GetBest(e->id());
  ASSERT_TRUE(best.ok());
  EXPECT_DOUBLE_EQ(best->best().evaluation().distance_cm(), local->summary.best_distance_cm());
  // Watch on a finished experiment replays its rows and ends.
  int watched = 0;
  ASSERT_TRUE(t.client->Watch(e->id(), [&](const v1::Progress& p) {
                watched += p.has_row();
                return true;
              }).ok());
  EXPECT_EQ(watched, 6);
}

TEST(Service, AWatcherAskingForBatchesGetsEveryRowInOrderAndTheExperimentOnTheLastRowOfABatch) {
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  ASSERT_TRUE(t.client->Run(e->id(), [](const v1::Progress&) { return true; }).ok());
  auto finished = t.client->GetExperiment(e->id(), /*include_history=*/true);
  ASSERT_TRUE(finished.ok());
  ASSERT_EQ(finished->history_size(), 6);
  // A finished experiment's rows are all there at once: one batch.
  std::vector<v1::Progress> seen;
  ASSERT_TRUE(t.client->Watch(e->id(), [&](const v1::Progress& p) {
                seen.push_back(p);
                return true;
              }, absl::Seconds(0.2)).ok());
  ASSERT_EQ(seen.size(), 8u);  // the experiment, 6 rows, done
  EXPECT_FALSE(seen.front().has_row());
  EXPECT_TRUE(seen.front().has_experiment());
  for (int i = 0; i < 6; ++i) {
    const v1::Progress& p = seen[i + 1];
    ASSERT_TRUE(p.has_row());
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(p.row(), finished->history(i))) << "row " << i;
    EXPECT_EQ(p.has_experiment(), i == 5) << "row " << i;
  }
  EXPECT_TRUE(seen.back().done());
  EXPECT_EQ(seen.back().experiment().state(), v1::COMPLETED);
}

TEST(Service, RefusesAWatchIntervalThatIsNegativeOrPastAMinute) {  // NaN: tests/api/service/hostile/corpus.txt
  TestServer t;
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok());
  for (double interval : {-1.0, 61.0, std::numeric_limits<double>::infinity()}) {
    absl::Status s = t.client->Watch(e->id(), [](const v1::Progress&) { return false; }, absl::Seconds(interval));
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << interval;
    EXPECT_THAT(std::string(s.message()), HasSubstr("min_interval_s")) << interval;
  }
}

TEST(Service, ARestartedServerResumesWithNothingLostOrCountedTwice) {
  const std::string dir = TempDir();
  ServeOptions options;
  options.db = dir + "/coevo.db";
  std::string id;
  int told_before = 0;
  {
    TestServer t(options);
    auto e = t.client->CreateExperiment(SmallSpec(4, 8));
    ASSERT_TRUE(e.ok());
    id = e->id();
    // Tell part of the run, stopping mid-generation.
    for (int round = 0; round < 5; ++round) {
      auto tasks = t.client->AskPairs(id, 5, "w");
      ASSERT_TRUE(tasks.ok());
      const std::vector<v1::PairFitness> results = FakeResults(*tasks);
      ASSERT_TRUE(t.client->Tell(id, results).ok());
      told_before += static_cast<int>(results.size());
    }
  }
  TestServer restarted(options);
  auto resumed = restarted.client->GetExperiment(id);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->evaluations(), static_cast<uint64_t>(told_before));
  DriveWithFakeFitness(*restarted.client, id, "w2", 5);
  auto finished = restarted.client->GetExperiment(id, true);
  ASSERT_TRUE(finished.ok());
  EXPECT_EQ(finished->state(), v1::COMPLETED);

  auto reference = restarted.client->CreateExperiment(SmallSpec(4, 8));
  ASSERT_TRUE(reference.ok());
  DriveWithFakeFitness(*restarted.client, reference->id(), "r", 5);
  auto expected = restarted.client->GetExperiment(reference->id(), true);
  ASSERT_TRUE(expected.ok());
  EXPECT_EQ(HistoryRows(*finished), HistoryRows(*expected));
}

TEST(Service, AnswersTheGrpcHealthCheck) {
  TestServer t;
  std::string response;
  const grpc::Status status = CheckHealth(t.target(), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response, std::string("\x08\x01", 2));  // status: SERVING
}

TEST(Service, KeepsItsExperimentsInTheStoreItsFactoryOpens) {
  // The store back end is injected: a factory that opens an in-memory SQLite store and remembers it.
  ExperimentStore* opened = nullptr;
  std::string location;
  ServeOptions options;
  options.db = "the-location-it-is-given";
  options.stores = [&](const std::string& where) -> absl::StatusOr<std::unique_ptr<ExperimentStore>> {
    location = where;
    auto store = SqliteStore::Open(":memory:");
    if (!store.ok()) return store.status();
    opened = store->get();
    return std::unique_ptr<ExperimentStore>(*std::move(store));
  };
  TestServer t(options);
  EXPECT_EQ(location, "the-location-it-is-given");
  ASSERT_NE(opened, nullptr);
  auto e = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok()) << e.status();
  auto stored = opened->LoadAll();
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->size(), 1u);
  EXPECT_EQ((*stored)[0].id, e->id());
  EXPECT_NE(::access("the-location-it-is-given", F_OK), 0) << "the default SQLite file was not opened";
}

TEST(Service, RefusesToStartWhenItsStoreCannotBeOpened) {
  ServeOptions options;
  options.listen = "127.0.0.1:0";
  options.stores = [](const std::string&) -> absl::StatusOr<std::unique_ptr<ExperimentStore>> {
    return absl::UnavailableError("db: the store is down");
  };
  auto server = Server::Start(options);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().message(), "db: the store is down");
}

}  // namespace
}  // namespace coevo::api
