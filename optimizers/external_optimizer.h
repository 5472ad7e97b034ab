// An external population's optimizer: the genomes of each generation come from a client (the
// service's Propose), not from the server. It proposes nothing itself; Ask hands out the genomes
// proposed for the current generation (none until they arrive), and Tell records each
// individual's credited fitness, which a client reads back (completed()) to tell its own
// optimizer (Optuna, NLopt, ...) before it proposes the next generation. docs/OPTIMIZERS.md,
// "External populations", has the same description with the reasons.
//
// A generation is `population_size` slots. Propose(generation, first_index, genomes) places
// genomes[i] at slot first_index + i of `generation`, which must be the current one; a generation
// may be proposed whole or in pieces, in any order. It is idempotent: a genome proposed again at
// the same slot, identical after normalization (below), is a duplicate, also for the generation
// completed last (a client that repeats a proposal whose reply it lost). Refusals name the field:
//   INVALID_ARGUMENT     no genome; slots beyond the generation; a genome of the other
//                        population's kind, of the wrong length, with a value not finite or beyond
//                        the bound, or a motion sequence that is not valid on the robot
//                        ("genomes[3].controller.weights: expected 32 values, got 31");
//   FAILED_PRECONDITION  a generation that is not the current one ("generation: 1 is over ..."), a
//                        slot already proposed with a different genome (and "... is already full"
//                        once every slot is), or an optimizer that has stopped.
// A controller genome is normalized to the experiment's hidden size (0, the paper's 5, is taken
// where it is 5) and its weights; a motion sequence to its actions' four fields. Comparisons are
// of the normalized genomes' bytes, so a duplicate is the same genome bit for bit.
//
// It is generational (not sequential): a coordinator tells it a whole generation's credits once
// every pair of the generation is in. Determinism: it draws nothing, so the same proposals give
// the same run. SaveState() holds the proposals and the last completed generation.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "model/controller.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {

// Its RunShape's population is which genomes it takes (controllers or configurations).
struct ExternalOptions : RunShape {
  int population_size = 60;  // genomes per generation (the GAs' Table I and II population)
  // Controllers: genomes of hidden_size's weights (model::ControllerGenomeLength), each finite
  // and within [-weight_bound, weight_bound].
  int hidden_size = model::kDefaultHiddenSize;
  double weight_bound = 2.0;
  // Configurations: motion sequences of min_length..max_length actions, valid on a robot of
  // module_count modules (model::ValidateMotionSequence).
  int module_count = 0;
  int min_length = 1;
  int max_length = 32;
  // The spec message its fields are named after: "external_controllers", "external_configurations".
  std::string field() const;
  int genome_length() const;  // controllers: weights per genome; configurations: 0
  absl::Status Validate() const;
};

struct ProposeOutcome {
  int accepted = 0;    // genomes placed by this call
  int duplicates = 0;  // genomes already there, identical
};

// The last generation completed: every individual's genome and the credited result it was told.
struct CompletedGeneration {
  int generation = 0;
  std::vector<v1::Genome> genomes;
  std::vector<Result> results;  // results[i] is individual i's (its id, fitness, failed)
};

class ExternalOptimizer final : public GenerationalOptimizer {
 public:
  static absl::StatusOr<std::unique_ptr<ExternalOptimizer>> Create(const ExternalOptions& options);
  const ExternalOptions& options() const { return options_; }

  absl::StatusOr<ProposeOutcome> Propose(int generation, int first_index, absl::Span<const v1::Genome> genomes);
  // Slots of the current generation with no genome proposed yet (0 once stopped).
  int missing() const;
  const std::optional<CompletedGeneration>& completed() const { return completed_; }

  // `genome` checked against the options and normalized; INVALID_ARGUMENT names `field`
  // ("genomes[3]") and the part that is wrong.
  absl::StatusOr<v1::Genome> Normalize(const v1::Genome& genome, const std::string& field) const;

 private:
  explicit ExternalOptimizer(const ExternalOptions& options);
  void FillSlots(std::vector<Slot>& slots) override;
  std::vector<v1::Genome> Breed(const std::vector<Slot>& completed, int next_generation) override;
  void SaveExtra(v1::OptimizerState* state) const override;
  absl::Status RestoreExtra(const v1::OptimizerState& state) override;

  ExternalOptions options_;
  std::vector<std::optional<v1::Genome>> proposed_;  // per slot of the current generation
  std::optional<CompletedGeneration> completed_;
};

}  // namespace coevo::opt
