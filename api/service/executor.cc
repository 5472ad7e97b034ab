#include "api/service/executor.h"

#include <algorithm>

namespace coevo::api {

Executor::Executor(int workers, const ThreadSource* threads) {
  for (int i = 0; i < std::max(1, workers); ++i) threads_.push_back(threads->Start("coevo-engine", [this] { Work(); }));
}

Executor::~Executor() {
  {
    absl::MutexLock lock(&mutex_);
    stopping_ = true;
  }
  ready_.SignalAll();
  for (auto& t : threads_) t->Join();
}

void Executor::Work() {
  for (;;) {
    std::function<void()> job;
    {
      absl::MutexLock lock(&mutex_);
      while (!stopping_ && jobs_.empty()) ready_.Wait(&mutex_);
      if (jobs_.empty()) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();
  }
}

}  // namespace coevo::api
