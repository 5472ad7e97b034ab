// Where the service reads the time that decides what it does: when a lease runs out. Injected as
// LevelDB injects its Env: a server reads the process's steady clock (SteadyClock()), a test or an
// embedding system a ManualClock it moves on itself, so that a lease runs out when the test says
// and not after a sleep. Time that only paces (a Watch batch, a retry after a failed commit) and
// metadata (an experiment's creation time) are not read through it: no result depends on them.
#pragma once

#include <atomic>
#include <chrono>

namespace coevo::api {

class Clock {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;
  using Duration = std::chrono::steady_clock::duration;
  virtual ~Clock() = default;
  virtual TimePoint Now() const = 0;  // never goes back; safe from any thread
};

// The process's steady clock; lives as long as the process.
const Clock* SteadyClock();

// A clock that stands still until Advance moves it (from any thread); it starts at the epoch of
// the steady clock's time points.
class ManualClock final : public Clock {
 public:
  TimePoint Now() const override { return TimePoint(Duration(ticks_.load(std::memory_order_acquire))); }
  void Advance(Duration by) { ticks_.fetch_add(by.count(), std::memory_order_acq_rel); }

 private:
  std::atomic<Duration::rep> ticks_{0};
};

}  // namespace coevo::api
