// What the sanitizer builds must catch, one defect per mode: run by ctest in a sanitizer build
// (tests/sanitizers/CMakeLists.txt), each passes only if the sanitizer reports it, so that a
// build whose sanitizers stopped working fails its suite. "one_lock" is the control: the same
// counter behind one absl::Mutex must give no report under TSan (tsan_absl_sync.cc at work).
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include "absl/synchronization/mutex.h"

namespace {

// Allocations nothing points to once it returns.
__attribute__((noinline)) void Leak() {
  for (int i = 0; i < 8; ++i) {
    volatile int* p = new int[16];
    p[0] = i;
  }
}

int Counter(absl::Mutex* a, absl::Mutex* b) {
  int counter = 0;
  auto add = [&counter](absl::Mutex* mu) {
    for (int i = 0; i < 1000; ++i) {
      absl::MutexLock lock(mu);
      ++counter;
    }
  };
  std::thread t1(add, a), t2(add, b);
  t1.join();
  t2.join();
  return counter;
}

}  // namespace

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "";
  if (std::strcmp(mode, "heap_overflow") == 0) {  // ASan
    auto a = std::make_unique<int[]>(4);
    volatile int i = 4;
    return a[i];
  }
  if (std::strcmp(mode, "leak") == 0) {  // LSan
    Leak();
    return 0;
  }
  if (std::strcmp(mode, "signed_overflow") == 0) {  // UBSan
    volatile int big = 2147483647;
    return big + 1 > 0 ? 0 : 1;
  }
  if (std::strcmp(mode, "two_locks") == 0) {  // TSan: a counter behind two different mutexes
    absl::Mutex a, b;
    std::printf("%d\n", Counter(&a, &b));
    return 0;
  }
  if (std::strcmp(mode, "one_lock") == 0) {  // TSan's control: behind one mutex, no report
    absl::Mutex a;
    std::printf("%d\n", Counter(&a, &a));
    return 0;
  }
  std::fprintf(stderr, "usage: sanitizer_canary heap_overflow|leak|signed_overflow|two_locks|one_lock\n");
  return 2;
}
