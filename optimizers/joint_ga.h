// One GA over the joint genome (motion sequence, controller): the ablation that separates the
// search space from the method. Co-evolution searches both parts in two populations that meet
// through collaborators; this GA searches the same two parts as one individual, bred as one, with
// the two GAs' own operators on each part. Co-evolution that beats it gains from being
// cooperative, not merely from searching the pose as well (docs/OPTIMIZERS.md, "The joint GA").
//
// A generation is N pairs (N = configuration.population_size, which must equal
// controllers.population_size); pair i is evaluated once and its distance is its fitness.
//
// Generation 0: pair i's motion sequence is the configuration GA's individual i of generation 0
// and its controller the controller GA's (the same seeds), so that a joint run starts where a
// co-evolution run of the same seed does.
//
// Generation g+1 from the complete generation g, ranked best first (failed last, ties to the
// lower index):
//   - slots 0..E-1 are the E = round(configuration.elite_fraction * N) best pairs, unchanged;
//   - slot i >= E is a child drawn with Rng(DeriveSeed({seed, kJointPopulationTag, g+1, i,
//     kStreamBreed})):
//       two parents a, b, each the winner of a tournament of configuration.tournament_size pairs;
//       motion sequence: the configuration GA's crossover of a's and b's, then its mutation;
//       controller: a's weights sampled around as the controller GA samples around its best
//         (x_j = clamp(a_j + sigma_j N(0, 1), -w, w), sigma_j the per-gene standard deviation of
//         the generation's pairs that did not fail, at least controllers.min_stddev), then its
//         uniform mutation at controllers' rate (1 / genome length by default).
//     The controller follows the first parent, as the motion sequence's head does, so a child
//     keeps the pairing that made its parent fit.
// With fewer than two pairs that did not fail, sigma_j is the initial spread w / sqrt(3). With
// fewer than E that did not fail, only those are kept (a failed pair copied unchanged would fail
// again); with none, generation g+1 is drawn as generation 0 is, from its own generation's seeds.
// The controller GA's elite_count and centre do not apply.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "coevo/v1/optimizer.pb.h"
#include "optimizers/configuration_ga.h"
#include "optimizers/controller_ga.h"

namespace coevo::opt {

// The population value of the joint GA's breeding seeds: neither population's, so that its draws
// never repeat the configuration or the controller GA's.
inline constexpr std::uint64_t kJointPopulationTag = 3;

struct JointGaOptions {
  ConfigurationGaOptions configuration;  // seed, population size and the motion operators
  ControllerGaOptions controllers;       // the weight operators; its population size must be equal
  absl::Status Validate() const;
};

struct JointIndividual {
  v1::MotionSequence motions;
  v1::ControllerGenome controller;
};

// Pair i of generation 0.
std::vector<JointIndividual> JointFirstGeneration(const JointGaOptions& options);

struct JointGeneration {
  std::vector<JointIndividual> pairs;
  // kept_from[i]: the index in the generation bred from of the pair that slot i keeps unchanged
  // (an elite), else -1. The physics is deterministic, so a kept pair's distance is known: the
  // coordinator carries it instead of evaluating the pair again.
  std::vector<int> kept_from;
};

// Generation `next_generation` from the complete generation before it: `fitness[i]` and
// `failed[i]` are pair i's.
JointGeneration JointBreed(const JointGaOptions& options, const std::vector<JointIndividual>& completed,
                           const std::vector<double>& fitness, const std::vector<bool>& failed, int next_generation);

}  // namespace coevo::opt
