// The bookkeeping every optimizer of this layer shares: a generation is a fixed number of slots,
// slot j of generation g has id first_id + j (first_id grows by the generation size), and each
// slot goes unproposed -> proposed (has a genome) -> asked -> told, or is skipped. The subclass
// says how genomes come about: a GA breeds a whole generation at once (Breed), NLopt proposes one
// point per instance as it goes (FillSlots).
//
// Budgets, ids and counts are kept by a GenerationLedger (generation_ledger.h), as the
// co-evolution keeps its own.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "optimizers/generation_ledger.h"
#include "optimizers/optimizer.h"

namespace coevo::opt {

class GenerationalOptimizer : public Optimizer {
 public:
  std::vector<Candidate> Ask(int max_count) final;
  absl::Status Tell(absl::Span<const Result> results) final;
  std::vector<Candidate> Pending() const final;
  void Cancel() final;

  v1::StopReason stop_reason() const final { return ledger_.stop_reason(); }
  const std::string& stop_message() const final { return ledger_.stop_message(); }
  int generation() const final { return ledger_.generation(); }
  int generation_size() const final { return settings_.generation_size; }
  std::int64_t evaluations() const final { return ledger_.evaluations(); }
  bool sequential() const final { return settings_.sequential; }
  const std::vector<GenerationStats>& history() const final { return ledger_.history(); }
  std::optional<BestIndividual> best() const final { return best_; }

  v1::OptimizerState SaveStateFrom(std::size_t history_from) const final;
  absl::Status RestoreState(const v1::OptimizerState& state) final;

 protected:
  struct Settings {
    std::string kind;  // OptimizerState.kind
    std::string algorithm;
    v1::Population population = v1::POPULATION_UNSPECIFIED;
    std::uint64_t seed = 0;
    int generation_size = 0;
    Budget budget;
    bool sequential = false;
  };

  struct Slot {
    std::uint64_t id = 0;
    std::optional<v1::Genome> genome;
    bool asked = false;
    bool told = false;
    bool skipped = false;
    bool failed = false;
    double fitness = 0;
  };

  explicit GenerationalOptimizer(Settings settings);

  // Starts generation 0 with these genomes (one per slot, or none for an optimizer that
  // proposes them in FillSlots). Called once, by the subclass's factory.
  void Start(std::vector<v1::Genome> first_generation);

  // Gives genomes to slots that can have one now and marks skipped the ones that never will.
  // Called before each Ask and after each Tell.
  virtual void FillSlots(std::vector<Slot>& slots) { (void)slots; }
  // Slot `index` has just been told.
  virtual void OnTold(int index, const Slot& slot) {
    (void)index;
    (void)slot;
  }
  // The genomes of generation `next_generation`, bred from the complete generation `completed`
  // (indexed as slots). Empty for an optimizer that proposes them in FillSlots.
  virtual std::vector<v1::Genome> Breed(const std::vector<Slot>& completed,
                                        int next_generation) = 0;
  // Why no slot will ever be proposed again (NLopt: every instance finished), or nullopt.
  virtual std::optional<std::string> Exhausted() const { return std::nullopt; }
  // Called once when the optimizer stops, for whatever reason.
  virtual void Shutdown() {}
  virtual void SaveExtra(v1::OptimizerState* state) const { (void)state; }
  // Called after the common fields have been restored.
  virtual absl::Status RestoreExtra(const v1::OptimizerState& state) {
    (void)state;
    return absl::OkStatus();
  }

  // Stops with STOP_REASON_ERROR (for a subclass whose machinery failed).
  void Fail(std::string message);
  const Settings& settings() const { return settings_; }
  const std::vector<Slot>& slots() const { return slots_; }

 private:
  absl::Status ValidateTell(absl::Span<const Result> results) const;
  // After a Tell: closes finished generations, starts new ones, applies the budgets.
  void Advance();
  void CloseGeneration();
  void StartGeneration(int generation, std::vector<v1::Genome> genomes);
  void Stop(v1::StopReason reason, std::string message);
  Candidate MakeCandidate(int index) const;

  Settings settings_;
  GenerationLedger ledger_;  // generation, ids, counts, stop reason, history, budgets
  std::vector<Slot> slots_;
  std::optional<BestIndividual> best_;
};

// Slot indices ordered best first: successful before failed, higher fitness first, then lower
// index (so that ties do not depend on anything but the generation's content).
std::vector<int> RankSlots(const std::vector<double>& fitness, const std::vector<bool>& failed);

}  // namespace coevo::opt
