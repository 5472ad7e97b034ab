#include "optimizers/external_optimizer.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/motion.h"

namespace coevo::opt {
namespace {

constexpr int kMaxSequenceLength = 256;  // the configuration GA's own bound

bool SameGenome(const v1::Genome& a, const v1::Genome& b) { return a.SerializeAsString() == b.SerializeAsString(); }

}  // namespace

std::string ExternalOptions::field() const {
  return population == v1::POPULATION_CONFIGURATION ? "external_configurations" : "external_controllers";
}

int ExternalOptions::genome_length() const {
  return population == v1::POPULATION_CONTROLLERS ? model::ControllerGenomeLength(hidden_size) : 0;
}

absl::Status ExternalOptions::Validate() const {
  const std::string f = field();
  if (population != v1::POPULATION_CONTROLLERS && population != v1::POPULATION_CONFIGURATION) {
    return absl::InvalidArgumentError(absl::StrCat(f, ".population: unset"));
  }
  if (population_size < 1) return absl::InvalidArgumentError(absl::StrCat(f, ".population_size: must be >= 1"));
  if (population == v1::POPULATION_CONTROLLERS) {
    if (hidden_size < 1 || hidden_size > model::kMaxHiddenSize) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".hidden_size: must be in 1..256"));
    }
    if (!(weight_bound > 0 && weight_bound <= model::kMaxWeightBound)) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".weight_bound: must be in (0, 1e6]"));
    }
  } else {
    if (module_count < 1) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".module_count: must be the base configuration's module count (>= 1)"));
    }
    if (min_length < 0 || max_length < std::max(1, min_length) || max_length > kMaxSequenceLength) {
      return absl::InvalidArgumentError(absl::StrCat(
          f, ".min_length/max_length: need 0 <= min_length <= max_length, 1 <= max_length <= 256"));
    }
  }
  return ValidateRunShape(f);
}

absl::StatusOr<std::unique_ptr<ExternalOptimizer>> ExternalOptimizer::Create(const ExternalOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  std::unique_ptr<ExternalOptimizer> optimizer(new ExternalOptimizer(options));
  optimizer->Start({});  // generation 0 has no genome until a client proposes them
  return optimizer;
}

ExternalOptimizer::ExternalOptimizer(const ExternalOptions& options)
    : GenerationalOptimizer(Settings{"external", "", options.population, *options.seed, options.population_size,
                                     options.budget, /*sequential=*/false}),
      options_(options),
      proposed_(static_cast<std::size_t>(options.population_size)) {}

absl::StatusOr<v1::Genome> ExternalOptimizer::Normalize(const v1::Genome& genome, const std::string& field) const {
  v1::Genome out;
  if (options_.population == v1::POPULATION_CONTROLLERS) {
    if (genome.kind_case() != v1::Genome::kController) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ": expected a controller genome (controller), got ",
          genome.kind_case() == v1::Genome::kMotions ? "a motion sequence (motions)" : "none"));
    }
    const v1::ControllerGenome& c = genome.controller();
    const int hidden = c.hidden_size() == 0 ? model::kDefaultHiddenSize : static_cast<int>(c.hidden_size());
    if (hidden != options_.hidden_size) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".controller.hidden_size: ", c.hidden_size(),
                                                     ", the experiment's controllers have ", options_.hidden_size,
                                                     " hidden neurons"));
    }
    const int length = options_.genome_length();
    if (c.weights_size() != length) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".controller.weights: expected ", length, " values, got ", c.weights_size()));
    }
    for (int j = 0; j < length; ++j) {
      const double w = c.weights(j);
      if (!std::isfinite(w)) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".controller.weights[", j, "]: ", w, " is not finite"));
      }
      if (std::abs(w) > options_.weight_bound) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".controller.weights[", j, "]: ", w,
                                                       " is beyond the bound of ", options_.weight_bound, " (",
                                                       options_.field(), ".weight_bound)"));
      }
    }
    auto* o = out.mutable_controller();
    o->set_hidden_size(static_cast<std::uint32_t>(options_.hidden_size));
    o->mutable_weights()->Add(c.weights().begin(), c.weights().end());
    return out;
  }
  if (genome.kind_case() != v1::Genome::kMotions) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": expected a motion sequence (motions), got ",
        genome.kind_case() == v1::Genome::kController ? "a controller genome (controller)" : "none"));
  }
  const v1::MotionSequence& m = genome.motions();
  if (m.actions_size() < options_.min_length || m.actions_size() > options_.max_length) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".motions.actions: ", m.actions_size(),
                                                   " actions, outside ", options_.min_length, "..",
                                                   options_.max_length, " (", options_.field(),
                                                   ".min_length, max_length)"));
  }
  if (absl::Status s = model::ValidateMotionSequence(m, options_.module_count); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".motions.", s.message()));
  }
  auto* o = out.mutable_motions();
  for (const v1::Action& a : m.actions()) {
    v1::Action* b = o->add_actions();
    b->set_code(a.code());
    b->set_module(a.module());
    b->set_connector(a.connector());
    b->set_angle_deg(a.angle_deg());
  }
  return out;
}

absl::StatusOr<ProposeOutcome> ExternalOptimizer::Propose(int generation, int first_index,
                                                          absl::Span<const v1::Genome> genomes) {
  const int size = options_.population_size;
  const std::string population = PopulationName(options_.population);
  if (genomes.empty()) return absl::InvalidArgumentError("genomes: none given");
  if (first_index < 0 || first_index >= size || static_cast<int>(genomes.size()) > size - first_index) {
    return absl::InvalidArgumentError(absl::StrCat(
        "genomes: individuals ", first_index, "..", static_cast<std::int64_t>(first_index) + genomes.size() - 1,
        " (first_index ", first_index, " and ", genomes.size(), " genomes) go beyond the generation's ", size,
        " (", options_.field(), ".population_size)"));
  }
  std::vector<v1::Genome> normalized;
  normalized.reserve(genomes.size());
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    auto g = Normalize(genomes[i], absl::StrCat("genomes[", i, "]"));
    if (!g.ok()) return g.status();
    normalized.push_back(*std::move(g));
  }
  ProposeOutcome outcome;
  // A repeat of the last completed generation's proposal (its reply was lost): duplicates only.
  if (completed_.has_value() && generation == completed_->generation && generation != this->generation()) {
    for (std::size_t i = 0; i < normalized.size(); ++i) {
      if (!SameGenome(completed_->genomes[first_index + i], normalized[i])) {
        return absl::FailedPreconditionError(absl::StrCat(
            "generation: ", generation, " is over (its results are in) and genomes[", i, "] differs from individual ",
            first_index + i, "'s; population ", population, " is at generation ", this->generation()));
      }
    }
    outcome.duplicates = static_cast<int>(normalized.size());
    return outcome;
  }
  if (generation != this->generation()) {
    if (generation < this->generation()) {
      return absl::FailedPreconditionError(absl::StrCat("generation: ", generation, " is over; population ",
                                                        population, " is at generation ", this->generation()));
    }
    return absl::FailedPreconditionError(absl::StrCat("generation: ", generation, " is not the current one; population ",
                                                      population, " is at generation ", this->generation()));
  }
  const bool full = std::all_of(proposed_.begin(), proposed_.end(), [](const auto& g) { return g.has_value(); });
  for (std::size_t i = 0; i < normalized.size(); ++i) {
    const std::optional<v1::Genome>& there = proposed_[first_index + i];
    if (!there.has_value()) continue;
    if (!SameGenome(*there, normalized[i])) {
      return absl::FailedPreconditionError(
          full ? absl::StrCat("generation: ", generation, " is already full (its ", size,
                              " genomes were proposed) and genomes[", i, "] differs from individual ", first_index + i,
                              "'s")
               : absl::StrCat("genomes[", i, "]: individual ", first_index + i, " of generation ", generation,
                              " was already proposed with a different genome"));
    }
    ++outcome.duplicates;
  }
  outcome.accepted = static_cast<int>(normalized.size()) - outcome.duplicates;
  if (outcome.accepted > 0 && !running()) {
    return absl::FailedPreconditionError(absl::StrCat("population ", population, ": its optimizer has stopped (",
                                                      StopReasonName(stop_reason()), ")"));
  }
  for (std::size_t i = 0; i < normalized.size(); ++i) {
    if (!proposed_[first_index + i].has_value()) proposed_[first_index + i] = std::move(normalized[i]);
  }
  return outcome;
}

int ExternalOptimizer::missing() const {
  if (!running()) return 0;
  int n = 0;
  for (const auto& g : proposed_) n += g.has_value() ? 0 : 1;
  return n;
}

void ExternalOptimizer::FillSlots(std::vector<Slot>& slots) {
  for (std::size_t j = 0; j < slots.size() && j < proposed_.size(); ++j) {
    if (!slots[j].genome.has_value() && proposed_[j].has_value()) slots[j].genome = *proposed_[j];
  }
}

std::vector<v1::Genome> ExternalOptimizer::Breed(const std::vector<Slot>& completed, int next_generation) {
  CompletedGeneration done;
  done.generation = next_generation - 1;
  for (const Slot& slot : completed) {
    done.genomes.push_back(slot.genome.value_or(v1::Genome()));
    done.results.push_back(Result{slot.id, slot.fitness, slot.failed});
  }
  completed_ = std::move(done);
  proposed_.assign(proposed_.size(), std::nullopt);
  return {};  // the next generation's genomes come from the client
}

void ExternalOptimizer::SaveExtra(v1::OptimizerState* state) const {
  v1::ExternalState* e = state->mutable_external();
  for (const auto& g : proposed_) {
    v1::ExternalGenome* p = e->add_proposed();
    p->set_proposed(g.has_value());
    if (g.has_value()) *p->mutable_genome() = *g;
  }
  if (completed_.has_value()) {
    e->set_has_completed(true);
    e->set_completed_generation(static_cast<std::uint32_t>(completed_->generation));
    for (const v1::Genome& g : completed_->genomes) *e->add_completed_genomes() = g;
    for (const Result& r : completed_->results) {
      v1::CandidateResult* c = e->add_completed_results();
      c->set_id(r.id);
      c->set_fitness(r.fitness);
      c->set_failed(r.failed);
    }
  }
}

absl::Status ExternalOptimizer::RestoreExtra(const v1::OptimizerState& state) {
  const v1::ExternalState& e = state.external();
  const int size = options_.population_size;
  if (e.proposed_size() != size ||
      (e.has_completed() && (e.completed_genomes_size() != size || e.completed_results_size() != size))) {
    return absl::InvalidArgumentError(
        absl::StrCat("state.external: its generations are not of this optimizer's ", size, " individuals"));
  }
  proposed_.assign(size, std::nullopt);
  for (int j = 0; j < size; ++j) {
    if (e.proposed(j).proposed()) proposed_[j] = e.proposed(j).genome();
  }
  completed_.reset();
  if (e.has_completed()) {
    CompletedGeneration done;
    done.generation = static_cast<int>(e.completed_generation());
    done.genomes.assign(e.completed_genomes().begin(), e.completed_genomes().end());
    for (const v1::CandidateResult& r : e.completed_results()) done.results.push_back(Result{r.id(), r.fitness(), r.failed()});
    completed_ = std::move(done);
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
