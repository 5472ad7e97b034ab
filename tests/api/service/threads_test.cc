// Where the service's threads come from (api/service/threads.h): the default source runs and names
// them, and a registry starts every thread it uses from the source it was given and joins each.
#include "api/service/threads.h"

#include <pthread.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "absl/synchronization/mutex.h"
#include "api/service/faulty_store.h"
#include "api/service/registry.h"
#include "api/service/server.h"  // DefaultServerOptions(): the registry with the default back end
#include "api/small_spec.h"

namespace coevo::api {
namespace {

TEST(ThreadSource, StdThreadsRunsTheBodyOnANamedThreadAndJoinReturnsOnceItHasReturned) {
  std::atomic<bool> ran{false};
  std::string name;
  auto thread = StdThreads()->Start("coevo-a-name-longer-than-15", [&] {
    char buffer[32] = {};
    pthread_getname_np(pthread_self(), buffer, sizeof buffer);
    name = buffer;
    ran = true;
  });
  thread->Join();
  EXPECT_TRUE(ran.load());
  EXPECT_EQ(name, "coevo-a-name-lo");  // the first 15 characters, all Linux keeps
}

TEST(ThreadSource, AThreadDestroyedUnjoinedIsJoined) {
  std::atomic<bool> ran{false};
  StdThreads()->Start("coevo-test", [&] { ran = true; }).reset();
  EXPECT_TRUE(ran.load());
}

// StdThreads(), counting what it starts (by name) and what is joined.
class CountingThreads final : public ThreadSource {
 public:
  std::unique_ptr<Thread> Start(const std::string& name, std::function<void()> body) const override {
    {
      absl::MutexLock lock(&mu_);
      ++started_[name];
    }
    return std::make_unique<Counted>(StdThreads()->Start(name, std::move(body)), this);
  }
  int started(const std::string& name) const {
    absl::MutexLock lock(&mu_);
    const auto it = started_.find(name);
    return it == started_.end() ? 0 : it->second;
  }
  int started() const {
    absl::MutexLock lock(&mu_);
    int all = 0;
    for (const auto& [name, count] : started_) all += count;
    return all;
  }
  int joined() const { return joined_.load(); }

 private:
  class Counted final : public Thread {
   public:
    Counted(std::unique_ptr<Thread> inner, const CountingThreads* source) : inner_(std::move(inner)), source_(source) {}
    ~Counted() override { Join(); }
    void Join() override {
      if (inner_ == nullptr) return;
      inner_->Join();
      inner_.reset();
      ++source_->joined_;
    }

   private:
    std::unique_ptr<Thread> inner_;
    const CountingThreads* source_;
  };
  mutable absl::Mutex mu_;
  mutable std::map<std::string, int> started_ ABSL_GUARDED_BY(mu_);
  mutable std::atomic<int> joined_{0};
};

TEST(Registry, StartsEveryThreadFromItsThreadSourceAndJoinsEachWhenItCloses) {
  FaultyStore store;
  CountingThreads threads;
  ServerOptions options = DefaultServerOptions();
  options.thread_source = &threads;
  options.engine_workers = 3;
  auto registry = *Registry::Open(&store, options);
  EXPECT_EQ(threads.started("coevo-commit"), 1);
  EXPECT_EQ(threads.started("coevo-engine"), 3);
  EXPECT_EQ(threads.started("coevo-driver"), 0);

  const auto e = *registry->Create(SmallSpec());
  ASSERT_TRUE(registry->StartRun(e.id()).ok());
  v1::Experiment last;
  ASSERT_TRUE(registry->Watch(e.id(), [&](const v1::Progress& p) { last = p.experiment(); return true; },
                              [] { return false; }).ok());
  EXPECT_EQ(last.state(), v1::COMPLETED);
  EXPECT_EQ(threads.started("coevo-driver"), 1);
  EXPECT_EQ(threads.started(), 5);

  registry.reset();
  EXPECT_EQ(threads.joined(), 5);  // nothing of the registry's outlives it
}

TEST(Registry, ARunStartedOnADeletedExperimentStartsNoDriverThread) {
  FaultyStore store;
  CountingThreads threads;
  ServerOptions options = DefaultServerOptions();
  options.thread_source = &threads;
  auto registry = *Registry::Open(&store, options);
  const auto e = *registry->Create(SmallSpec());
  ASSERT_TRUE(registry->Delete(e.id()).ok());
  EXPECT_EQ(registry->StartRun(e.id()).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(threads.started("coevo-driver"), 0);
}

}  // namespace
}  // namespace coevo::api
