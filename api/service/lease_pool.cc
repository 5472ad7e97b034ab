#include "api/service/lease_pool.h"

#include <algorithm>

namespace coevo::api {

void LeasePool::Add(opt::PairCandidate candidate, bool handed_out) {
  const std::uint64_t id = candidate.id;
  if (entries_.count(id)) return;
  entries_.emplace(id, Entry{std::move(candidate), "", {}, handed_out});
  free_.insert(id);
}

void LeasePool::Remove(std::uint64_t id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  if (it->second.client.empty()) {
    free_.erase(id);
  } else {
    Release(it->second.client, id);
  }
  entries_.erase(it);
}

void LeasePool::Clear() {
  entries_.clear();
  free_.clear();
  held_.clear();
  deadlines_ = {};
}

bool LeasePool::ReclaimExpired(Clock::time_point now) {
  while (!deadlines_.empty() && deadlines_.top().first <= now) {
    const auto [expiry, id] = deadlines_.top();
    deadlines_.pop();
    auto it = entries_.find(id);
    // Skip deadlines that a renewal or a tell made stale.
    if (it == entries_.end() || it->second.client.empty() || it->second.expiry != expiry) continue;
    Release(it->second.client, id);
    it->second.client.clear();
    free_.insert(id);
  }
  return !free_.empty();
}

void LeasePool::Release(const std::string& client, std::uint64_t id) {
  auto it = held_.find(client);
  if (it == held_.end()) return;
  it->second.erase(id);
  if (it->second.empty()) held_.erase(it);  // one-off keys do not pile up
}

void LeasePool::Take(std::uint64_t id, Entry& entry, const std::string& client, Clock::time_point expiry) {
  if (entry.client.empty()) {
    free_.erase(id);
  } else if (entry.client != client) {
    Release(entry.client, id);
  }
  entry.client = client;
  entry.expiry = expiry;
  entry.handed_out = true;
  held_[client].insert(id);
  deadlines_.push({expiry, id});
}

std::vector<opt::PairCandidate> LeasePool::Lease(const std::string& client, int count, Clock::time_point now,
                                                 Clock::duration lease, const Filter& filter, const Filter& fits) {
  ReclaimExpired(now);
  std::vector<std::uint64_t> picked;
  bool full = false;
  // Picks `id` if it passes the filter; false once no more may be picked.
  auto pick = [&](std::uint64_t id) {
    if (static_cast<int>(picked.size()) >= count) return false;
    const auto& candidate = entries_.at(id).candidate;
    if (!filter(candidate)) return true;
    if (fits && !fits(candidate)) {
      full = true;
      return false;
    }
    picked.push_back(id);
    return true;
  };
  if (auto own = held_.find(client); own != held_.end()) {
    for (std::uint64_t id : own->second) {
      if (!pick(id)) break;
    }
  }
  if (!full) {
    for (std::uint64_t id : free_) {
      if (!pick(id)) break;
    }
  }
  std::vector<opt::PairCandidate> out;
  for (std::uint64_t id : picked) {
    Entry& entry = entries_.at(id);
    Take(id, entry, client, now + lease);
    out.push_back(entry.candidate);
  }
  return out;
}

std::vector<std::pair<std::string, std::size_t>> LeasePool::Holders() const {
  std::vector<std::pair<std::string, std::size_t>> out;
  for (const auto& [client, ids] : held_) {
    if (!ids.empty()) out.emplace_back(client, ids.size());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace coevo::api
