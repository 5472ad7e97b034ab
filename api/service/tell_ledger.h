// Every tell an experiment applied, for idempotency: a tell repeated (a client's retry, a second
// worker's answer) is acknowledged once the first is durable, and one that disagrees with it is
// refused. The current generation's tells sit in a hash map; those of generations that ended
// (every pair id below the generation's first was told) are settled into a vector of distances,
// 8 bytes a tell instead of a hash node's ~70, so that a long experiment's memory grows slowly.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

namespace coevo::api {

class TellLedger {
 public:
  struct Told {
    double distance_cm;   // 0 when failed
    bool failed;
    std::uint64_t ticket;  // the commit that records it (0: durable already)
  };

  // The tell applied for pair `id`, if any. A settled tell's ticket is the newest among the
  // settled ones, at least its own.
  std::optional<Told> Find(std::uint64_t id) const;
  void Record(std::uint64_t id, Told told) { recent_[id] = told; }
  // The generation now starts at pair id `floor`: the tells below it are settled. A pair below it
  // that was never told stays unknown. A `floor` at or below the last one changes nothing.
  void Settle(std::uint64_t floor);
  // Forgets everything (an experiment read back from its store records its tells anew).
  void Clear();
  std::size_t recent() const { return recent_.size(); }
  std::size_t settled() const { return settled_.size(); }

 private:
  std::unordered_map<std::uint64_t, Told> recent_;
  std::vector<double> settled_;  // the distance of pair id at [id - 1]; NaN: told failed
  std::uint64_t floor_ = 1;      // every id below it is settled
  std::uint64_t settled_ticket_ = 0;
};

}  // namespace coevo::api
