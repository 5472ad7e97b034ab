// The pairs of an experiment that were asked from the co-evolution and not yet told, each free or
// leased to a client until a deadline. A lease that runs out makes the pair free again, with the
// same id and genome. Every operation costs O(log n) per pair touched, so that Ask stays cheap
// with thousands of pending pairs.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "optimizers/coevolution.h"

namespace coevo::api {

class LeasePool {
 public:
  using Clock = std::chrono::steady_clock;
  using Filter = std::function<bool(const opt::PairCandidate&)>;

  void Add(opt::PairCandidate candidate);
  bool Contains(std::uint64_t id) const { return entries_.count(id) != 0; }
  void Remove(std::uint64_t id);
  void Clear();
  std::size_t size() const { return entries_.size(); }
  // Frees the pairs whose lease ended by `now`; true if any pair is free.
  bool ReclaimExpired(Clock::time_point now);
  // Up to `count` pairs for `client` (non-empty), in id order: first those it already holds (their
  // lease renewed), then free ones; each passes `filter`.
  std::vector<opt::PairCandidate> Lease(const std::string& client, int count, Clock::time_point now,
                                        Clock::duration lease, const Filter& filter);

 private:
  struct Entry {
    opt::PairCandidate candidate;
    std::string client;  // empty: free
    Clock::time_point expiry;
  };
  void Take(std::uint64_t id, Entry& entry, const std::string& client, Clock::time_point expiry);
  void Release(const std::string& client, std::uint64_t id);

  std::map<std::uint64_t, Entry> entries_;
  std::set<std::uint64_t> free_;
  std::unordered_map<std::string, std::set<std::uint64_t>> held_;
  using Deadline = std::pair<Clock::time_point, std::uint64_t>;
  std::priority_queue<Deadline, std::vector<Deadline>, std::greater<Deadline>> deadlines_;  // may hold stale ones
};

}  // namespace coevo::api
