// Must be refused by the thread-safety check (tests/api/CMakeLists.txt, api_thread_safety_catches):
// the same clang command that reads api/'s sources, shown to fail on a member read without its
// lock, so that a check that silently stopped checking (annotations compiled out, a flag lost)
// fails the suite instead of passing it. Never compiled into anything.
#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace coevo::api {

class Counter {
 public:
  void Increment() { ++count_; }  // without mu_

 private:
  absl::Mutex mu_;
  int count_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace coevo::api
