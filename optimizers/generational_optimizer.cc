#include "optimizers/generational_optimizer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"

namespace coevo::opt {

std::vector<int> RankSlots(const std::vector<double>& fitness, const std::vector<bool>& failed) {
  std::vector<int> order(fitness.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (failed[a] != failed[b]) return !failed[a];
    if (!failed[a] && fitness[a] != fitness[b]) return fitness[a] > fitness[b];
    return a < b;
  });
  return order;
}

GenerationalOptimizer::GenerationalOptimizer(Settings settings) : settings_(std::move(settings)) {}

void GenerationalOptimizer::Start(std::vector<v1::Genome> first_generation) {
  generation_ = 0;
  first_id_ = 1;
  slots_.clear();
  StartGeneration(0, std::move(first_generation));
  Advance();  // an optimizer that proposes its own points fills slot 0.. now
}

void GenerationalOptimizer::StartGeneration(int generation, std::vector<v1::Genome> genomes) {
  first_id_ += slots_.size();
  generation_ = generation;
  first_evaluation_ = evaluations_;
  slots_.assign(settings_.generation_size, Slot{});
  for (int j = 0; j < settings_.generation_size; ++j) {
    slots_[j].id = first_id_ + static_cast<std::uint64_t>(j);
    if (j < static_cast<int>(genomes.size())) slots_[j].genome = std::move(genomes[j]);
  }
}

int GenerationalOptimizer::AskableSlots() const {
  const int size = static_cast<int>(slots_.size());
  if (settings_.budget.max_evaluations <= 0) return size;
  const std::int64_t left = settings_.budget.max_evaluations - first_evaluation_;
  return static_cast<int>(std::clamp<std::int64_t>(left, 0, size));
}

Candidate GenerationalOptimizer::MakeCandidate(int index) const {
  Candidate c;
  c.id = slots_[index].id;
  c.generation = generation_;
  c.index = index;
  c.genome = *slots_[index].genome;
  return c;
}

std::vector<Candidate> GenerationalOptimizer::Ask(int max_count) {
  std::vector<Candidate> out;
  if (!running() || max_count <= 0) return out;
  Advance();
  if (!running()) return out;
  const int askable = AskableSlots();
  for (int j = 0; j < askable && static_cast<int>(out.size()) < max_count; ++j) {
    Slot& slot = slots_[j];
    if (slot.asked || slot.skipped || !slot.genome.has_value()) continue;
    slot.asked = true;
    out.push_back(MakeCandidate(j));
  }
  if (!out.empty()) ever_asked_ = true;
  return out;
}

absl::Status GenerationalOptimizer::ValidateTell(absl::Span<const Result> results) const {
  if (!ever_asked_) {
    return absl::FailedPreconditionError("tell before any ask: no candidate has been handed out");
  }
  if (!running()) {
    return absl::FailedPreconditionError(absl::StrCat("the optimizer has stopped (",
                                                      StopReasonName(stop_reason_),
                                                      "); it takes no more results"));
  }
  std::vector<std::uint64_t> ids;
  for (const Result& r : results) ids.push_back(r.id);
  if (auto s = CheckTellIds(ids, first_id_, slots_.size(), "candidate", [&](std::size_t j) { return slots_[j].asked; },
                            [&](std::size_t j) { return slots_[j].told; });
      !s.ok()) {
    return s;
  }
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Result& r = results[i];
    if (!r.failed && !std::isfinite(r.fitness)) {
      return absl::InvalidArgumentError(
          absl::StrCat("results[", i, "].fitness: ", r.fitness,
                       " is not finite; tell a failed evaluation with failed = true"));
    }
  }
  return absl::OkStatus();
}

absl::Status GenerationalOptimizer::Tell(absl::Span<const Result> results) {
  if (absl::Status status = ValidateTell(results); !status.ok()) return status;
  for (const Result& r : results) {
    const int j = static_cast<int>(r.id - first_id_);
    Slot& slot = slots_[j];
    slot.told = true;
    slot.failed = r.failed;
    slot.fitness = r.failed ? 0.0 : r.fitness;
    ++evaluations_;
    if (!slot.failed && (!best_ || slot.fitness > best_->fitness ||
                         (slot.fitness == best_->fitness && slot.id < best_->candidate.id))) {
      best_ = BestIndividual{MakeCandidate(j), slot.fitness};
    }
    if (running()) OnTold(j, slot);
  }
  Advance();
  return absl::OkStatus();
}

void GenerationalOptimizer::Advance() {
  while (running()) {
    FillSlots(slots_);
    if (!running()) return;
    if (settings_.budget.max_evaluations > 0 &&
        evaluations_ >= settings_.budget.max_evaluations) {
      CloseGeneration();
      Stop(v1::STOP_REASON_EVALUATION_BUDGET,
           absl::StrCat(evaluations_, " evaluations, the budget"));
      return;
    }
    const bool complete = std::all_of(slots_.begin(), slots_.end(),
                                      [](const Slot& s) { return s.told || s.skipped; });
    if (!complete) return;
    CloseGeneration();
    if (std::optional<std::string> why = Exhausted(); why.has_value()) {
      Stop(v1::STOP_REASON_CONVERGED, *why);
      return;
    }
    if (settings_.budget.max_generations > 0 &&
        generation_ + 1 >= settings_.budget.max_generations) {
      Stop(v1::STOP_REASON_GENERATION_BUDGET,
           absl::StrCat(generation_ + 1, " generations, the budget"));
      return;
    }
    std::vector<v1::Genome> next = Breed(slots_, generation_ + 1);
    StartGeneration(generation_ + 1, std::move(next));
  }
}

void GenerationalOptimizer::CloseGeneration() {
  std::vector<double> fitness;
  std::vector<bool> failed;
  for (const Slot& slot : slots_) {
    if (!slot.told) continue;
    fitness.push_back(slot.fitness);
    failed.push_back(slot.failed);
  }
  if (fitness.empty()) return;  // nothing was evaluated: no row
  GenerationStats stats;
  stats.population = settings_.population;
  stats.generation = generation_;
  stats.evaluations = evaluations_;
  Summarize(fitness, failed, &stats, &best_so_far_, &has_best_so_far_);
  history_.push_back(stats);
}

void GenerationalOptimizer::Stop(v1::StopReason reason, std::string message) {
  if (!running()) return;
  stop_reason_ = reason;
  stop_message_ = std::move(message);
  Shutdown();
}

void GenerationalOptimizer::Cancel() { Stop(v1::STOP_REASON_CANCELLED, "cancelled"); }

void GenerationalOptimizer::Fail(std::string message) {
  Stop(v1::STOP_REASON_ERROR, std::move(message));
}

std::vector<Candidate> GenerationalOptimizer::Pending() const {
  std::vector<Candidate> out;
  if (!running()) return out;
  for (int j = 0; j < static_cast<int>(slots_.size()); ++j) {
    if (slots_[j].asked && !slots_[j].told) out.push_back(MakeCandidate(j));
  }
  return out;
}

v1::OptimizerState GenerationalOptimizer::SaveState() const {
  v1::OptimizerState state;
  state.set_kind(settings_.kind);
  state.set_algorithm(settings_.algorithm);
  state.set_seed(settings_.seed);
  state.set_population(settings_.population);
  state.set_generation_size(static_cast<std::uint32_t>(settings_.generation_size));
  state.set_stop_reason(stop_reason_);
  state.set_stop_message(stop_message_);
  state.set_generation(static_cast<std::uint32_t>(generation_));
  state.set_first_id(first_id_);
  state.set_evaluations(static_cast<std::uint64_t>(evaluations_));
  state.set_first_evaluation(static_cast<std::uint64_t>(first_evaluation_));
  state.set_ever_asked(ever_asked_);
  for (const Slot& slot : slots_) {
    v1::SlotState* s = state.add_slots();
    s->set_id(slot.id);
    if (slot.genome.has_value()) *s->mutable_genome() = *slot.genome;
    s->set_asked(slot.asked);
    s->set_told(slot.told);
    s->set_skipped(slot.skipped);
    s->set_fitness(slot.fitness);
    s->set_failed(slot.failed);
  }
  if (best_) {
    *state.mutable_best() = ToProto(best_->candidate);
    state.set_best_fitness(best_->fitness);
  }
  state.set_best_so_far(best_so_far_);
  state.set_has_best_so_far(has_best_so_far_);
  for (const GenerationStats& stats : history_) *state.add_history() = ToProto(stats);
  SaveExtra(&state);
  return state;
}

absl::Status GenerationalOptimizer::RestoreState(const v1::OptimizerState& state) {
  const auto mismatch = [](const char* field, const auto& saved, const auto& mine) {
    return absl::InvalidArgumentError(absl::StrCat("state.", field, ": saved with ", saved,
                                                   ", this optimizer has ", mine));
  };
  if (state.kind() != settings_.kind) return mismatch("kind", state.kind(), settings_.kind);
  if (state.algorithm() != settings_.algorithm) {
    return mismatch("algorithm", state.algorithm(), settings_.algorithm);
  }
  if (state.seed() != settings_.seed) return mismatch("seed", state.seed(), settings_.seed);
  if (state.population() != settings_.population) {
    return mismatch("population", PopulationName(state.population()),
                    PopulationName(settings_.population));
  }
  if (static_cast<int>(state.generation_size()) != settings_.generation_size ||
      state.slots_size() != settings_.generation_size) {
    return mismatch("generation_size", state.generation_size(), settings_.generation_size);
  }
  if (state.stop_reason() == v1::STOP_REASON_UNSPECIFIED) {
    return absl::InvalidArgumentError("state.stop_reason: unset");
  }
  stop_reason_ = state.stop_reason();
  stop_message_ = state.stop_message();
  generation_ = static_cast<int>(state.generation());
  first_id_ = state.first_id();
  evaluations_ = static_cast<std::int64_t>(state.evaluations());
  first_evaluation_ = static_cast<std::int64_t>(state.first_evaluation());
  ever_asked_ = state.ever_asked();
  slots_.assign(state.slots_size(), Slot{});
  for (int j = 0; j < state.slots_size(); ++j) {
    const v1::SlotState& s = state.slots(j);
    Slot& slot = slots_[j];
    slot.id = s.id();
    if (s.has_genome()) slot.genome = s.genome();
    slot.asked = s.asked();
    slot.told = s.told();
    slot.skipped = s.skipped();
    slot.fitness = s.fitness();
    slot.failed = s.failed();
  }
  best_.reset();
  if (state.has_best()) best_ = BestIndividual{FromProto(state.best()), state.best_fitness()};
  best_so_far_ = state.best_so_far();
  has_best_so_far_ = state.has_best_so_far();
  history_.clear();
  for (const v1::GenerationStats& stats : state.history()) history_.push_back(FromProto(stats));
  if (absl::Status status = RestoreExtra(state); !status.ok()) {
    stop_reason_ = v1::STOP_REASON_RUNNING;  // so that Fail records the reason and shuts down
    Fail(std::string(status.message()));
    return status;
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
