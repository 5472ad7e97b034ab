// The registry under store failures and races: a store whose commits can be held or made to fail
// (as LevelDB's SpecialEnv injects faults), driving the group commit and the reload after a
// failed commit.
#include "api/service/registry.h"

#include "api/service/server.h"  // DefaultServerOptions(): the registry with the default back end

#include <atomic>
#include <cmath>
#include <limits>
#include <condition_variable>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "api/experiments/experiment_cost.h"
#include "api/service/clock.h"
#include "api/service/faulty_store.h"
#include "api/small_spec.h"

namespace coevo::api {
namespace {

constexpr auto kSettle = std::chrono::milliseconds(200);  // lets another thread reach its wait

v1::PairFitness Fitness(std::uint64_t id, double distance) {
  v1::PairFitness r;
  r.set_id(id);
  r.set_distance_cm(distance);
  return r;
}

TEST(Registry, ADuplicateOfATellLostToAFailedCommitIsNeverAcknowledged) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "k");
  ASSERT_GE(asked.tasks_size(), 3);
  const auto p0 = asked.tasks(0).id(), p1 = asked.tasks(1).id(), p2 = asked.tasks(2).id();

  store.HoldNextCommit();
  auto leader = std::async(std::launch::async, [&] { return registry->Tell(e.id(), {Fitness(p0, 1)}); });
  store.WaitUntilHolding();
  auto first = std::async(std::launch::async, [&] { return registry->Tell(e.id(), {Fitness(p1, 2)}); });
  std::this_thread::sleep_for(kSettle);
  auto duplicate = std::async(std::launch::async, [&] { return registry->Tell(e.id(), {Fitness(p1, 2)}); });
  std::this_thread::sleep_for(kSettle);
  store.FailCommitAfter(1);  // the commit after the held one: p1's
  store.Release();

  ASSERT_TRUE(leader.get().ok());
  ASSERT_EQ(first.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  ASSERT_EQ(duplicate.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(first.get().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(duplicate.get().status().code(), absl::StatusCode::kUnavailable);
  // Nothing of p1 is stored, and the experiment went back to the store: p1 is pending again.
  const auto stored = store.inner().LoadTells(e.id(), 0);
  ASSERT_TRUE(stored.ok());
  for (const auto& t : *stored) EXPECT_NE(t.pair_id, p1);
  auto retold = registry->Tell(e.id(), {Fitness(p1, 99)});
  ASSERT_TRUE(retold.ok()) << retold.status();
  EXPECT_EQ(retold->accepted(), 1u);
  EXPECT_TRUE(registry->Tell(e.id(), {Fitness(p2, 3)}).ok());
}

TEST(Registry, AnAsynchronousTellIsAnsweredOnlyOnceDurableAndExactlyOnce) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "k");
  ASSERT_GE(asked.tasks_size(), 2);

  store.HoldNextCommit();
  std::atomic<int> answers{0};
  std::promise<absl::StatusOr<v1::TellResponse>> answer;
  registry->TellAsync(e.id(), {Fitness(asked.tasks(0).id(), 1)}, [&](absl::StatusOr<v1::TellResponse> r) {
    if (++answers == 1) answer.set_value(std::move(r));
  });
  store.WaitUntilHolding();  // the committer has the tell, TellAsync has returned
  std::this_thread::sleep_for(kSettle);
  EXPECT_EQ(answers.load(), 0);  // not durable yet: no answer
  store.Release();
  auto told = answer.get_future().get();
  ASSERT_TRUE(told.ok()) << told.status();
  EXPECT_EQ(told->accepted(), 1u);
  const auto stored = store.inner().LoadTells(e.id(), 0);
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->size(), 1u);
  EXPECT_EQ((*stored)[0].pair_id, asked.tasks(0).id());

  // An error found before anything is applied is answered at once, on the caller's thread.
  bool refused = false;
  registry->TellAsync(e.id(), {Fitness(987654321, 1)}, [&](absl::StatusOr<v1::TellResponse> r) {
    refused = r.status().code() == absl::StatusCode::kNotFound;
    ++answers;
  });
  EXPECT_TRUE(refused);
  std::this_thread::sleep_for(kSettle);
  EXPECT_EQ(answers.load(), 2);
}

TEST(Registry, ATellInFlightWhenTheRegistryStopsIsStillCommittedAndAnswered) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "k");
  store.HoldNextCommit();
  std::promise<absl::Status> answer;
  registry->TellAsync(e.id(), {Fitness(asked.tasks(0).id(), 1)},
                      [&](absl::StatusOr<v1::TellResponse> r) { answer.set_value(r.status()); });
  store.WaitUntilHolding();
  registry->Shutdown();  // as the server does before it stops gRPC
  auto stopped = std::async(std::launch::async, [&] { registry.reset(); });
  std::this_thread::sleep_for(kSettle);
  store.Release();
  EXPECT_TRUE(answer.get_future().get().ok());
  ASSERT_EQ(stopped.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  const auto stored = store.inner().LoadTells(e.id(), 0);
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->size(), 1u);
}

TEST(Registry, AWatcherSurvivesTheReloadAfterAFailedCommit) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "k");
  std::atomic<bool> stop{false};
  std::atomic<int> messages{0};
  std::atomic<int> rows{0};
  absl::Status watched;
  std::thread watcher([&] {
    watched = registry->Watch(
        e.id(),
        [&](const v1::Progress& p) {
          ++messages;
          if (p.has_row()) ++rows;
          return true;
        },
        [&] { return stop.load(); });
  });
  // The watcher's first message (the experiment as it stands) comes before any tell.
  for (int i = 0; i < 500 && messages.load() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(messages.load(), 1);
  store.FailCommitAfter(1);
  EXPECT_EQ(registry->Tell(e.id(), {Fitness(asked.tasks(0).id(), 1)}).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(rows.load(), 0);
  // After the reload the pairs are pending again: telling the whole generation ends it, and the
  // watcher, attached before the reload, must get its row.
  std::vector<v1::PairFitness> generation;
  for (const auto& task : asked.tasks()) generation.push_back(Fitness(task.id(), 1));
  auto told = registry->Tell(e.id(), generation);
  ASSERT_TRUE(told.ok()) << told.status();
  for (int i = 0; i < 1000 && rows.load() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  stop = true;
  watcher.join();
  EXPECT_GE(rows.load(), 1) << "the watcher got no row after the reload";
  EXPECT_EQ(watched.code(), absl::StatusCode::kCancelled) << watched;
}

TEST(Registry, ARunStartedWhileTheExperimentIsDeletedStartsNoDriver) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  store.HoldNextCommit();
  store.DeleteWaitsForCommit();
  auto run = std::async(std::launch::async, [&] { return registry->StartRun(e.id()); });
  store.WaitUntilHolding();
  auto deleted = std::async(std::launch::async, [&] { return registry->Delete(e.id()); });
  std::this_thread::sleep_for(kSettle);
  store.Release();
  EXPECT_TRUE(deleted.get().ok());
  EXPECT_EQ(run.get().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(registry->Get(e.id(), false).status().code(), absl::StatusCode::kNotFound);
  registry.reset();  // no driver left behind to outlive the registry
}

TEST(Registry, ACancelledExperimentHandsOutAndAcceptsNothing) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 2, "k");
  ASSERT_TRUE(registry->Cancel(e.id()).ok());
  const auto after = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 2, "k");
  EXPECT_EQ(after.tasks_size(), 0);
  EXPECT_EQ(after.state(), v1::CANCELLED);
  EXPECT_EQ(registry->Tell(e.id(), {Fitness(asked.tasks(0).id(), 1)}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// A back end that moves nothing anywhere: every distance NaN. Counts the pairs it was given.
class NanEvaluator : public eval::Evaluator {
 public:
  explicit NanEvaluator(std::atomic<int>* pairs) : pairs_(pairs) {}
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const std::vector<v1::EvaluationPair>& pairs) override {
    *pairs_ += static_cast<int>(pairs.size());
    std::vector<v1::Evaluation> out(pairs.size());
    for (auto& e : out) e.set_distance_cm(std::numeric_limits<double>::quiet_NaN());
    return out;
  }

 private:
  std::atomic<int>* pairs_;
};

// Starts the server-driven run of `id` and watches it until it ends; its last snapshot.
v1::Experiment RunToTheEnd(Registry& registry, const std::string& id) {
  EXPECT_TRUE(registry.StartRun(id).ok());
  v1::Experiment last;
  EXPECT_TRUE(registry.Watch(id, [&](const v1::Progress& p) { last = p.experiment(); return true; },
                             [] { return false; }).ok());
  return last;
}

TEST(Registry, AServerDrivenRunEvaluatesThroughTheInjectedBackEndAndFailsNonFiniteDistances) {
  FaultyStore store;
  std::atomic<int> evaluated{0};
  ServerOptions options = DefaultServerOptions();
  options.evaluators = [&](const model::Robot&, const v1::SimulationParams&,
                           const eval::EvaluatorOptions&) -> absl::StatusOr<std::unique_ptr<eval::Evaluator>> {
    return std::make_unique<NanEvaluator>(&evaluated);
  };
  auto registry = *Registry::Open(&store, options);
  const auto e = *registry->Create(SmallSpec());
  const v1::Experiment last = RunToTheEnd(*registry, e.id());
  EXPECT_EQ(last.state(), v1::COMPLETED);
  EXPECT_EQ(evaluated.load(), last.evaluations());
  EXPECT_GT(evaluated.load(), 0);
  // Every pair failed (as Coevolution::Run marks them): no best, every row all failed, no NaN.
  EXPECT_FALSE(registry->GetBest(e.id())->has_best());
  const auto full = *registry->Get(e.id(), true);
  ASSERT_FALSE(full.history().empty());
  for (const auto& row : full.history()) {
    EXPECT_EQ(row.failed(), row.individuals());
    EXPECT_TRUE(std::isfinite(row.best()) && std::isfinite(row.mean()));
  }
  // The stateless Evaluate goes through the same back end.
  v1::EvaluateRequest request;
  request.set_robot("worm5");
  request.add_pairs();
  const int before = evaluated.load();
  ASSERT_TRUE(registry->Evaluate(request).ok());
  EXPECT_EQ(evaluated.load(), before + 1);
}

TEST(Registry, AnEvaluatorFactoryThatThrowsFailsTheRunWithItsMessageNotTheServer) {
  FaultyStore store;
  ServerOptions options = DefaultServerOptions();
  options.evaluators = [](const model::Robot&, const v1::SimulationParams&,
                          const eval::EvaluatorOptions&) -> absl::StatusOr<std::unique_ptr<eval::Evaluator>> {
    throw std::runtime_error("no cluster today");
  };
  auto registry = *Registry::Open(&store, options);
  const auto e = *registry->Create(SmallSpec());
  const v1::Experiment last = RunToTheEnd(*registry, e.id());
  EXPECT_EQ(last.state(), v1::FAILED);
  EXPECT_EQ(last.status_message(), "the evaluator factory threw: no cluster today");
  v1::EvaluateRequest request;
  request.add_pairs();
  EXPECT_EQ(registry->Evaluate(request).status().code(), absl::StatusCode::kInternal);
}

TEST(Registry, RefusesToOpenWithoutAnEvaluatorFactory) {
  FaultyStore store;
  ServerOptions options;  // the service links no back end, so it has no default one either
  EXPECT_EQ(Registry::Open(&store, options).status().message(), "evaluators: no evaluator factory given");
}

}  // namespace
TEST(Registry, ATellForAPairNeverHandedOutIsRefusedEvenWithTheIdsOfTheSameSpec) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto a = *registry->Create(SmallSpec());
  const auto b = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(a.id(), v1::POPULATION_UNSPECIFIED, 2, "k");
  ASSERT_EQ(asked.tasks_size(), 2);
  // b has the same pairs with the same ids, pending, but nobody was given them.
  (void)*registry->Ask(b.id(), v1::POPULATION_UNSPECIFIED, 1, "other");
  const auto refused = registry->Tell(b.id(), {Fitness(asked.tasks(1).id(), 1)});
  ASSERT_EQ(refused.status().code(), absl::StatusCode::kNotFound) << refused.status();
  EXPECT_NE(refused.status().message().find("results[0].id"), std::string::npos) << refused.status();
  EXPECT_NE(refused.status().message().find("never handed out"), std::string::npos) << refused.status();
  EXPECT_TRUE(registry->Tell(a.id(), {Fitness(asked.tasks(1).id(), 1)}).ok());
}

// Tells of generations that ended are kept compactly (8 bytes each), not in the hash of the open
// generation: a duplicate is still acknowledged, another value still refused, before and after a
// restart, and an id never handed out is still unknown.
TEST(Registry, ATellOfAGenerationThatEndedIsStillIdempotentAndItsValueStillChecked) {
  FaultyStore store;
  std::string id;
  std::vector<v1::PairFitness> generation0;
  auto tell_generation = [](Registry& registry, const std::string& e, std::vector<v1::PairFitness>* told) {
    const auto asked = *registry.Ask(e, v1::POPULATION_UNSPECIFIED, 100, "k");
    std::vector<v1::PairFitness> results;
    for (const auto& t : asked.tasks()) {
      results.push_back(Fitness(t.id(), 0.5 * static_cast<double>(t.id() % 7)));
      if (t.id() % 5 == 0) {  // some told failed
        results.back().set_failed(true);
        results.back().set_distance_cm(0);
      }
    }
    ASSERT_TRUE(registry.Tell(e, results).ok());
    if (told != nullptr) *told = results;
  };
  auto check_old = [&](Registry& registry) {
    const auto again = registry.Tell(id, generation0);
    ASSERT_TRUE(again.ok()) << again.status();
    EXPECT_EQ(again->accepted(), 0u);
    EXPECT_EQ(again->duplicates(), generation0.size());
    v1::PairFitness changed = generation0.front();
    changed.set_distance_cm(changed.distance_cm() + 1);
    changed.set_failed(false);
    const auto refused = registry.Tell(id, {changed});
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition) << refused.status();
    EXPECT_NE(refused.status().message().find("was already told"), std::string::npos) << refused.status();
    v1::PairFitness failed_one;
    for (const auto& r : generation0) {
      if (r.failed()) failed_one = r;
    }
    ASSERT_NE(failed_one.id(), 0u);
    failed_one.set_failed(false);
    failed_one.set_distance_cm(1);
    EXPECT_EQ(registry.Tell(id, {failed_one}).status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_EQ(registry.Tell(id, {Fitness(100000, 1)}).status().code(), absl::StatusCode::kNotFound);
  };
  {
    auto registry = *Registry::Open(&store, DefaultServerOptions());
    id = registry->Create(SmallSpec(5, 4))->id();
    tell_generation(*registry, id, &generation0);
    tell_generation(*registry, id, nullptr);
    tell_generation(*registry, id, nullptr);
    ASSERT_EQ(registry->Get(id, false)->generation(), 3u);
    check_old(*registry);
  }
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  check_old(*registry);
}

TEST(Registry, AfterARestartAPairAskedBeforeItIsToldWithoutAskingAgain) {
  FaultyStore store;
  std::string running, created;
  std::vector<std::uint64_t> ids;
  {
    auto registry = *Registry::Open(&store, DefaultServerOptions());
    running = registry->Create(SmallSpec())->id();
    created = registry->Create(SmallSpec())->id();
    const auto asked = *registry->Ask(running, v1::POPULATION_UNSPECIFIED, 3, "k");
    for (const auto& t : asked.tasks()) ids.push_back(t.id());
  }
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto told = registry->Tell(running, {Fitness(ids[0], 1), Fitness(ids[2], 2)});
  ASSERT_TRUE(told.ok()) << told.status();
  EXPECT_EQ(told->accepted(), 2u);
  // An experiment that was never asked handed nothing out, before the restart or since.
  EXPECT_EQ(registry->Tell(created, {Fitness(ids[0], 1)}).status().code(), absl::StatusCode::kNotFound);
}

TEST(Registry, AnAskLeasesOnlyThePairsItsReplyHolds) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, DefaultServerOptions());
  const auto e = *registry->Create(SmallSpec());
  const auto one = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 1, "probe");
  ASSERT_EQ(one.tasks_size(), 1);
  const std::size_t budget = 2 * one.tasks(0).ByteSizeLong() + 40;
  // Room for a pair or two of the seven left: what is sent fits, and only that is leased.
  const auto small = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "small", budget);
  EXPECT_GE(small.tasks_size(), 1);
  EXPECT_LE(small.tasks_size(), 3);
  EXPECT_LE(small.ByteSizeLong(), budget);
  const auto rest = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "rest");
  EXPECT_EQ(rest.tasks_size(), 8 - 1 - small.tasks_size());  // a generation of 4 + 4 pairs
  for (const auto& t : rest.tasks()) {
    for (const auto& s : small.tasks()) EXPECT_NE(t.id(), s.id());
  }
  const auto none = registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 1, "probe", 10);
  ASSERT_EQ(none.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(none.status().message().find("max_reply_bytes"), std::string::npos) << none.status();
}

TEST(Registry, ACreateBeyondTheServersMemoryBudgetIsRefusedNamingTheFlagAndADeleteMakesRoom) {
  FaultyStore store;
  ServerOptions options = DefaultServerOptions();
  const std::uint64_t one = EstimateExperimentCost(ResolveSpec(SmallSpec())).bytes;
  options.max_memory_bytes = 2 * one + one / 2;  // two fit, a third does not
  auto registry = *Registry::Open(&store, options);
  const auto a = *registry->Create(SmallSpec());
  ASSERT_TRUE(registry->Create(SmallSpec()).ok());
  ASSERT_TRUE(registry->Cancel(a.id()).ok());  // an ended experiment is still held
  const auto refused = registry->Create(SmallSpec());
  ASSERT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted) << refused.status();
  EXPECT_NE(refused.status().message().find("--max-memory-mb"), std::string::npos) << refused.status();
  EXPECT_NE(refused.status().message().find("controller_ga.population_size 4"), std::string::npos) << refused.status();
  ASSERT_TRUE(registry->Delete(a.id()).ok());
  EXPECT_TRUE(registry->Create(SmallSpec()).ok());
}

TEST(Registry, ACreateWhoseRecordWouldTakeTheStorePastItsBoundIsRefused) {
  FaultyStore store;
  ServerOptions options = DefaultServerOptions();
  const std::uint64_t record = EstimateExperimentCost(ResolveSpec(SmallSpec())).stored_bytes;
  const std::uint64_t empty = *store.SizeBytes();
  options.max_store_bytes = empty + record + record / 2;  // room for one record to come, not two
  auto registry = *Registry::Open(&store, options);
  const auto a = *registry->Create(SmallSpec());
  const auto refused = registry->Create(SmallSpec());
  ASSERT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted) << refused.status();
  EXPECT_NE(refused.status().message().find("--max-db-mb"), std::string::npos) << refused.status();
  // Once the first has ended, it adds nothing more: the bound counts what the store holds.
  ASSERT_TRUE(registry->Cancel(a.id()).ok());
  EXPECT_TRUE(registry->Create(SmallSpec()).ok());
}

TEST(Registry, LeasesRunOutByTheRegistrysClockForClientsAndForItsOwnRun) {
  ManualClock clock;  // simulated time: nothing here sleeps for a lease
  FaultyStore store;
  ServerOptions options = DefaultServerOptions();
  options.lease_s = 30;
  options.clock = &clock;
  auto registry = *Registry::Open(&store, options);
  const auto e = *registry->Create(SmallSpec());
  const auto held = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "a");
  ASSERT_EQ(held.tasks_size(), 8);  // the first generation: 4 + 4 pairs
  clock.Advance(std::chrono::seconds(29));
  EXPECT_EQ(registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "b")->tasks_size(), 0);
  clock.Advance(std::chrono::seconds(2));
  const auto freed = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "b");
  ASSERT_EQ(freed.tasks_size(), 8);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(freed.tasks(i).id(), held.tasks(i).id());

  // The server's own run waits for b's leases and takes the pairs once the clock says they ran out.
  ASSERT_TRUE(registry->StartRun(e.id()).ok());
  std::this_thread::sleep_for(kSettle);  // the driver is at its wait
  EXPECT_EQ(registry->Get(e.id(), false)->evaluations(), 0u) << "b's pairs are b's for 30 s of the clock";
  clock.Advance(std::chrono::seconds(31));
  v1::ExperimentState state = v1::RUNNING;
  for (int i = 0; i < 600 && state != v1::COMPLETED; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    state = registry->Get(e.id(), false)->state();
  }
  EXPECT_EQ(state, v1::COMPLETED);
  EXPECT_EQ(registry->Get(e.id(), false)->evaluations(), 24u);
}

// Open with `options` must be INVALID_ARGUMENT, naming `field`.
void ExpectOpenRefused(const ServerOptions& options, const std::string& field) {
  FaultyStore store;
  const auto opened = Registry::Open(&store, options);
  ASSERT_EQ(opened.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(opened.status().message().find(field), std::string::npos) << opened.status();
}

TEST(Registry, RefusesToOpenWithoutAClock) {
  ServerOptions options = DefaultServerOptions();
  options.clock = nullptr;
  ExpectOpenRefused(options, "clock");
}

TEST(Registry, RefusesToOpenWithoutAThreadSource) {
  ServerOptions options = DefaultServerOptions();
  options.thread_source = nullptr;
  ExpectOpenRefused(options, "thread_source");
}

}  // namespace coevo::api
