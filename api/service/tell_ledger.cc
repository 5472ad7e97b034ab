#include "api/service/tell_ledger.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace coevo::api {
namespace {

// A settled slot whose pair was never told (-infinity: a told distance is finite or NaN).
constexpr double kNeverTold = -std::numeric_limits<double>::infinity();

}  // namespace

std::optional<TellLedger::Told> TellLedger::Find(std::uint64_t id) const {
  if (const auto it = recent_.find(id); it != recent_.end()) return it->second;
  if (id == 0 || id >= floor_ || id > settled_.size()) return std::nullopt;
  const double distance = settled_[id - 1];
  if (distance == kNeverTold) return std::nullopt;
  const bool failed = std::isnan(distance);
  return Told{failed ? 0.0 : distance, failed, settled_ticket_};
}

void TellLedger::Settle(std::uint64_t floor) {
  if (floor <= floor_) return;
  settled_.resize(floor - 1, kNeverTold);
  for (auto it = recent_.begin(); it != recent_.end();) {
    if (it->first >= floor) {
      ++it;
      continue;
    }
    settled_[it->first - 1] = it->second.failed ? std::numeric_limits<double>::quiet_NaN() : it->second.distance_cm;
    settled_ticket_ = std::max(settled_ticket_, it->second.ticket);
    it = recent_.erase(it);
  }
  floor_ = floor;
  recent_.rehash(0);  // the buckets of one generation, not of every tell so far
}

void TellLedger::Clear() {
  recent_.clear();
  settled_.clear();
  settled_.shrink_to_fit();
  floor_ = 1;
  settled_ticket_ = 0;
}

}  // namespace coevo::api
