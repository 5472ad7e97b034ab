// A small pool of engine threads: simulations requested over gRPC run here, never on gRPC's own
// threads (route_guide: "we cannot delay the reaction, so start it in a thread").
#pragma once

#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "api/service/threads.h"

namespace coevo::api {

class Executor {
 public:
  // `workers` threads of `threads` (api/service/threads.h), at least one.
  explicit Executor(int workers, const ThreadSource* threads = StdThreads());
  ~Executor();  // finishes the queued jobs, then joins
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  template <typename F>
  auto Submit(F f) -> std::future<decltype(f())> {
    auto task = std::make_shared<std::packaged_task<decltype(f())()>>(std::move(f));
    auto future = task->get_future();
    {
      absl::MutexLock lock(&mutex_);
      jobs_.emplace_back([task] { (*task)(); });
    }
    ready_.Signal();
    return future;
  }

 private:
  void Work() ABSL_LOCKS_EXCLUDED(mutex_);
  absl::Mutex mutex_;
  absl::CondVar ready_;
  std::deque<std::function<void()>> jobs_ ABSL_GUARDED_BY(mutex_);
  bool stopping_ ABSL_GUARDED_BY(mutex_) = false;
  std::vector<std::unique_ptr<ThreadSource::Thread>> threads_;
};

}  // namespace coevo::api
