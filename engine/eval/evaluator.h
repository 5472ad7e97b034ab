// The one interface between the optimizers and the engine: (motion sequence, controller) pairs
// in, evaluations out. Nothing outside engine/eval may assume that an evaluation runs in this
// process; a cluster backend implements the same interface.
//
// The back end is chosen in one place, an EvaluatorFactory, which every user of evaluations (the
// registry, local runs, the physics check, the CLI) takes in its options. This library links no
// back end: the programs (the CLI, Server::Start, the worker) and the libraries that run physics
// themselves (local runs, the physics check) default to DefaultEvaluatorFactory()
// (eval/local_evaluator.h: in this process, in the engine the params name). A new back end is its own files (an Evaluator, its factory and its
// EvaluatorBackendInfo, below) and its coevo_evaluator_backend call in engine/eval/CMakeLists.txt.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/motion.h"
#include "model/robot.h"

namespace coevo::eval {

// The largest distance, either way, that a result may carry: 10 km (1e6 cm). No module robot
// covers that in a run (a spider17 gait covers tens of centimetres in 10 s, a fall or a push by
// the solver metres at most; 100 control steps at the servos' top speed cannot take a 20-module
// chain 10 km), so a larger one is a simulation gone wrong: the back ends mark it failed
// (failure_reason "distance_beyond_bound"), the service refuses a Tell beyond it, and every
// statistic over a generation stays finite.
inline constexpr double kMaxDistanceCm = 1e6;

class Evaluator {
 public:
  virtual ~Evaluator() = default;
  // Result i belongs to pair i. An invalid genome fails the whole batch with INVALID_ARGUMENT
  // naming pairs[i] and the field; a simulation that fails is a result with `failed` set.
  // Bit-identical results for the same pairs whatever the back end's threads or ranks.
  virtual absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(
      const std::vector<v1::EvaluationPair>& pairs) = 0;
};

struct EvaluatorOptions {
  int max_threads = 0;  // 0: all cores
  model::ReconfigurationOptions reconfiguration;
  // Not owned; outlives the evaluator's calls. Once true, a batch in progress ends early with
  // CANCELLED: pairs not started are not simulated and running ones stop within a physics step
  // (the in-process evaluator). A back end that cannot stop a batch (MPI) finishes it.
  const std::atomic<bool>* stop = nullptr;
};

// Makes an evaluator of pairs on `base` under `params`. A factory resolves `params` (unset
// fields take their defaults) and validates them and the robot: INVALID_ARGUMENT names the field.
using EvaluatorFactory = std::function<absl::StatusOr<std::unique_ptr<Evaluator>>(
    const model::Robot& base, const v1::SimulationParams& params, const EvaluatorOptions& options)>;

// A back end as `--evaluator NAME` offers it (clients/cli). Each back end's own files define the
// function that gives its row (LocalBackend(), MpiBackend()); its library's
// `coevo_evaluator_backend(...)` call (cmake/CoevoTables.cmake) adds it to the programs' table.
struct EvaluatorBackendInfo {
  const char* name;
  const char* description;  // --evaluator's help
  EvaluatorFactory (*factory)();
  // Why it cannot be used in this process, if it cannot, checked when the flag is read (before any
  // work is done or any file written). Null: always usable.
  absl::Status (*usable)() = nullptr;
};

// Calls `factory`: an empty one, one that throws or one that returns null is an error, never a crash.
absl::StatusOr<std::unique_ptr<Evaluator>> MakeEvaluator(const EvaluatorFactory& factory, const model::Robot& base,
                                                         const v1::SimulationParams& params,
                                                         const EvaluatorOptions& options);

}  // namespace coevo::eval
