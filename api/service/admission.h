// Admission of a new experiment: what a server's experiments hold against its limits (how many
// are active, their estimated memory, the store's bytes with what the active ones may still add),
// and whether one more of a given cost fits. Every limit of a Create in one place: the registry
// tallies, this decides.
#pragma once

#include <cstddef>
#include <cstdint>

#include "absl/status/status.h"
#include "api/experiments/experiment_cost.h"

namespace coevo::api {

struct AdmissionLimits {
  int max_experiments = 16;             // concurrently CREATED or RUNNING (--max-experiments)
  std::uint64_t max_memory_bytes = 0;   // every held experiment's estimate together (--max-memory-mb)
  std::uint64_t max_store_bytes = 0;    // the store with what may come; 0: unbounded (--max-db-mb)
};

// What is held now: the experiments counted, and the Creates admitted but not yet in the table.
struct Holdings {
  std::size_t experiments = 0;  // held, whatever their state
  int active = 0;               // CREATED or RUNNING, or being created
  std::uint64_t memory_bytes = 0;
  std::uint64_t store_bytes = 0;    // what the store holds now
  std::uint64_t to_come_bytes = 0;  // what the active experiments may still add to it

  // A Create admitted and not yet done holds a slot and its cost until Release.
  void Reserve(const ExperimentCost& cost);
  void Release(const ExperimentCost& cost);
};

// OK when an experiment of `cost` fits beside `held` under `limits`; RESOURCE_EXHAUSTED naming the
// limit, its flag and the figures otherwise (the experiments' count first, then memory, then the
// store).
absl::Status Admit(const Holdings& held, const ExperimentCost& cost, const AdmissionLimits& limits);

}  // namespace coevo::api
