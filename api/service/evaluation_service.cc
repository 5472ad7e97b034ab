#include "api/service/evaluation_service.h"

#include <chrono>
#include <future>

#include "absl/strings/str_cat.h"
#include "sim/params.h"

namespace coevo::api {
namespace {

// How often a waiting request looks whether its caller went away.
constexpr auto kPoll = std::chrono::milliseconds(20);

}  // namespace

EvaluationService::EvaluationService(const EvaluationServiceOptions& options)
    : options_(options), executor_(options.workers, options.thread_source) {}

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
                                                                        const v1::SimulationParams& physics,
                                                                        const Cancelled& cancelled) {
  if (auto s = CheckCount(request); !s.ok()) return s;
  return Run(robot, physics, request, cancelled, "");
}

absl::StatusOr<std::vector<v1::Evaluation>> EvaluationService::Evaluate(const v1::EvaluateRequest& request,
                                                                        const Cancelled& cancelled) {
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
  return Run(*robot, physics, request, cancelled, "physics: ");
}

absl::StatusOr<std::vector<v1::Evaluation>> EvaluationService::Run(const model::Robot& robot,
                                                                   const v1::SimulationParams& physics,
                                                                   const v1::EvaluateRequest& request,
                                                                   const Cancelled& cancelled,
                                                                   const std::string& prefix) {
  // The flag the simulations poll: set once the caller goes away. Shared with the job, which may
  // outlive this call by the physics step in progress.
  auto stop = std::make_shared<std::atomic<bool>>(false);
  eval::EvaluatorOptions options;
  options.max_threads = options_.threads;
  options.stop = stop.get();
  auto created = eval::MakeEvaluator(options_.evaluators, robot, physics, options);
  if (!created.ok()) return absl::Status(created.status().code(), absl::StrCat(prefix, created.status().message()));
  std::shared_ptr<eval::Evaluator> evaluator = *std::move(created);
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  std::vector<v1::EvaluationPair> pairs(request.pairs().begin(), request.pairs().end());
  auto future = executor_.Submit([evaluator, stop, pairs = std::move(pairs)] {
    if (stop->load()) return absl::StatusOr<std::vector<v1::Evaluation>>(absl::CancelledError("cancelled"));
    return evaluator->Evaluate(pairs);
  });
  while (future.wait_for(kPoll) != std::future_status::ready) {
    if (cancelled && cancelled()) stop->store(true);
  }
  absl::StatusOr<std::vector<v1::Evaluation>> result = future.get();
  if (stop->load()) {
    return absl::CancelledError(
        "the call was cancelled or its deadline passed: its simulations were stopped");
  }
  return result;
}

}  // namespace coevo::api
