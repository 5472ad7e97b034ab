// The one interface between the optimizers and the engine: (motion sequence, controller) pairs
// in, evaluations out. Nothing outside engine/eval may assume that an evaluation runs in this
// process; a cluster backend implements the same interface.
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"

namespace coevo::eval {

class Evaluator {
 public:
  virtual ~Evaluator() = default;
  // Result i belongs to pair i. An invalid genome fails the whole batch with INVALID_ARGUMENT
  // naming pairs[i] and the field; a simulation that fails is a result with `failed` set.
  virtual absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(
      const std::vector<v1::EvaluationPair>& pairs) = 0;
};

}  // namespace coevo::eval
