#include "optimizers/joint_ga.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/random.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {
namespace {

model::Rng DrawRng(std::uint64_t seed, std::uint64_t population, int generation, int index) {
  return model::Rng(model::DeriveSeed(
      {seed, population, static_cast<std::uint64_t>(generation), static_cast<std::uint64_t>(index), kStreamBreed}));
}

}  // namespace

absl::Status JointGaOptions::Validate() const {
  if (absl::Status status = configuration.Validate(); !status.ok()) return status;
  if (absl::Status status = controllers.Validate(); !status.ok()) return status;
  if (controllers.population_size != configuration.population_size) {
    return absl::InvalidArgumentError(absl::StrCat(
        "controller_ga.population_size: the joint GA pairs individual i of both parts, so it must equal "
        "configuration_ga.population_size (",
        configuration.population_size, "), got ", controllers.population_size));
  }
  if (EliteCount(configuration.population_size, configuration.elite_fraction) >= configuration.population_size) {
    // Kept elites are not evaluated again: a generation with no child would make no evaluation.
    return absl::InvalidArgumentError(absl::StrCat("configuration_ga.elite_fraction: ", configuration.elite_fraction,
                                                   " keeps every pair of ", configuration.population_size,
                                                   ", so the joint GA would breed no child"));
  }
  if (controllers.seed != configuration.seed) {
    return absl::InvalidArgumentError("controller_ga.seed: the joint GA's two parts share one seed");
  }
  return absl::OkStatus();
}

namespace {

// Generation `generation` drawn as the two GAs draw their generation 0.
std::vector<JointIndividual> DrawGeneration(const JointGaOptions& options, int generation) {
  const std::uint64_t seed = *options.configuration.seed;
  std::vector<JointIndividual> drawn(options.configuration.population_size);
  for (int i = 0; i < static_cast<int>(drawn.size()); ++i) {
    model::Rng motions_rng = DrawRng(seed, v1::POPULATION_CONFIGURATION, generation, i);
    drawn[i].motions =
        model::RandomMotionSequence(motions_rng, options.configuration.module_count, options.configuration.initial);
    model::Rng controller_rng = DrawRng(seed, v1::POPULATION_CONTROLLERS, generation, i);
    drawn[i].controller =
        model::RandomController(controller_rng, options.controllers.hidden_size, options.controllers.weight_bound);
  }
  return drawn;
}

}  // namespace

std::vector<JointIndividual> JointFirstGeneration(const JointGaOptions& options) { return DrawGeneration(options, 0); }

JointGeneration JointBreed(const JointGaOptions& options, const std::vector<JointIndividual>& completed,
                           const std::vector<double>& fitness, const std::vector<bool>& failed, int next_generation) {
  const int n = static_cast<int>(completed.size());
  // Selection reads failed pairs as -infinity, as the configuration GA does.
  std::vector<double> selectable(n);
  for (int i = 0; i < n; ++i) selectable[i] = failed[i] ? -std::numeric_limits<double>::infinity() : fitness[i];
  const std::vector<int> ranked = RankSlots(fitness, failed);

  const ControllerGaOptions& weights = options.controllers;
  std::vector<std::vector<double>> valid;  // weights of the pairs that did not fail, in index order
  for (int i = 0; i < n; ++i) {
    if (failed[i]) continue;
    const auto& w = completed[i].controller.weights();
    valid.emplace_back(w.begin(), w.end());
  }
  if (valid.empty()) return {DrawGeneration(options, next_generation), std::vector<int>(n, -1)};
  const std::vector<double> stddev = SamplingStddev(valid, weights);
  const double rate = weights.effective_mutation_rate();
  const int elites = std::min(EliteCount(n, options.configuration.elite_fraction), static_cast<int>(valid.size()));

  std::vector<JointIndividual> next(n);
  std::vector<int> kept_from(n, -1);
  for (int i = 0; i < n; ++i) {
    if (i < elites) {
      next[i] = completed[ranked[i]];
      kept_from[i] = ranked[i];
      continue;
    }
    model::Rng rng = DrawRng(*options.configuration.seed, kJointPopulationTag, next_generation, i);
    const int a = TournamentSelect(selectable, options.configuration.tournament_size, rng);
    const int b = TournamentSelect(selectable, options.configuration.tournament_size, rng);
    next[i].motions = CrossoverMotions(completed[a].motions, completed[b].motions, options.configuration, rng);
    MutateMotions(&next[i].motions, options.configuration, rng);
    const auto& parent = completed[a].controller.weights();
    std::vector<double> x =
        SampleAround(std::vector<double>(parent.begin(), parent.end()), stddev, weights.weight_bound, rng);
    MutateUniform(&x, rate, weights.weight_bound, rng);
    next[i].controller.set_hidden_size(static_cast<std::uint32_t>(weights.hidden_size));
    for (double w : x) next[i].controller.add_weights(w);
  }
  return {std::move(next), std::move(kept_from)};
}

}  // namespace coevo::opt
