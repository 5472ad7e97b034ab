// Evaluates pairs in this process, in the engine the params name, in parallel with oneTBB: one
// task and one fresh world per pair, results written by index, so that the output is
// bit-identical for any thread count.
#pragma once

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "eval/evaluator.h"
#include "model/motion.h"
#include "model/robot.h"
#include "sim/rollout.h"

namespace coevo::eval {

// Evaluates one pair on the calling thread. `params` must be resolved and valid. `stop`: see
// sim::Rollout (a stopped evaluation is failed with reason "stopped").
absl::StatusOr<v1::Evaluation> EvaluatePair(const model::Robot& base, const v1::EvaluationPair& pair,
                                            const v1::SimulationParams& params,
                                            const model::ReconfigurationOptions& reconfiguration = {},
                                            v1::Trajectory* trajectory = nullptr,
                                            const std::atomic<bool>* stop = nullptr);

// Checks a pair's genomes against the base robot without simulating it.
absl::Status ValidatePair(const model::Robot& base, const v1::EvaluationPair& pair,
                          const model::ReconfigurationOptions& reconfiguration = {});

// In this process, oneTBB-parallel (LocalEvaluator), in whichever engine params.engine names: the
// default back end of the programs and of local runs.
EvaluatorFactory DefaultEvaluatorFactory();

// `--evaluator local`: DefaultEvaluatorFactory(), in this process on --threads.
EvaluatorBackendInfo LocalBackend();

class LocalEvaluator : public Evaluator {
 public:
  // Resolves and validates `params`; INVALID_ARGUMENT names the field.
  static absl::StatusOr<std::unique_ptr<LocalEvaluator>> Create(model::Robot base,
                                                                 const v1::SimulationParams& params,
                                                                 EvaluatorOptions options = {});
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(
      const std::vector<v1::EvaluationPair>& pairs) override;
  const v1::SimulationParams& params() const { return params_; }
  const model::Robot& base() const { return base_; }

 private:
  LocalEvaluator(model::Robot base, v1::SimulationParams params, EvaluatorOptions options);
  model::Robot base_;
  v1::SimulationParams params_;
  EvaluatorOptions options_;
};

}  // namespace coevo::eval
