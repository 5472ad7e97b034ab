// The registry under store failures and races: a store whose commits can be held or made to fail
// (as LevelDB's SpecialEnv injects faults), driving the group commit and the reload after a
// failed commit.
#include "api/registry.h"

#include <atomic>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "api/sqlite_store.h"

namespace coevo::api {
namespace {

constexpr auto kSettle = std::chrono::milliseconds(200);  // lets another thread reach its wait

// An in-memory SQLite store whose next commit can be held until released, and whose n-th commit
// can fail; Delete can be made to wait for a commit to finish.
class FaultyStore : public ExperimentStore {
 public:
  FaultyStore() : inner_(*SqliteStore::Open(":memory:")) {}
  absl::Status Create(StoredExperiment* e) override { return inner_->Create(e); }
  absl::StatusOr<std::vector<StoredExperiment>> LoadAll() override { return inner_->LoadAll(); }
  absl::StatusOr<std::vector<StoredTell>> LoadTells(const std::string& id, std::int64_t after) override {
    return inner_->LoadTells(id, after);
  }
  absl::Status Commit(const std::string& id, const std::vector<StoredTell>& tells,
                      const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                      const std::string& message, bool server_driven) override {
    const int n = ++commits_;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (hold_next_) {
        hold_next_ = false;
        holding_ = true;
        cv_.notify_all();
        cv_.wait(lock, [&] { return released_; });
      }
    }
    if (n == fail_commit_.load()) return absl::UnavailableError("injected commit failure");
    auto s = inner_->Commit(id, tells, checkpoint, state, message, server_driven);
    std::lock_guard<std::mutex> lock(mu_);
    committed_ = true;
    cv_.notify_all();
    return s;
  }
  absl::Status Delete(const std::string& id) override {
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (delete_waits_for_commit_) cv_.wait(lock, [&] { return committed_; });
    }
    return inner_->Delete(id);
  }

  void HoldNextCommit() {
    std::lock_guard<std::mutex> lock(mu_);
    hold_next_ = true;
    released_ = false;
    committed_ = false;
  }
  void WaitUntilHolding() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return holding_; });
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
    cv_.notify_all();
  }
  void FailCommitAfter(int from_now) { fail_commit_ = commits_.load() + from_now; }
  void DeleteWaitsForCommit() {
    std::lock_guard<std::mutex> lock(mu_);
    delete_waits_for_commit_ = true;
  }
  SqliteStore& inner() { return *inner_; }

 private:
  std::unique_ptr<SqliteStore> inner_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool hold_next_ = false, holding_ = false, released_ = false, committed_ = false;
  bool delete_waits_for_commit_ = false;
  std::atomic<int> commits_{0};
  std::atomic<int> fail_commit_{-1};
};

v1::ExperimentSpec SmallSpec() {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(3);
  spec.mutable_configuration_ga()->set_population_size(4);
  spec.mutable_controller_ga()->set_population_size(4);
  spec.mutable_physics()->set_control_steps(8);
  return spec;
}

v1::PairFitness Fitness(std::uint64_t id, double distance) {
  v1::PairFitness r;
  r.set_id(id);
  r.set_distance_cm(distance);
  return r;
}

TEST(Registry, ADuplicateOfATellLostToAFailedCommitIsNeverAcknowledged) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, {});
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
  auto registry = *Registry::Open(&store, {});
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
  auto registry = *Registry::Open(&store, {});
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
  auto registry = *Registry::Open(&store, {});
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 100, "k");
  std::atomic<bool> stop{false};
  std::atomic<int> messages{0};
  std::thread watcher([&] {
    (void)registry->Watch(e.id(), [&](const v1::Progress&) { return ++messages > 0; }, [&] { return stop.load(); });
  });
  std::this_thread::sleep_for(kSettle);
  store.FailCommitAfter(1);
  EXPECT_EQ(registry->Tell(e.id(), {Fitness(asked.tasks(0).id(), 1)}).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(registry->Tell(e.id(), {Fitness(asked.tasks(0).id(), 1)}).ok());  // pending again after the reload
  std::this_thread::sleep_for(kSettle);
  stop = true;
  watcher.join();
  EXPECT_GE(messages.load(), 1);
}

TEST(Registry, ARunStartedWhileTheExperimentIsDeletedStartsNoDriver) {
  FaultyStore store;
  auto registry = *Registry::Open(&store, {});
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
  auto registry = *Registry::Open(&store, {});
  const auto e = *registry->Create(SmallSpec());
  const auto asked = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 2, "k");
  ASSERT_TRUE(registry->Cancel(e.id()).ok());
  const auto after = *registry->Ask(e.id(), v1::POPULATION_UNSPECIFIED, 2, "k");
  EXPECT_EQ(after.tasks_size(), 0);
  EXPECT_EQ(after.state(), v1::CANCELLED);
  EXPECT_EQ(registry->Tell(e.id(), {Fitness(asked.tasks(0).id(), 1)}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace coevo::api
