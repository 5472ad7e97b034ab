#include "optimizers/controller_ga.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "model/controller.h"

namespace coevo::opt {

absl::Status ControllerGaOptions::Validate() const {
  if (population_size < 2) {
    return absl::InvalidArgumentError("controller_ga.population_size: must be >= 2");
  }
  if (hidden_size < 1 || hidden_size > model::kMaxHiddenSize) {
    return absl::InvalidArgumentError("controller_ga.hidden_size: must be in 1..256");
  }
  if (!(mutation_rate >= 0 && mutation_rate <= 1)) {
    return absl::InvalidArgumentError(
        "controller_ga.mutation_rate: must be in [0, 1] (0 = 1 / genome length)");
  }
  if (!(weight_bound > 0 && weight_bound <= model::kMaxWeightBound)) {
    return absl::InvalidArgumentError("controller_ga.weight_bound: must be in (0, 1e6]");
  }
  if (!(min_stddev >= 0 && std::isfinite(min_stddev))) {
    return absl::InvalidArgumentError("controller_ga.min_stddev: must be finite and >= 0");
  }
  if (elite_count < 0 || elite_count >= population_size) {
    return absl::InvalidArgumentError(
        "controller_ga.elite_count: must be in [0, population_size)");
  }
  return ValidateRunShape("controller_ga");
}

int ControllerGaOptions::genome_length() const {
  return model::ControllerGenomeLength(hidden_size);
}

double ControllerGaOptions::effective_mutation_rate() const {
  return mutation_rate > 0 ? mutation_rate : 1.0 / genome_length();
}

std::vector<double> PerGeneMean(const std::vector<std::vector<double>>& rows) {
  std::vector<double> mean(rows.empty() ? 0 : rows[0].size(), 0.0);
  for (const std::vector<double>& row : rows) {
    for (std::size_t j = 0; j < mean.size(); ++j) mean[j] += row[j];
  }
  for (double& m : mean) m /= static_cast<double>(rows.size());
  return mean;
}

std::vector<double> PerGeneStddev(const std::vector<std::vector<double>>& rows) {
  const std::vector<double> mean = PerGeneMean(rows);
  std::vector<double> stddev(mean.size(), 0.0);
  for (const std::vector<double>& row : rows) {
    for (std::size_t j = 0; j < mean.size(); ++j) {
      stddev[j] += (row[j] - mean[j]) * (row[j] - mean[j]);
    }
  }
  for (double& s : stddev) s = std::sqrt(s / static_cast<double>(rows.size()));
  return stddev;
}

std::vector<double> SampleAround(const std::vector<double>& centre,
                                 const std::vector<double>& stddev, double bound,
                                 model::Rng& rng) {
  std::vector<double> x(centre.size());
  for (std::size_t j = 0; j < x.size(); ++j) {
    x[j] = std::clamp(centre[j] + stddev[j] * rng.Normal(), -bound, bound);
  }
  return x;
}

void MutateUniform(std::vector<double>* genes, double rate, double bound, model::Rng& rng) {
  for (double& gene : *genes) {
    if (rng.Bernoulli(rate)) gene = rng.Uniform(-bound, bound);
  }
}

std::vector<double> SamplingStddev(const std::vector<std::vector<double>>& valid, const ControllerGaOptions& options) {
  std::vector<double> stddev = valid.size() >= 2 ? PerGeneStddev(valid)
                                                 : std::vector<double>(options.genome_length(),
                                                                       options.weight_bound / std::sqrt(3.0));
  for (double& s : stddev) s = std::max(s, options.min_stddev);
  return stddev;
}

absl::StatusOr<std::unique_ptr<ControllerGa>> ControllerGa::Create(
    const ControllerGaOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  std::unique_ptr<ControllerGa> ga(new ControllerGa(options));
  std::vector<v1::Genome> first(options.population_size);
  for (int i = 0; i < options.population_size; ++i) first[i] = ga->RandomIndividual(0, i);
  ga->Start(std::move(first));
  return ga;
}

ControllerGa::ControllerGa(const ControllerGaOptions& options)
    : GenerationalOptimizer(Settings{"controller_ga", "", options.population, *options.seed,
                                     options.population_size, options.budget, false}),
      options_(options) {}

model::Rng ControllerGa::IndividualRng(int generation, int index) const {
  return model::Rng(model::DeriveSeed({*options_.seed, static_cast<std::uint64_t>(options_.population),
                                       static_cast<std::uint64_t>(generation),
                                       static_cast<std::uint64_t>(index), kStreamBreed}));
}

v1::Genome ControllerGa::RandomIndividual(int generation, int index) const {
  model::Rng rng = IndividualRng(generation, index);
  v1::Genome genome;
  *genome.mutable_controller() =
      model::RandomController(rng, options_.hidden_size, options_.weight_bound);
  return genome;
}

v1::Genome ControllerGa::MakeGenome(std::vector<double> weights) const {
  v1::Genome genome;
  genome.mutable_controller()->set_hidden_size(static_cast<std::uint32_t>(options_.hidden_size));
  for (double w : weights) genome.mutable_controller()->add_weights(w);
  return genome;
}

std::vector<v1::Genome> ControllerGa::Breed(const std::vector<Slot>& completed,
                                            int next_generation) {
  const int n = static_cast<int>(completed.size());
  std::vector<double> fitness(n);
  std::vector<bool> failed(n);
  for (int i = 0; i < n; ++i) {
    fitness[i] = completed[i].fitness;
    failed[i] = completed[i].failed;
  }
  const std::vector<int> ranked = RankSlots(fitness, failed);
  // Weights of the individuals that did not fail, in index order (the order of the sums).
  std::vector<std::vector<double>> valid;
  for (int i = 0; i < n; ++i) {
    if (failed[i]) continue;
    const auto& w = completed[i].genome->controller().weights();
    valid.emplace_back(w.begin(), w.end());
  }
  std::vector<v1::Genome> next(n);
  if (valid.empty()) {
    for (int i = 0; i < n; ++i) next[i] = RandomIndividual(next_generation, i);
    return next;
  }
  const std::vector<double> stddev = SamplingStddev(valid, options_);
  const auto& best = completed[ranked[0]].genome->controller().weights();
  const std::vector<double> centre = options_.centre == SamplingCentre::kBest
                                         ? std::vector<double>(best.begin(), best.end())
                                         : PerGeneMean(valid);
  const int elites = std::min<int>(options_.elite_count, static_cast<int>(valid.size()));
  const double rate = options_.effective_mutation_rate();
  for (int i = 0; i < n; ++i) {
    if (i < elites) {
      next[i] = *completed[ranked[i]].genome;
      continue;
    }
    model::Rng rng = IndividualRng(next_generation, i);
    std::vector<double> x = SampleAround(centre, stddev, options_.weight_bound, rng);
    MutateUniform(&x, rate, options_.weight_bound, rng);
    next[i] = MakeGenome(std::move(x));
  }
  return next;
}

}  // namespace coevo::opt
