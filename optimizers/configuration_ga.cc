#include "optimizers/configuration_ga.h"

#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/geometry.h"
#include "model/motion.h"

namespace coevo::opt {
namespace {

constexpr int kAngleLimit = static_cast<int>(model::kJointLimitDeg);

// A whole-degree angle in [-120, 120] other than `current` (when `current` is one of them).
double OtherAngle(double current, model::Rng& rng) {
  const int drawn = rng.UniformInt(-kAngleLimit, kAngleLimit - 1);
  return static_cast<double>(drawn >= current ? drawn + 1 : drawn);
}

// A value of 0..count-1 other than `current`.
int OtherValue(int current, int count, model::Rng& rng) {
  const int drawn = rng.UniformInt(0, count - 2);
  return drawn >= current ? drawn + 1 : drawn;
}

}  // namespace

absl::Status ConfigurationGaOptions::Validate() const {
  if (population_size < 2) {
    return absl::InvalidArgumentError("configuration_ga.population_size: must be >= 2");
  }
  if (!(mutation_rate >= 0 && mutation_rate <= 1)) {
    return absl::InvalidArgumentError("configuration_ga.mutation_rate: must be in [0, 1]");
  }
  if (!(elite_fraction >= 0 && elite_fraction < 1)) {
    return absl::InvalidArgumentError("configuration_ga.elite_fraction: must be in [0, 1)");
  }
  if (tournament_size < 1) {
    return absl::InvalidArgumentError("configuration_ga.tournament_size: must be >= 1");
  }
  // Each selection draws tournament_size members: beyond the population it selects nothing new
  // and only costs (2e9 took 100 s per generation).
  if (tournament_size > population_size) {
    return absl::InvalidArgumentError(absl::StrCat("configuration_ga.tournament_size: ", tournament_size,
                                                   " must be at most population_size (", population_size, ")"));
  }
  if (!(crossover_rate >= 0 && crossover_rate <= 1)) {
    return absl::InvalidArgumentError("configuration_ga.crossover_rate: must be in [0, 1]");
  }
  if (module_count < 1) {
    return absl::InvalidArgumentError(
        "configuration_ga.module_count: must be the base configuration's module count (>= 1)");
  }
  if (min_length < 0 || max_length < std::max(1, min_length) || max_length > 256) {
    return absl::InvalidArgumentError(
        "configuration_ga.min_length/max_length: need 0 <= min_length <= max_length, "
        "1 <= max_length <= 256");
  }
  if (initial.min_actions < 0 || initial.max_actions < initial.min_actions ||
      initial.max_actions > max_length) {
    return absl::InvalidArgumentError(
        "configuration_ga.initial: need 0 <= min_actions <= max_actions <= max_length");
  }
  if (!(initial.rotate_weight >= 0 && initial.connect_weight >= 0 &&
        initial.disconnect_weight >= 0) ||
      initial.rotate_weight + initial.connect_weight + initial.disconnect_weight <= 0) {
    return absl::InvalidArgumentError(
        "configuration_ga.initial: code weights must be >= 0 and not all 0");
  }
  return ValidateRunShape("configuration_ga");
}

int EliteCount(int population_size, double elite_fraction) {
  return static_cast<int>(std::lround(elite_fraction * population_size));
}

int TournamentSelect(const std::vector<double>& fitness, int tournament_size, model::Rng& rng) {
  const int n = static_cast<int>(fitness.size());
  int winner = rng.UniformInt(0, n - 1);
  for (int k = 1; k < tournament_size; ++k) {
    const int contender = rng.UniformInt(0, n - 1);
    if (fitness[contender] > fitness[winner] ||
        (fitness[contender] == fitness[winner] && contender < winner)) {
      winner = contender;
    }
  }
  return winner;
}

v1::MotionSequence OnePointCrossover(const v1::MotionSequence& a, const v1::MotionSequence& b,
                                     int cut_a, int cut_b) {
  v1::MotionSequence child;
  for (int i = 0; i < cut_a; ++i) *child.add_actions() = a.actions(i);
  for (int i = cut_b; i < b.actions_size(); ++i) *child.add_actions() = b.actions(i);
  return child;
}

v1::MotionSequence CrossoverMotions(const v1::MotionSequence& a, const v1::MotionSequence& b,
                                    const ConfigurationGaOptions& options, model::Rng& rng) {
  v1::MotionSequence child;
  if (rng.Bernoulli(options.crossover_rate)) {
    const int cut_a = rng.UniformInt(0, a.actions_size());
    const int cut_b = rng.UniformInt(0, b.actions_size());
    child = OnePointCrossover(a, b, cut_a, cut_b);
  } else {
    child = a;
  }
  while (child.actions_size() > options.max_length) child.mutable_actions()->RemoveLast();
  while (child.actions_size() < options.min_length) {
    *child.add_actions() = model::RandomAction(rng, options.module_count, options.initial);
  }
  return child;
}

void MutateActionField(v1::Action* action, ActionField field, int module_count,
                       model::Rng& rng) {
  switch (field) {
    case ActionField::kCode: {
      static constexpr v1::Action::Code kCodes[] = {v1::Action::ROTATE, v1::Action::CONNECT,
                                                   v1::Action::DISCONNECT};
      int current = 0;
      for (int c = 0; c < 3; ++c) {
        if (kCodes[c] == action->code()) current = c;
      }
      action->set_code(kCodes[OtherValue(current, 3, rng)]);
      // Only ROTATE uses the angle: a new ROTATE gets a fresh one, the others carry 0.
      action->set_angle_deg(action->code() == v1::Action::ROTATE
                                ? static_cast<double>(rng.UniformInt(-kAngleLimit, kAngleLimit))
                                : 0.0);
      break;
    }
    case ActionField::kModule:
      if (module_count > 1) {
        action->set_module(static_cast<std::uint32_t>(
            OtherValue(static_cast<int>(action->module()), module_count, rng)));
      }
      break;
    case ActionField::kConnector:
      action->set_connector(static_cast<std::uint32_t>(
          OtherValue(static_cast<int>(action->connector()), model::kConnectorCount, rng)));
      break;
    case ActionField::kAngle:
      if (action->code() == v1::Action::ROTATE) {
        action->set_angle_deg(OtherAngle(action->angle_deg(), rng));
      }
      break;
  }
}

void MutateMotions(v1::MotionSequence* motions, const ConfigurationGaOptions& options,
                   model::Rng& rng) {
  for (v1::Action& action : *motions->mutable_actions()) {
    if (!rng.Bernoulli(options.mutation_rate)) continue;
    const int fields = action.code() == v1::Action::ROTATE ? 4 : 3;
    const auto field = static_cast<ActionField>(rng.UniformInt(0, fields - 1));
    MutateActionField(&action, field, options.module_count, rng);
  }
  if (rng.Bernoulli(options.mutation_rate) && motions->actions_size() < options.max_length) {
    const int at = rng.UniformInt(0, motions->actions_size());
    *motions->add_actions() = model::RandomAction(rng, options.module_count, options.initial);
    // Move the appended action to position `at`.
    for (int i = motions->actions_size() - 1; i > at; --i) {
      motions->mutable_actions()->SwapElements(i, i - 1);
    }
  }
  if (rng.Bernoulli(options.mutation_rate) && motions->actions_size() > options.min_length &&
      motions->actions_size() > 0) {
    const int at = rng.UniformInt(0, motions->actions_size() - 1);
    motions->mutable_actions()->erase(motions->mutable_actions()->begin() + at);
  }
}

absl::StatusOr<std::unique_ptr<ConfigurationGa>> ConfigurationGa::Create(
    const ConfigurationGaOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  std::unique_ptr<ConfigurationGa> ga(new ConfigurationGa(options));
  std::vector<v1::Genome> first(options.population_size);
  for (int i = 0; i < options.population_size; ++i) {
    model::Rng rng = ga->IndividualRng(0, i);
    *first[i].mutable_motions() =
        model::RandomMotionSequence(rng, options.module_count, options.initial);
  }
  ga->Start(std::move(first));
  return ga;
}

ConfigurationGa::ConfigurationGa(const ConfigurationGaOptions& options)
    : GenerationalOptimizer(Settings{options.draw_anew ? "configuration_random" : "configuration_ga", "",
                                     options.population, *options.seed,
                                     options.population_size, options.budget, false}),
      options_(options),
      elite_count_(EliteCount(options.population_size, options.elite_fraction)) {}

model::Rng ConfigurationGa::IndividualRng(int generation, int index) const {
  return model::Rng(model::DeriveSeed({*options_.seed, static_cast<std::uint64_t>(options_.population),
                                       static_cast<std::uint64_t>(generation),
                                       static_cast<std::uint64_t>(index), kStreamBreed}));
}

std::vector<v1::Genome> ConfigurationGa::Breed(const std::vector<Slot>& completed,
                                               int next_generation) {
  if (options_.draw_anew) {
    std::vector<v1::Genome> drawn(options_.population_size);
    for (int i = 0; i < options_.population_size; ++i) {
      model::Rng rng = IndividualRng(next_generation, i);
      *drawn[i].mutable_motions() = model::RandomMotionSequence(rng, options_.module_count, options_.initial);
    }
    return drawn;
  }
  const int n = static_cast<int>(completed.size());
  std::vector<double> fitness(n);
  std::vector<bool> failed(n);
  for (int i = 0; i < n; ++i) {
    failed[i] = completed[i].failed;
    fitness[i] = failed[i] ? -std::numeric_limits<double>::infinity() : completed[i].fitness;
  }
  const std::vector<int> ranked = RankSlots(fitness, failed);
  std::vector<v1::Genome> next(n);
  for (int i = 0; i < n; ++i) {
    if (i < elite_count_) {
      next[i] = *completed[ranked[i]].genome;
      continue;
    }
    model::Rng rng = IndividualRng(next_generation, i);
    const int a = TournamentSelect(fitness, options_.tournament_size, rng);
    const int b = TournamentSelect(fitness, options_.tournament_size, rng);
    v1::MotionSequence child = CrossoverMotions(completed[a].genome->motions(),
                                                completed[b].genome->motions(), options_, rng);
    MutateMotions(&child, options_, rng);
    *next[i].mutable_motions() = std::move(child);
  }
  return next;
}

}  // namespace coevo::opt
