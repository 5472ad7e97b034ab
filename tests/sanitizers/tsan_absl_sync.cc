// ThreadSanitizer and Debian's abseil: the order that absl::Mutex and absl::CondVar give, told to
// TSan.
//
// Every lock of api/ is an absl::Mutex (docs/ARCHITECTURE.md, "Locks"), and gRPC locks its own
// state with them too. Debian's libabsl_synchronization is not built with -fsanitize=thread, so
// its Mutex (atomics and futexes inside the library) tells TSan nothing: TSan would see no lock at
// all, and report every member guarded by one as a race. This file, linked into every test
// program of a TSan build (COEVO_SANITIZE=thread, tests/CMakeLists.txt), takes the place of the
// library's Mutex::Lock, TryLock and Unlock and CondVar's waits (the program's definitions come
// first in the dynamic lookup, for gRPC's calls as for ours), calls the library's own, found with
// dlsym(RTLD_NEXT), and tells TSan what a lock means for the order of memory accesses: an unlock
// (or a wait, which unlocks) releases, the lock that follows it acquires (__tsan_release,
// __tsan_acquire on the mutex's address). The lock itself is still the library's.
//
// Release and acquire rather than TSan's mutex annotations (__tsan_mutex_pre_lock, ...): those
// also read the mutex's memory, and gRPC hands its objects, mutexes inside, from thread to thread
// through its own atomics, which TSan cannot see either, so each such read would be reported as a
// race with the object's allocation. What TSan loses is what it knows of locks beyond the order
// they give (which locks a thread holds, lock-order inversions); races it finds the same.
//
// Inside the library, a CondVar wait releases and takes the mutex through internal functions
// (UnlockSlow), and the library's other functions that lock or unlock (ReleasableMutexLock,
// Barrier, BlockingCounter) call Mutex::Lock and Unlock, which come here: each lock and unlock is
// told once. Mutex::Await, LockWhen, the reader locks and Notification's waits are not covered:
// neither coevo nor gRPC calls them.
#include <dlfcn.h>
#include <sanitizer/tsan_interface.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "absl/base/options.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace {

#define COEVO_STRINGIFY_(x) #x
#define COEVO_STRINGIFY(x) COEVO_STRINGIFY_(x)

// The library's definition of absl::<inline namespace>::`suffix` (an Itanium-mangled tail such as
// "5Mutex4LockEv"), looked up once.
template <typename F>
F Real(std::atomic<F>& slot, const char* suffix) {
  F f = slot.load(std::memory_order_acquire);
  if (f != nullptr) return f;
  const char* ns = COEVO_STRINGIFY(ABSL_OPTION_INLINE_NAMESPACE_NAME);
  const std::string name = "_ZN4absl" + std::to_string(std::strlen(ns)) + ns + suffix;
  f = reinterpret_cast<F>(dlsym(RTLD_NEXT, name.c_str()));
  if (f == nullptr) {
    std::fprintf(stderr, "tsan_absl_sync: %s not found in the abseil library\n", name.c_str());
    std::abort();
  }
  slot.store(f, std::memory_order_release);
  return f;
}

using MutexFn = void (*)(absl::Mutex*);
using TryLockFn = bool (*)(absl::Mutex*);
using WaitFn = void (*)(absl::CondVar*, absl::Mutex*);
using WaitDeadlineFn = bool (*)(absl::CondVar*, absl::Mutex*, absl::Time);

std::atomic<MutexFn> real_lock, real_unlock;
std::atomic<TryLockFn> real_try_lock;
std::atomic<WaitFn> real_wait;
std::atomic<WaitDeadlineFn> real_wait_deadline;

}  // namespace

namespace absl {
ABSL_NAMESPACE_BEGIN

void Mutex::Lock() {
  Real(real_lock, "5Mutex4LockEv")(this);
  __tsan_acquire(this);
}

bool Mutex::TryLock() {
  const bool locked = Real(real_try_lock, "5Mutex7TryLockEv")(this);
  if (locked) __tsan_acquire(this);
  return locked;
}

void Mutex::Unlock() {
  __tsan_release(this);
  Real(real_unlock, "5Mutex6UnlockEv")(this);
}

void CondVar::Wait(Mutex* mu) {
  __tsan_release(mu);
  Real(real_wait, "7CondVar4WaitEPNS0_5MutexE")(this, mu);
  __tsan_acquire(mu);
}

// The library's WaitWithTimeout is its WaitWithDeadline from now, called through the dynamic
// lookup (so here): the same, told once.
bool CondVar::WaitWithTimeout(Mutex* mu, Duration timeout) { return WaitWithDeadline(mu, Now() + timeout); }

bool CondVar::WaitWithDeadline(Mutex* mu, Time deadline) {
  __tsan_release(mu);
  const bool timed_out = Real(real_wait_deadline, "7CondVar16WaitWithDeadlineEPNS0_5MutexENS0_4TimeE")(this, mu, deadline);
  __tsan_acquire(mu);
  return timed_out;
}

ABSL_NAMESPACE_END
}  // namespace absl
