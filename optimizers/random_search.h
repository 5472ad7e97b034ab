// Random search over the controller weights: every generation is drawn anew, each weight uniform
// in [-weight_bound, weight_bound], whatever the generation before scored. It learns nothing; it is
// the floor an optimizer has to clear (the GA, NLopt) at the same number of evaluations, and
// what the paper's Fig. 6-9 curves would look like if evolution did nothing but keep the best.
//
// Individual i of generation g is model::RandomController drawn from
// Rng(DeriveSeed({seed, population, g, i, kStreamBreed})): generation 0 is the controller GA's
// generation 0 bit for bit, so the two start from the same individuals. Generational (told a
// whole generation at once); its best so far is the GenerationalOptimizer's. Nothing but the
// common state is saved: every draw follows from the seed.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "model/controller.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {

struct RandomSearchOptions : RunShape {
  int population_size = 60;  // genomes per generation, the controller GA's (Table II)
  int hidden_size = model::kDefaultHiddenSize;
  double weight_bound = 2.0;  // the controller GA's initial box
  absl::Status Validate() const;  // messages name the spec fields (random_search.population_size)
};

class RandomSearch final : public GenerationalOptimizer {
 public:
  static absl::StatusOr<std::unique_ptr<RandomSearch>> Create(const RandomSearchOptions& options);
  const RandomSearchOptions& options() const { return options_; }

 private:
  explicit RandomSearch(const RandomSearchOptions& options);
  std::vector<v1::Genome> Breed(const std::vector<Slot>& completed, int next_generation) override;
  std::vector<v1::Genome> Draw(int generation) const;

  RandomSearchOptions options_;
};

}  // namespace coevo::opt
