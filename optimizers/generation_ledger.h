// The bookkeeping of a run in generations, kept once for every GenerationalOptimizer and for the
// Coevolution coordinator: the current generation and the id of its first slot (ids start at 1,
// so that 0 never names a candidate, and grow by each generation's size), the evaluations told
// (in all, and before this generation), whether anything was ever asked, the stop reason, the
// history rows with each population's best so far, and the two budgets:
//   a generation budget of G evaluates generations 0..G-1;
//   an evaluation budget of E hands out only the first E - (evaluations before this generation)
//   slots of a generation, in index order, so that where a run stops does not depend on the
//   order of tells; the last generation may then be partial, its row covering the slots told.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "coevo/v1/optimizer.pb.h"
#include "optimizers/optimizer.h"

namespace coevo::opt {

class GenerationLedger {
 public:
  explicit GenerationLedger(Budget budget = {}) : budget_(budget) {}

  // Generation `generation` begins; the one before it had `previous_size` ids.
  void StartGeneration(int generation, std::size_t previous_size);
  // Back to generation 0 with no ids used (an optimizer's Start).
  void Restart();

  // Of this generation's `size` slots, how many the evaluation budget lets be handed out.
  int Askable(std::size_t size) const;
  void NoteAsked() { ever_asked_ = true; }
  void CountTold() { ++evaluations_; }
  // OK, or FAILED_PRECONDITION: nothing was ever asked ("no `what` has been handed out"), or
  // `who` has stopped.
  absl::Status CheckTellsAccepted(const char* who, const char* what) const;

  // A tell batch of this generation, as every optimizer checks it before applying any of it: one
  // result each with its slot's id, its value and whether it failed.
  struct Told {
    std::uint64_t id;
    double value;
    bool failed;
  };
  // Which of `slots` slots were handed out and told, and how the messages name things:
  // `who` stops, `what` is handed out, `value_field` of results[i] holds the value.
  struct TellNames {
    const char* who;          // "the optimizer", "the run"
    const char* what;         // "candidate", "pair"
    const char* value_field;  // "fitness", "evaluation.distance_cm"
  };
  // OK, or the first thing wrong with the batch: tells not accepted (CheckTellsAccepted), an id
  // not handed out, told already or twice (CheckTellIds), a value that is not finite though the
  // result did not fail (INVALID_ARGUMENT naming results[i].`value_field`).
  absl::Status CheckTellBatch(const std::vector<Told>& batch, std::size_t slots, const TellNames& names,
                              const std::function<bool(std::size_t)>& asked,
                              const std::function<bool(std::size_t)>& told) const;

  bool EvaluationBudgetSpent() const {
    return budget_.max_evaluations > 0 && evaluations_ >= budget_.max_evaluations;
  }
  bool LastGeneration() const { return budget_.max_generations > 0 && generation_ + 1 >= budget_.max_generations; }
  std::string EvaluationBudgetMessage() const;
  std::string GenerationBudgetMessage() const;

  bool running() const { return stop_reason_ == v1::STOP_REASON_RUNNING; }
  // Stops with `reason`; false (and nothing changes) if it had stopped already.
  bool Stop(v1::StopReason reason, std::string message);

  // The row of `population` for this generation from the fitness of what was told (nothing when
  // `fitness` is empty); `track` picks whose best so far it carries (one per population).
  void Record(v1::Population population, int track, const std::vector<double>& fitness,
              const std::vector<bool>& failed);

  int generation() const { return generation_; }
  std::uint64_t first_id() const { return first_id_; }
  std::int64_t evaluations() const { return evaluations_; }
  v1::StopReason stop_reason() const { return stop_reason_; }
  const std::string& stop_message() const { return stop_message_; }
  const std::vector<GenerationStats>& history() const { return history_; }
  double best_so_far(int track) const { return best_so_far_[track]; }
  bool has_best_so_far(int track) const { return has_best_so_far_[track]; }
  void set_best_so_far(int track, double value, bool has) {
    best_so_far_[track] = value;
    has_best_so_far_[track] = has;
  }

  // The common fields of a saved state (OptimizerState and CoevolutionState name them alike), with
  // the history rows from `history_from` on.
  template <typename State>
  void SaveTo(State* state, std::size_t history_from = 0) const {
    state->set_stop_reason(stop_reason_);
    state->set_stop_message(stop_message_);
    state->set_generation(static_cast<std::uint32_t>(generation_));
    state->set_first_id(first_id_);
    state->set_evaluations(static_cast<std::uint64_t>(evaluations_));
    state->set_first_evaluation(static_cast<std::uint64_t>(first_evaluation_));
    state->set_ever_asked(ever_asked_);
    for (std::size_t i = history_from; i < history_.size(); ++i) *state->add_history() = ToProto(history_[i]);
  }
  template <typename State>
  void RestoreFrom(const State& state) {
    stop_reason_ = state.stop_reason();
    stop_message_ = state.stop_message();
    generation_ = static_cast<int>(state.generation());
    first_id_ = state.first_id();
    evaluations_ = static_cast<std::int64_t>(state.evaluations());
    first_evaluation_ = static_cast<std::int64_t>(state.first_evaluation());
    ever_asked_ = state.ever_asked();
    history_.clear();
    for (const v1::GenerationStats& stats : state.history()) history_.push_back(FromProto(stats));
  }
  // For a failed restore: running again, so that the owner's Fail records its reason.
  void Resume() { stop_reason_ = v1::STOP_REASON_RUNNING; }

 private:
  Budget budget_;
  v1::StopReason stop_reason_ = v1::STOP_REASON_RUNNING;
  std::string stop_message_;
  int generation_ = 0;
  std::uint64_t first_id_ = 1;
  std::int64_t evaluations_ = 0;
  std::int64_t first_evaluation_ = 0;
  bool ever_asked_ = false;
  std::vector<GenerationStats> history_;
  double best_so_far_[2] = {0, 0};
  bool has_best_so_far_[2] = {false, false};
};

}  // namespace coevo::opt
