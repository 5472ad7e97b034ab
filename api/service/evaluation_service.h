// Stateless evaluations (the Evaluate RPC): pairs on a built-in robot or a given configuration,
// or on an experiment's robot and physics, simulated on the engine's own threads (an Executor),
// never on the caller's. Knows the back end only through its EvaluatorFactory.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "api/experiments/experiment_spec.h"
#include "api/service/executor.h"
#include "coevo/v1/service.pb.h"
#include "eval/evaluator.h"

namespace coevo::api {

struct EvaluationServiceOptions {
  int threads = 0;                   // evaluation threads per request; 0 = all cores
  int workers = 2;                   // concurrent requests
  int max_pairs_per_request = 4096;
  SpecLimits limits;                 // modules and control steps of a request
  eval::EvaluatorFactory evaluators;  // the back end (the registry passes its own)
  const ThreadSource* thread_source = StdThreads();  // where its workers run (api/service/threads.h)
};

class EvaluationService {
 public:
  explicit EvaluationService(const EvaluationServiceOptions& options);

  // True once the caller no longer wants the result (its call was cancelled or its deadline
  // passed): polled while the request waits or simulates, it stops the simulations (CANCELLED).
  using Cancelled = std::function<bool()>;

  // `request` names no experiment: its robot (or configuration) and physics, validated here;
  // the message names the field.
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request,
                                                       const Cancelled& cancelled = {});
  // The pairs of `request` on `robot` under `physics` (an experiment's, already valid).
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request, const model::Robot& robot,
                                                       const v1::SimulationParams& physics,
                                                       const Cancelled& cancelled = {});
  // From now on, requests are refused (UNAVAILABLE) once checked, instead of simulated.
  void Shutdown() { shutting_down_.store(true); }
  // The pair count against the limits (also checked by both Evaluates).
  absl::Status CheckCount(const v1::EvaluateRequest& request) const;

 private:
  // Makes the evaluator with a stop flag of its own and runs the request on the executor.
  absl::StatusOr<std::vector<v1::Evaluation>> Run(const model::Robot& robot, const v1::SimulationParams& physics,
                                                  const v1::EvaluateRequest& request, const Cancelled& cancelled,
                                                  const std::string& prefix);
  EvaluationServiceOptions options_;
  std::atomic<bool> shutting_down_{false};
  Executor executor_;
};

}  // namespace coevo::api
