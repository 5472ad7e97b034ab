#include "optimizers/random_search.h"

#include <cmath>
#include <utility>

#include "model/random.h"

namespace coevo::opt {

absl::Status RandomSearchOptions::Validate() const {
  if (population_size < 1) return absl::InvalidArgumentError("random_search.population_size: must be >= 1");
  if (hidden_size < 1 || hidden_size > model::kMaxHiddenSize) {
    return absl::InvalidArgumentError("random_search.hidden_size: must be in 1..256");
  }
  if (!(weight_bound > 0 && weight_bound <= model::kMaxWeightBound)) {
    return absl::InvalidArgumentError("random_search.weight_bound: must be in (0, 1e6]");
  }
  return ValidateRunShape("random_search");
}

absl::StatusOr<std::unique_ptr<RandomSearch>> RandomSearch::Create(const RandomSearchOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  std::unique_ptr<RandomSearch> search(new RandomSearch(options));
  search->Start(search->Draw(0));
  return search;
}

RandomSearch::RandomSearch(const RandomSearchOptions& options)
    : GenerationalOptimizer(Settings{"random_search", "", options.population, *options.seed,
                                     options.population_size, options.budget, false}),
      options_(options) {}

std::vector<v1::Genome> RandomSearch::Breed(const std::vector<Slot>& completed, int next_generation) {
  (void)completed;  // it learns nothing from them
  return Draw(next_generation);
}

std::vector<v1::Genome> RandomSearch::Draw(int generation) const {
  std::vector<v1::Genome> genomes(options_.population_size);
  for (int i = 0; i < options_.population_size; ++i) {
    model::Rng rng(model::DeriveSeed({*options_.seed, static_cast<std::uint64_t>(options_.population),
                                      static_cast<std::uint64_t>(generation), static_cast<std::uint64_t>(i),
                                      kStreamBreed}));
    *genomes[i].mutable_controller() = model::RandomController(rng, options_.hidden_size, options_.weight_bound);
  }
  return genomes;
}

}  // namespace coevo::opt
