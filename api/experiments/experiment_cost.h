// What one experiment costs the process that holds it, estimated from its resolved spec before
// anything is allocated, so that a spec within every per-field limit but huge in their product
// (populations of 10000, hidden size 256, ...) is refused instead of taking gigabytes at Create.
//
// The estimate counts what grows with the spec: the pairs of a generation (each a motion
// sequence and a controller genome, held by the co-evolution, the lease pool and the
// checkpoint), the populations behind them, the NLopt instances' own populations, and what is
// kept per evaluation over the whole run (the idempotency table of tells, NLopt's replay log).
// It is meant as an upper bound: its constants were calibrated against the peak resident memory
// measured by bench/experiment_memory_bench.cc (docs/SERVICE.md gives the figures), and motion
// sequences are counted at their longest.
#pragma once

#include <cstdint>
#include <string>

#include "coevo/v1/experiment.pb.h"

namespace coevo::api {

struct ExperimentCost {
  std::uint64_t pairs_per_generation = 0;
  std::uint64_t genome_length = 0;       // controller weights
  std::uint64_t evaluations = 0;         // over the whole run: its budget
  std::uint64_t nlopt_points = 0;        // NLopt's own populations, all instances (0: GA)
  std::uint64_t bytes = 0;               // the estimate, in memory
  // What its record grows to in the store over the whole run: its spec, its checkpoint (with the
  // copies a write-ahead log keeps) and a row per evaluation.
  std::uint64_t stored_bytes = 0;
  // The spec fields the estimate grows with and their values, for a refusal's message
  // ("configuration_ga.population_size 10000, controller_ga.population_size 10000, hidden_size 256").
  std::string fields;
};

// `spec` resolved (ResolveSpec) and its limits checked, so that no product overflows.
ExperimentCost EstimateExperimentCost(const v1::ExperimentSpec& spec);

}  // namespace coevo::api
