// The configuration GA (paper, Table I): a generational GA over variable-length motion
// sequences. Population 60, 100 generations, mutation rate 15%, 40% of the population kept as
// elite. docs/OPTIMIZERS.md has the same description with the reasons.
//
// Generation 0: individual i is model::RandomMotionSequence (1..10 random actions) drawn from
// Rng(DeriveSeed({seed, population, 0, i, kStreamBreed})).
//
// Generation g+1 from the complete generation g, ranked best first (failed last, ties to the
// lower index):
//   - slots 0..E-1 are the E = round(elite_fraction * N) best, unchanged (24 of 60);
//   - slot i >= E is a child bred with Rng(DeriveSeed({seed, population, g+1, i, kStreamBreed})):
//       selection: two parents, each the winner of a tournament of `tournament_size` individuals
//         drawn uniformly with replacement from the whole generation;
//       crossover (probability crossover_rate, else the first parent is copied): one cut in each
//         parent, cut_a in [0, len_a] and cut_b in [0, len_b]; the child is a[0, cut_a) followed
//         by b[cut_b, len_b), so its length can differ from both parents'; it is cut at
//         max_length and padded with random actions to min_length;
//       mutation, per field: each action, with probability mutation_rate, gets exactly one of
//         its fields redrawn to a different value, the field chosen uniformly among code, module,
//         connector and (ROTATE only) angle; then, each with probability mutation_rate, one
//         random action is inserted at a uniform position (while shorter than max_length) and
//         one action at a uniform position is deleted (while longer than min_length).
// Angles are whole degrees, as model::RandomAction draws them; a CONNECT or DISCONNECT carries
// angle 0. Every genome produced passes model::ValidateMotionSequence.
#pragma once

#include <memory>
#include <optional>

#include "absl/status/statusor.h"
#include "model/random.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {

struct ConfigurationGaOptions : RunShape {
  ConfigurationGaOptions() { population = v1::POPULATION_CONFIGURATION; }
  int population_size = 60;      // Table I
  double mutation_rate = 0.15;   // Table I
  double elite_fraction = 0.40;  // Table I: 24 of 60 kept unchanged
  int tournament_size = 2;       // not in the paper: binary tournament
  double crossover_rate = 0.9;   // not in the paper
  int module_count = 0;          // modules of the base configuration; required
  model::RandomMotionOptions initial;  // lengths and code weights of random actions
  int min_length = 1;
  int max_length = 32;
  // Every generation drawn anew as generation 0 is, whatever the one before scored: random
  // configurations (CONFIGURATION_OPTIMIZER_RANDOM). Its state's kind is "configuration_random".
  bool draw_anew = false;
  absl::Status Validate() const;
};

// round(fraction * population): 24 for Table I's 60 and 40%.
int EliteCount(int population_size, double elite_fraction);

// The operators, exposed for tests. `fitness` of a failed individual is -infinity.
int TournamentSelect(const std::vector<double>& fitness, int tournament_size, model::Rng& rng);
// a[0, cut_a) followed by b[cut_b, len_b).
v1::MotionSequence OnePointCrossover(const v1::MotionSequence& a, const v1::MotionSequence& b,
                                     int cut_a, int cut_b);
v1::MotionSequence CrossoverMotions(const v1::MotionSequence& a, const v1::MotionSequence& b,
                                    const ConfigurationGaOptions& options, model::Rng& rng);
enum class ActionField { kCode, kModule, kConnector, kAngle };
// Redraws `field` to a value different from the current one (a no-op where the field has a
// single possible value, e.g. the module of a one-module robot or the angle of a CONNECT).
void MutateActionField(v1::Action* action, ActionField field, int module_count, model::Rng& rng);
void MutateMotions(v1::MotionSequence* motions, const ConfigurationGaOptions& options,
                   model::Rng& rng);

class ConfigurationGa final : public GenerationalOptimizer {
 public:
  static absl::StatusOr<std::unique_ptr<ConfigurationGa>> Create(
      const ConfigurationGaOptions& options);
  const ConfigurationGaOptions& options() const { return options_; }
  int elite_count() const { return elite_count_; }

 private:
  explicit ConfigurationGa(const ConfigurationGaOptions& options);
  std::vector<v1::Genome> Breed(const std::vector<Slot>& completed, int next_generation) override;
  model::Rng IndividualRng(int generation, int index) const;

  ConfigurationGaOptions options_;
  int elite_count_;
};

}  // namespace coevo::opt
