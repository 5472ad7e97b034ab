#include "api/evaluation_service.h"

#include "absl/strings/str_cat.h"
#include "sim/params.h"

namespace coevo::api {

EvaluationService::EvaluationService(const EvaluationServiceOptions& options)
    : options_(options), executor_(options.workers) {}

absl::Status EvaluationService::CheckCount(const v1::EvaluateRequest& request) const {
  if (request.pairs_size() == 0) return absl::InvalidArgumentError("pairs: at least one pair is needed");
  if (request.pairs_size() > options_.max_pairs_per_request) {
    return absl::ResourceExhaustedError(absl::StrCat("pairs: ", request.pairs_size(), " is more than the limit of ",
                                                     options_.max_pairs_per_request));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<v1::Evaluation>> EvaluationService::Evaluate(const v1::EvaluateRequest& request,
                                                                        const model::Robot& robot,
                                                                        const v1::SimulationParams& physics) {
  if (auto s = CheckCount(request); !s.ok()) return s;
  eval::EvaluatorOptions options;
  options.max_threads = options_.threads;
  auto created = eval::MakeEvaluator(options_.evaluators, robot, physics, options);
  if (!created.ok()) return created.status();
  return Run(std::move(*created), request);
}

absl::StatusOr<std::vector<v1::Evaluation>> EvaluationService::Evaluate(const v1::EvaluateRequest& request) {
  if (auto s = CheckCount(request); !s.ok()) return s;
  if (request.robot().size() > static_cast<std::size_t>(options_.limits.max_identifier_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat("robot: ", request.robot().size(),
                                                     " bytes is more than the limit of ",
                                                     options_.limits.max_identifier_bytes, " bytes"));
  }
  auto robot = ResolveRobot(request.robot(), request.has_configuration() ? &request.configuration() : nullptr,
                           options_.limits, "");
  if (!robot.ok()) return robot.status();
  const auto physics = sim::ResolveParams(request.physics());
  if (physics.control_steps() > static_cast<uint32_t>(options_.limits.max_control_steps)) {
    return absl::ResourceExhaustedError(absl::StrCat("physics.control_steps: ", physics.control_steps(),
                                                     " is more than the limit of ", options_.limits.max_control_steps));
  }
  eval::EvaluatorOptions options;
  options.max_threads = options_.threads;
  auto created = eval::MakeEvaluator(options_.evaluators, *robot, physics, options);
  if (!created.ok()) return absl::Status(created.status().code(), absl::StrCat("physics: ", created.status().message()));
  return Run(std::move(*created), request);
}

absl::StatusOr<std::vector<v1::Evaluation>> EvaluationService::Run(std::shared_ptr<eval::Evaluator> evaluator,
                                                                   const v1::EvaluateRequest& request) {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  std::vector<v1::EvaluationPair> pairs(request.pairs().begin(), request.pairs().end());
  auto future = executor_.Submit([evaluator, pairs = std::move(pairs)] { return evaluator->Evaluate(pairs); });
  return future.get();
}

}  // namespace coevo::api
