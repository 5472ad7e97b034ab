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

  // `handed_out`: the pair may already be with a client, although no lease says so (a pair
  // pending when the experiment was read back from its store after a restart).
  void Add(opt::PairCandidate candidate, bool handed_out = false);
  bool Contains(std::uint64_t id) const { return entries_.count(id) != 0; }
  // A client was given the pair (a lease, now or before), or it was added as handed out: only
  // such a pair may be told (a tell for an id nobody was given, say one learned from another
  // experiment of the same spec, is refused).
  bool HandedOut(std::uint64_t id) const {
    auto it = entries_.find(id);
    return it != entries_.end() && it->second.handed_out;
  }
  void Remove(std::uint64_t id);
  void Clear();
  std::size_t size() const { return entries_.size(); }
  // The clients holding pairs and how many each, by client key (a lease that ran out counts until
  // ReclaimExpired frees it). O(clients).
  std::vector<std::pair<std::string, std::size_t>> Holders() const;
  // Frees the pairs whose lease ended by `now`; true if any pair is free.
  bool ReclaimExpired(Clock::time_point now);
  // Up to `count` pairs for `client` (non-empty), in id order: first those it already holds (their
  // lease renewed), then free ones; each passes `filter`. With `fits`, leasing stops at the first
  // pair it refuses (the reply that carries them would grow too large): a pair not sent is not
  // leased.
  std::vector<opt::PairCandidate> Lease(const std::string& client, int count, Clock::time_point now,
                                        Clock::duration lease, const Filter& filter, const Filter& fits = nullptr);

 private:
  struct Entry {
    opt::PairCandidate candidate;
    std::string client;  // empty: free
    Clock::time_point expiry;
    bool handed_out = false;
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
