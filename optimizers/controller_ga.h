// The controller GA (paper, Table II and Fig. 4) over controller weight vectors of length L
// (model::ControllerGenomeLength; 32 for the paper's 5 hidden neurons). Population 60,
// 100 generations, mutation rate 1/L.
//
// The paper: "From each generation we select the best individual and after calculating its mean
// and standard deviation we generate a new population based on them and finally perform
// mutation on the new population". The reading implemented (docs/OPTIMIZERS.md says why):
//
// Generation 0: weights uniform in [-weight_bound, weight_bound] (model::RandomController),
// individual i drawn from Rng(DeriveSeed({seed, population, 0, i, kStreamBreed})).
//
// Generation g+1 from the complete generation g, over its individuals that did not fail:
//   1. best b = the fittest (ties to the lower index);
//   2. per gene j, sigma_j = the population standard deviation of gene j (around the gene's
//      mean over the population), at least min_stddev;
//   3. centre c = b (centre kBest, the default) or the per-gene population mean (kMean);
//   4. slots 0..elite_count-1 are the elite_count best, unchanged (elitism: the best is never
//      lost, so best-so-far never decreases);
//   5. slot i >= elite_count, with Rng(DeriveSeed({seed, population, g+1, i, kStreamBreed})):
//      x_j = clamp(c_j + sigma_j * N(0, 1), -weight_bound, weight_bound) for every gene, then
//      each gene, with probability mutation_rate (1/L by default), is redrawn uniformly in
//      [-weight_bound, weight_bound].
// With fewer than two individuals that did not fail, sigma_j is the initial spread
// weight_bound / sqrt(3); with none, generation g+1 is drawn like generation 0.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "model/controller.h"
#include "model/random.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {

enum class SamplingCentre { kBest, kMean };

struct ControllerGaOptions : RunShape {
  int population_size = 60;  // Table II
  int hidden_size = model::kDefaultHiddenSize;  // the paper's hidden layer (5)
  double mutation_rate = 0;  // 0 means 1 / genome length (Table II)
  double weight_bound = 2.0;  // initial weights uniform in [-w, w]; offspring kept inside
  SamplingCentre centre = SamplingCentre::kBest;
  double min_stddev = 0.01;  // floor on sigma_j, so that sampling never collapses to copies
  int elite_count = 1;
  absl::Status Validate() const;
  int genome_length() const;
  double effective_mutation_rate() const;
};

// The operators, exposed for tests. `rows` are weight vectors of equal length.
std::vector<double> PerGeneMean(const std::vector<std::vector<double>>& rows);
std::vector<double> PerGeneStddev(const std::vector<std::vector<double>>& rows);
std::vector<double> SampleAround(const std::vector<double>& centre,
                                 const std::vector<double>& stddev, double bound,
                                 model::Rng& rng);
void MutateUniform(std::vector<double>* genes, double rate, double bound, model::Rng& rng);
// The per-gene sigma that offspring are sampled with: PerGeneStddev of `valid` (the weights of the
// individuals that did not fail), the initial spread weight_bound / sqrt(3) when fewer than two,
// at least min_stddev. The joint GA samples with it too.
std::vector<double> SamplingStddev(const std::vector<std::vector<double>>& valid, const ControllerGaOptions& options);

class ControllerGa final : public GenerationalOptimizer {
 public:
  static absl::StatusOr<std::unique_ptr<ControllerGa>> Create(const ControllerGaOptions& options);
  const ControllerGaOptions& options() const { return options_; }

 private:
  explicit ControllerGa(const ControllerGaOptions& options);
  std::vector<v1::Genome> Breed(const std::vector<Slot>& completed, int next_generation) override;
  model::Rng IndividualRng(int generation, int index) const;
  v1::Genome RandomIndividual(int generation, int index) const;
  v1::Genome MakeGenome(std::vector<double> weights) const;

  ControllerGaOptions options_;
};

}  // namespace coevo::opt
