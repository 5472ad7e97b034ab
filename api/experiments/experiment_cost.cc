#include "api/experiments/experiment_cost.h"

#include <algorithm>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "model/controller.h"
#include "optimizers/controller_optimizers.h"

namespace coevo::api {
namespace {

// Calibration (bench/experiment_memory_bench.cc; docs/SERVICE.md, "Limits"): the peak resident
// memory of a registry holding one experiment through its first generation boundaries. A
// controller genome is held about 4 times per pair (the co-evolution's task, the lease pool, the
// reply, the checkpoint) and about 8 times per member of its population (the optimizer's
// population and candidates, the saved state, its serialized bytes); pop 1000 x 2 at hidden size
// 256 peaked at 188 MiB, the same in controllers mode at 142 MiB, for estimates of 238 and 158.
// Motion sequences are counted at their longest (max_length): they start shorter and only grow
// over generations.
constexpr std::uint64_t kFixedBytes = 256 << 10;  // the experiment, its robot and physics, its store record
constexpr std::uint64_t kPairCopies = 4;
constexpr std::uint64_t kMemberCopies = 8;
constexpr std::uint64_t kPairOverhead = 512;      // messages, candidate, lease, a told pair's evaluation
constexpr std::uint64_t kActionBytes = 56;        // one action of a motion sequence (a message)
constexpr std::uint64_t kWeightBytes = 8;         // one controller weight
// Kept per tell for the whole run (the tells of ended generations, 8 bytes each in a vector that
// may be twice as long, and the history): 700000 tells took 23 MiB, 34 bytes a tell.
constexpr std::uint64_t kPerEvaluation = 40;
constexpr std::uint64_t kPerNloptEvaluation = 32;  // NLopt's replay log: a value and a fingerprint
// NLopt's own population. CRS (the default, GN_CRS2_LM) keeps 10 (n + 1) points of n + 1 values
// by default (hidden size 256: 190 MiB measured, 190 estimated); every other algorithm is counted
// as ISRES, whose default is 20 (n + 1) points of a position and a step size each (2 (n + 1)
// values), which also covers the O(n^2) local methods (BOBYQA, COBYLA).
// The store (SqliteStore): a tell's row with its two index entries, keyed by the experiment's id,
// measured at 120-180 bytes; the record's fixed part holds the spec (at most 64 KiB).
constexpr std::uint64_t kStoredPerEvaluation = 256;
constexpr std::uint64_t kStoredFixedBytes = 128 << 10;
constexpr std::uint64_t kStoredCheckpointCopies = 3;  // the row, the write-ahead log, a page split
constexpr std::uint64_t kCrsPointsPerDimension = 10;
constexpr std::uint64_t kOtherPointsPerDimension = 20;

}  // namespace

ExperimentCost EstimateExperimentCost(const v1::ExperimentSpec& s) {
  ExperimentCost cost;
  const bool coevolution = s.mode() != v1::MODE_CONTROLLERS;
  const bool nlopt = s.controller_optimizer() == v1::CONTROLLER_OPTIMIZER_NLOPT;
  const bool external_configurations =
      coevolution && s.configuration_optimizer() == v1::CONFIGURATION_OPTIMIZER_EXTERNAL;
  const std::uint64_t configurations = !coevolution              ? 0
                                       : external_configurations ? s.external_configurations().population_size()
                                                                 : s.configuration_ga().population_size();
  // The controller population as its optimizer's row counts it (every row: the GA, NLopt, random
  // search, an external population, one added later), under the field the row names.
  const auto row = opt::FindControllerOptimizer(s.controller_optimizer());
  const bool by_row = row.ok() && (*row)->population != nullptr;
  const std::uint64_t controllers = by_row ? (*row)->population(s) : s.controller_ga().population_size();
  const std::string controllers_field = by_row ? (*row)->population_field : "controller_ga.population_size";
  const std::uint64_t per_individual =
      coevolution && s.collaborators() == v1::COLLABORATORS_BEST_AND_RANDOM ? 2 : 1;
  // The joint GA evaluates pair i (motion sequence i, controller i) once: one pair an index.
  cost.pairs_per_generation =
      s.mode() == v1::MODE_JOINT ? controllers : (configurations + controllers) * per_individual;
  cost.genome_length = static_cast<std::uint64_t>(model::ControllerGenomeLength(static_cast<int>(s.hidden_size())));
  const std::uint64_t controller_bytes = cost.genome_length * kWeightBytes;
  const std::uint64_t max_length =
      external_configurations ? s.external_configurations().max_length() : s.configuration_ga().max_length();
  const std::uint64_t sequence_bytes = coevolution ? max_length * kActionBytes : 0;

  // The whole run: its generations, or its evaluation budget if that ends it first.
  const std::uint64_t by_generations =
      s.generations() > 0 ? static_cast<std::uint64_t>(s.generations()) * cost.pairs_per_generation : 0;
  cost.evaluations = by_generations == 0 ? s.evaluations()
                     : s.evaluations() == 0 ? by_generations
                                            : std::min<std::uint64_t>(by_generations, s.evaluations());
  std::uint64_t values_per_point = 0;
  if (nlopt) {
    const bool crs = absl::StartsWith(absl::AsciiStrToUpper(s.nlopt().algorithm()), "GN_CRS");
    const std::uint64_t dimension = cost.genome_length + 1;
    const std::uint64_t per_instance =
        s.nlopt().nlopt_population() > 0 ? s.nlopt().nlopt_population()
                                         : (crs ? kCrsPointsPerDimension : kOtherPointsPerDimension) * dimension;
    cost.nlopt_points = per_instance * s.nlopt().instances();
    values_per_point = (crs ? 1 : 2) * dimension;
  }

  cost.bytes = kFixedBytes +
               cost.pairs_per_generation * (kPairOverhead + kPairCopies * (controller_bytes + sequence_bytes)) +
               kMemberCopies * (configurations * sequence_bytes + controllers * controller_bytes) +
               cost.nlopt_points * values_per_point * kWeightBytes +
               cost.evaluations * (kPerEvaluation + (nlopt ? kPerNloptEvaluation : 0));

  // A checkpoint holds the generation's pairs and both populations, once each.
  const std::uint64_t checkpoint_bytes =
      cost.pairs_per_generation * (kPairOverhead + controller_bytes + sequence_bytes) +
      configurations * sequence_bytes + controllers * controller_bytes +
      cost.nlopt_points * values_per_point * kWeightBytes;
  cost.stored_bytes = kStoredFixedBytes + kStoredCheckpointCopies * checkpoint_bytes +
                      cost.evaluations * kStoredPerEvaluation;
  std::vector<std::string> fields;
  if (external_configurations) {
    fields.push_back(absl::StrCat("external_configurations.population_size ", configurations));
    fields.push_back(absl::StrCat("external_configurations.max_length ", max_length));
  } else if (coevolution) {
    fields.push_back(absl::StrCat("configuration_ga.population_size ", s.configuration_ga().population_size()));
    fields.push_back(absl::StrCat("configuration_ga.max_length ", s.configuration_ga().max_length()));
  }
  if (nlopt) {
    fields.push_back(absl::StrCat("nlopt.generation_size ", s.nlopt().generation_size()));
    fields.push_back(absl::StrCat("nlopt.instances ", s.nlopt().instances()));
    fields.push_back(absl::StrCat("nlopt.nlopt_population ", s.nlopt().nlopt_population(),
                                  s.nlopt().nlopt_population() == 0 ? " (NLopt's own: 10 or 20 per weight)" : ""));
    fields.push_back(absl::StrCat("nlopt.algorithm ", s.nlopt().algorithm()));
  } else {
    fields.push_back(absl::StrCat(controllers_field, " ", controllers));
  }
  fields.push_back(absl::StrCat("hidden_size ", s.hidden_size()));
  if (per_individual > 1) fields.push_back("collaborators COLLABORATORS_BEST_AND_RANDOM");
  fields.push_back(absl::StrCat("generations ", s.generations()));
  if (s.evaluations() > 0) fields.push_back(absl::StrCat("evaluations ", s.evaluations()));
  for (const auto& f : fields) absl::StrAppend(&cost.fields, cost.fields.empty() ? "" : ", ", f);
  return cost;
}

}  // namespace coevo::api
