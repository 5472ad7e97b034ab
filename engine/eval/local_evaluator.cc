#include "eval/local_evaluator.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "model/controller.h"
#include "sim/params.h"

namespace coevo::eval {
namespace {

absl::Status Prefixed(const absl::Status& s, size_t index) {
  return absl::Status(s.code(), absl::StrCat("pairs[", index, "].", s.message()));
}

}  // namespace

absl::Status ValidatePair(const model::Robot& base, const v1::EvaluationPair& pair,
                          const model::ReconfigurationOptions& reconfiguration) {
  if (auto s = model::ValidateMotionSequence(pair.motions(), base.module_count(), reconfiguration);
      !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("motions.", s.message()));
  }
  return model::Controller::Create(pair.controller()).status();
}

absl::StatusOr<v1::Evaluation> EvaluatePair(const model::Robot& base, const v1::EvaluationPair& pair,
                                            const v1::SimulationParams& params,
                                            const model::ReconfigurationOptions& reconfiguration,
                                            v1::Trajectory* trajectory, const std::atomic<bool>* stop) {
  auto controller = model::Controller::Create(pair.controller());
  if (!controller.ok()) return controller.status();
  auto reconfigured = model::ApplyMotionSequence(base, pair.motions(), reconfiguration);
  if (!reconfigured.ok()) {
    return absl::Status(reconfigured.status().code(),
                        absl::StrCat("motions.", reconfigured.status().message()));
  }
  sim::NeuralPolicy policy(*controller);
  v1::Evaluation eval = sim::Rollout(reconfigured->robot, reconfigured->pose, policy, params, trajectory, {}, stop);
  if (params.robust_samples() > 1) {
    // Robust fitness: the mean distance over the samples; a failure under any sample fails the
    // pair (a gait that breaks under a 10% change of the physics is not a sound one).
    double sum = eval.distance_cm(), net = eval.net_distance_cm(), second_half = eval.second_half_distance_cm();
    eval.add_sample_distances_cm(eval.distance_cm());
    for (int k = 1; k < static_cast<int>(params.robust_samples()); ++k) {
      const v1::Evaluation sample = sim::Rollout(reconfigured->robot, reconfigured->pose, policy,
                                                 sim::RobustSampleParams(params, k), nullptr, {}, stop);
      sum += sample.distance_cm();
      net += sample.net_distance_cm();
      second_half += sample.second_half_distance_cm();
      eval.add_sample_distances_cm(sample.distance_cm());
      eval.set_peak_contact_impulse(std::max(eval.peak_contact_impulse(), sample.peak_contact_impulse()));
      eval.set_simulated_s(eval.simulated_s() + sample.simulated_s());
      if (sample.failed() && !eval.failed()) {
        eval.set_failed(true);
        eval.set_failure_reason(absl::StrCat("robust sample ", k, ": ", sample.failure_reason()));
      }
    }
    const double n = params.robust_samples();
    eval.set_distance_cm(eval.failed() ? 0.0 : sum / n);
    eval.set_net_distance_cm(eval.failed() ? 0.0 : net / n);
    eval.set_second_half_distance_cm(eval.failed() ? 0.0 : second_half / n);
  }
  if (!eval.failed() && std::abs(eval.distance_cm()) > kMaxDistanceCm) {
    eval.set_failure_reason(absl::StrCat("distance_beyond_bound: ", eval.distance_cm(), " cm is beyond ",
                                         kMaxDistanceCm, " cm"));
    eval.set_failed(true);
    eval.set_distance_cm(0);
    eval.set_net_distance_cm(0);
    eval.set_second_half_distance_cm(0);
  }
  eval.set_actions_applied(reconfigured->applied);
  eval.set_actions_skipped(reconfigured->skipped);
  for (auto& outcome : reconfigured->outcomes) *eval.add_action_outcomes() = std::move(outcome);
  if (trajectory != nullptr) *trajectory->mutable_evaluation() = eval;
  return eval;
}

absl::StatusOr<std::unique_ptr<LocalEvaluator>> LocalEvaluator::Create(
    model::Robot base, const v1::SimulationParams& params, EvaluatorOptions options) {
  v1::SimulationParams resolved = sim::ResolveParams(params);
  if (auto s = sim::ValidateParams(resolved); !s.ok()) return s;
  if (auto s = model::ValidateRobot(base); !s.ok()) return s;
  if (options.max_threads < 0) {
    return absl::InvalidArgumentError(absl::StrCat("threads: ", options.max_threads, " must not be negative"));
  }
  return std::unique_ptr<LocalEvaluator>(
      new LocalEvaluator(std::move(base), std::move(resolved), options));
}

LocalEvaluator::LocalEvaluator(model::Robot base, v1::SimulationParams params, EvaluatorOptions options)
    : base_(std::move(base)), params_(std::move(params)), options_(options) {}

absl::StatusOr<std::vector<v1::Evaluation>> LocalEvaluator::Evaluate(
    const std::vector<v1::EvaluationPair>& pairs) {
  // Validate everything first so that a bad genome costs no simulation and fails the batch whole.
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (auto s = ValidatePair(base_, pairs[i], options_.reconfiguration); !s.ok()) return Prefixed(s, i);
  }
  std::vector<v1::Evaluation> results(pairs.size());
  std::vector<absl::Status> errors(pairs.size());
  auto stopped = [this] { return options_.stop != nullptr && options_.stop->load(std::memory_order_relaxed); };
  auto work = [&] {
    // One task per pair (simple_partitioner, grain 1): pairs cost from milliseconds to a second,
    // and a thread must never sit idle at the end of a batch while another runs a chunk of them.
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, pairs.size(), 1),
        [&](const auto& range) {
          for (size_t i = range.begin(); i != range.end(); ++i) {
            if (stopped()) return;  // the batch is cancelled: nothing more starts
            auto eval = EvaluatePair(base_, pairs[i], params_, options_.reconfiguration, nullptr, options_.stop);
            if (eval.ok()) {
              results[i] = *std::move(eval);
            } else {
              errors[i] = eval.status();
            }
          }
        },
        tbb::simple_partitioner());
  };
  if (options_.max_threads > 0) {
    tbb::task_arena arena(options_.max_threads);
    arena.execute(work);
  } else {
    work();
  }
  if (stopped()) return absl::CancelledError("the evaluation was stopped");
  for (size_t i = 0; i < errors.size(); ++i) {
    if (!errors[i].ok()) return Prefixed(errors[i], i);
  }
  return results;
}


EvaluatorBackendInfo LocalBackend() {
  return {"local", "this process, on --threads threads, in the engine params.engine names", &DefaultEvaluatorFactory};
}

EvaluatorFactory DefaultEvaluatorFactory() {
  return [](const model::Robot& base, const v1::SimulationParams& params,
            const EvaluatorOptions& options) -> absl::StatusOr<std::unique_ptr<Evaluator>> {
    auto evaluator = LocalEvaluator::Create(base, params, options);
    if (!evaluator.ok()) return evaluator.status();
    return std::unique_ptr<Evaluator>(*std::move(evaluator));
  };
}

}  // namespace coevo::eval
