#include "optimizers/generational_optimizer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "io/finite.h"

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

GenerationalOptimizer::GenerationalOptimizer(Settings settings)
    : settings_(std::move(settings)), ledger_(settings_.budget) {}

void GenerationalOptimizer::Start(std::vector<v1::Genome> first_generation) {
  ledger_.Restart();
  slots_.clear();
  StartGeneration(0, std::move(first_generation));
  Advance();  // an optimizer that proposes its own points fills slot 0.. now
}

void GenerationalOptimizer::StartGeneration(int generation, std::vector<v1::Genome> genomes) {
  ledger_.StartGeneration(generation, slots_.size());
  slots_.assign(settings_.generation_size, Slot{});
  for (int j = 0; j < settings_.generation_size; ++j) {
    slots_[j].id = ledger_.first_id() + static_cast<std::uint64_t>(j);
    if (j < static_cast<int>(genomes.size())) slots_[j].genome = std::move(genomes[j]);
  }
}

Candidate GenerationalOptimizer::MakeCandidate(int index) const {
  Candidate c;
  c.id = slots_[index].id;
  c.generation = ledger_.generation();
  c.index = index;
  c.genome = *slots_[index].genome;
  return c;
}

std::vector<Candidate> GenerationalOptimizer::Ask(int max_count) {
  std::vector<Candidate> out;
  if (!running() || max_count <= 0) return out;
  Advance();
  if (!running()) return out;
  const int askable = ledger_.Askable(slots_.size());
  for (int j = 0; j < askable && static_cast<int>(out.size()) < max_count; ++j) {
    Slot& slot = slots_[j];
    if (slot.asked || slot.skipped || !slot.genome.has_value()) continue;
    slot.asked = true;
    out.push_back(MakeCandidate(j));
  }
  if (!out.empty()) ledger_.NoteAsked();
  return out;
}

absl::Status GenerationalOptimizer::ValidateTell(absl::Span<const Result> results) const {
  std::vector<GenerationLedger::Told> batch;
  for (const Result& r : results) batch.push_back({r.id, r.fitness, r.failed});
  return ledger_.CheckTellBatch(batch, slots_.size(), {"the optimizer", "candidate", "fitness"},
                                [&](std::size_t j) { return slots_[j].asked; },
                                [&](std::size_t j) { return slots_[j].told; });
}

absl::Status GenerationalOptimizer::Tell(absl::Span<const Result> results) {
  if (absl::Status status = ValidateTell(results); !status.ok()) return status;
  for (const Result& r : results) {
    const int j = static_cast<int>(r.id - ledger_.first_id());
    Slot& slot = slots_[j];
    slot.told = true;
    slot.failed = r.failed;
    slot.fitness = r.failed ? 0.0 : r.fitness;
    ledger_.CountTold();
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
    if (ledger_.EvaluationBudgetSpent()) {
      CloseGeneration();
      Stop(v1::STOP_REASON_EVALUATION_BUDGET, ledger_.EvaluationBudgetMessage());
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
    if (ledger_.LastGeneration()) {
      Stop(v1::STOP_REASON_GENERATION_BUDGET, ledger_.GenerationBudgetMessage());
      return;
    }
    const int next_generation = ledger_.generation() + 1;
    std::vector<v1::Genome> next = Breed(slots_, next_generation);
    StartGeneration(next_generation, std::move(next));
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
  ledger_.Record(settings_.population, 0, fitness, failed);  // nothing evaluated: no row
}

void GenerationalOptimizer::Stop(v1::StopReason reason, std::string message) {
  if (ledger_.Stop(reason, std::move(message))) Shutdown();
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

v1::OptimizerState GenerationalOptimizer::SaveStateFrom(std::size_t history_from) const {
  v1::OptimizerState state;
  state.set_kind(settings_.kind);
  state.set_algorithm(settings_.algorithm);
  state.set_seed(settings_.seed);
  state.set_population(settings_.population);
  state.set_generation_size(static_cast<std::uint32_t>(settings_.generation_size));
  ledger_.SaveTo(&state, history_from);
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
  state.set_best_so_far(ledger_.best_so_far(0));
  state.set_has_best_so_far(ledger_.has_best_so_far(0));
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
  // A checkpoint is read from disk: a slot that was handed out holds a genome of this population's
  // kind, or breeding from it would read a genome that is not there.
  const v1::Genome::KindCase kind =
      settings_.population == v1::POPULATION_CONFIGURATION ? v1::Genome::kMotions : v1::Genome::kController;
  for (int j = 0; j < state.slots_size(); ++j) {
    const v1::SlotState& s = state.slots(j);
    if ((s.asked() || s.told() || s.has_genome()) && s.genome().kind_case() != kind) {
      return absl::InvalidArgumentError(absl::StrCat("state.slots[", j, "].genome: ",
                                                     s.has_genome() ? "not a genome of this population" : "missing"));
    }
  }
  // Nothing saved is NaN or infinite (a failed slot's fitness is stored as 0).
  if (absl::Status finite = io::CheckFinite(state, "state"); !finite.ok()) return finite;
  if (state.has_best() && state.best().genome().kind_case() != kind) {
    return absl::InvalidArgumentError("state.best.genome: not a genome of this population");
  }
  ledger_.RestoreFrom(state);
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
  ledger_.set_best_so_far(0, state.best_so_far(), state.has_best_so_far());
  if (absl::Status status = RestoreExtra(state); !status.ok()) {
    ledger_.Resume();  // so that Fail records the reason and shuts down
    Fail(std::string(status.message()));
    return status;
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
