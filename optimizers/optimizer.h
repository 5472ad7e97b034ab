// The ask/tell interface of one population's optimizer (docs/OPTIMIZERS.md, "Ask/tell").
//
// Protocol. Ask(max) hands out up to `max` candidates, each with an id unique in the run. Tell
// takes results back by id, in any order and in batches of any size. A generation is bred only
// once every one of its candidates has been told, so Ask returns fewer candidates (or none) while
// a generation awaits its results. Fitness is maximised. A failed evaluation is told with
// `failed = true`: it ranks below every successful one and never stops a run.
//
// Errors. Tell checks the whole batch before applying any of it: an id that was never handed out,
// or one already told (earlier or twice in the batch), is INVALID_ARGUMENT, and so is a fitness
// that is not finite unless the result is marked failed; a Tell before any Ask, or after the
// optimizer stopped, is FAILED_PRECONDITION.
//
// Determinism. Every random draw comes from a model::Rng seeded with
// DeriveSeed({seed, population, generation, index, stream}) (see kStream* below), and a
// generation is bred from the complete previous generation in index order, so the results do not
// depend on the order or the batching of tells. SaveState() captures everything; RestoreState()
// on an optimizer created with the same options continues bit-identically.
//
// Not thread-safe: one instance per experiment; the caller serializes calls.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "coevo/v1/optimizer.pb.h"

namespace coevo::opt {

// The last element of every seed tuple, so that draws for different purposes never share a
// stream: DeriveSeed({seed, population, generation, index, stream}).
inline constexpr std::uint64_t kStreamBreed = 1;         // an individual of a new generation
inline constexpr std::uint64_t kStreamCollaborator = 2;  // a collaborator choice (+ k for the k-th)
inline constexpr std::uint64_t kStreamNloptStart = 16;   // NLopt: start point of a run
inline constexpr std::uint64_t kStreamNloptSrand = 17;   // NLopt: nlopt_srand of a run

struct Candidate {
  std::uint64_t id = 0;
  int generation = 0;
  int index = 0;  // position in its generation
  v1::Genome genome;
};

struct Result {
  std::uint64_t id = 0;
  double fitness = 0;  // maximised; must be finite unless `failed`
  bool failed = false;
};

// When a run ends. 0 means no limit on that count; Validate() wants at least one limit.
struct Budget {
  int max_generations = 100;  // the paper's 100 (Tables I and II)
  std::int64_t max_evaluations = 0;
  absl::Status Validate() const;
};

// What the options of every optimizer hold besides its own knobs: when its run ends, its seed,
// and the population it serves (part of every seed tuple it draws). The co-evolution sets all
// three for the optimizers it coordinates.
struct RunShape {
  Budget budget;
  std::optional<std::uint64_t> seed;  // required: ValidateRunShape refuses none
  v1::Population population = v1::POPULATION_CONTROLLERS;
  // The end of every optimizer's Validate(), its messages naming the spec field FIELD:
  // "FIELD.seed: required", "FIELD.population: unset", then the budget's own checks.
  absl::Status ValidateRunShape(const std::string& field) const;
};

// One row per generation and population: what `coevo run` writes to its CSV.
struct GenerationStats {
  v1::Population population = v1::POPULATION_UNSPECIFIED;
  int generation = 0;
  std::int64_t evaluations = 0;  // evaluations told so far, this generation's included
  int individuals = 0;           // individuals with a result
  int failed = 0;                // of those, the ones that failed
  // Over the individuals that did not fail (population standard deviation); 0 when none did.
  double best = 0;
  double mean = 0;
  double stddev = 0;
  double best_so_far = 0;  // best of this and every earlier generation; 0 until one succeeds
};

// The best individual found so far. Ties go to the earlier id, so it does not depend on the
// order of tells.
struct BestIndividual {
  Candidate candidate;
  double fitness = 0;
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;

  // Up to `max_count` new candidates; fewer (maybe none) while a generation awaits results or
  // once stopped.
  virtual std::vector<Candidate> Ask(int max_count) = 0;
  virtual absl::Status Tell(absl::Span<const Result> results) = 0;
  // Candidates asked and not yet told, in index order (what a service re-offers after a lease).
  virtual std::vector<Candidate> Pending() const = 0;
  // Stops for good: Ask returns nothing, Tell is refused. Idempotent.
  virtual void Cancel() = 0;

  virtual v1::StopReason stop_reason() const = 0;
  virtual const std::string& stop_message() const = 0;
  bool running() const { return stop_reason() == v1::STOP_REASON_RUNNING; }

  virtual int generation() const = 0;       // the generation now being asked and told
  virtual int generation_size() const = 0;  // candidates per generation
  virtual std::int64_t evaluations() const = 0;  // results told so far
  // True when a candidate can depend on the results of earlier ones of its own generation
  // (NLopt proposes one point at a time): such an optimizer must be told each result as soon as
  // it is known, and Ask hands out a generation piece by piece.
  virtual bool sequential() const = 0;
  virtual const std::vector<GenerationStats>& history() const = 0;
  virtual std::optional<BestIndividual> best() const = 0;

  v1::OptimizerState SaveState() const { return SaveStateFrom(0); }
  // SaveState without the history rows before `history_from`: for a caller that keeps the rows
  // itself (the co-evolution passes history().size(): none), so that a state saved at every
  // generation does not grow with the generations.
  virtual v1::OptimizerState SaveStateFrom(std::size_t history_from) const = 0;
  // Refuses a state saved by a different kind of optimizer, seed, population or size
  // (INVALID_ARGUMENT) or one that does not replay (FAILED_PRECONDITION).
  virtual absl::Status RestoreState(const v1::OptimizerState& state) = 0;
};

// Checks the ids of a tell batch against the current generation, whose slot j has id
// first_id + j: each must have been handed out (asked(j)), not told yet (told(j)), and appear
// once. Messages name "results[i].id: <noun> <id>". Shared by every optimizer's Tell.
absl::Status CheckTellIds(const std::vector<std::uint64_t>& ids, std::uint64_t first_id, std::size_t slots,
                          const char* noun, const std::function<bool(std::size_t)>& asked,
                          const std::function<bool(std::size_t)>& told);

// Fills `stats` (population, generation and evaluations already set) from the fitness of the
// individuals that have a result; `best_so_far`/`has_best_so_far` carry the running best.
void Summarize(const std::vector<double>& fitness, const std::vector<bool>& failed,
               GenerationStats* stats, double* best_so_far, bool* has_best_so_far);

v1::Candidate ToProto(const Candidate& candidate);
Candidate FromProto(const v1::Candidate& candidate);
v1::GenerationStats ToProto(const GenerationStats& stats);
GenerationStats FromProto(const v1::GenerationStats& stats);

// "running", "generation_budget", ... for messages and logs.
std::string StopReasonName(v1::StopReason reason);
std::string PopulationName(v1::Population population);

}  // namespace coevo::opt
