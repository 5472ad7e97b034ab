#include "api/service/clock.h"

namespace coevo::api {
namespace {

class Steady final : public Clock {
 public:
  TimePoint Now() const override { return std::chrono::steady_clock::now(); }
};

}  // namespace

const Clock* SteadyClock() {
  static const Steady clock;
  return &clock;
}

}  // namespace coevo::api
