// Runs an experiment in this process (`coevo run`, `coevo paper`, `coevo compare`) and keeps its
// run directory consistent at every generation:
//   spec.json     the resolved spec, every default filled in (written first)
//   history.csv   a row per generation and population (rewritten after each generation)
//   best.json     the best pair so far with its evaluation (RunBest); when the run ends, also
//                 the pair re-simulated at the finer check physics and the share it keeps
//   summary.json  stop reason, counts, best distance, timings (RunSummary)
//   checkpoint.binpb  the co-evolution's whole state (CoevolutionState, binary) after every
//                 generation, from which `resume` continues an interrupted run
// Every file is replaced atomically, so a reader (or a Ctrl-C) never sees half a file. The same
// spec and seed give the same spec.json, history.csv and best.json byte for byte, whatever the
// thread count; only summary.json's timings differ.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "api/experiments/experiment_spec.h"
#include "coevo/v1/experiment.pb.h"
#include "eval/local_evaluator.h"  // DefaultEvaluatorFactory(), the default back end
#include "eval/evaluator.h"
#include "optimizers/coevolution.h"

namespace coevo::api {

struct LocalRunOptions {
  std::string out_dir;  // empty: write nothing
  int threads = 0;      // 0: all cores
  // After every generation and population row, with the row and the run so far.
  std::function<void(const opt::GenerationStats&, const v1::RunSummary&)> on_row;
  const std::atomic<bool>* cancel = nullptr;  // checked between batches
  eval::EvaluatorFactory evaluators = eval::DefaultEvaluatorFactory();  // the back end
  // Continue the run in out_dir from its checkpoint (from the start if it has none): the spec
  // must be the one its spec.json holds, and the run ends with the files an uninterrupted run
  // writes (summary.json's timings aside). The temporary files a writer killed mid-write left
  // beside them (io::RemoveStaleTemporariesBeside) are removed first.
  bool resume = false;
};

inline constexpr char kCheckpointFile[] = "checkpoint.binpb";

struct LocalRunResult {
  v1::ExperimentSpec spec;  // resolved
  v1::RunSummary summary;
  std::vector<opt::GenerationStats> history;
  std::optional<opt::BestPair> best;
};

absl::StatusOr<LocalRunResult> RunLocally(const v1::ExperimentSpec& spec, const LocalRunOptions& options);

// The best pair's record for best.json, with the pair re-simulated at sim::CheckParams(physics)
// (resolved) and the share of its distance it keeps there.
absl::StatusOr<v1::RunBest> CheckBestPair(const model::Robot& base, const v1::SimulationParams& physics,
                                          const opt::BestPair& pair,
                                          const eval::EvaluatorFactory& evaluators = eval::DefaultEvaluatorFactory());

// CheckBestPair of the best pair of an experiment of `spec` (validated here), on its robot and
// physics. With `simulate_again`, its evaluation is first replaced by one simulated here at the
// spec's physics (a pair a client told carries only its distance).
absl::StatusOr<v1::RunBest> CheckRunBest(const v1::ExperimentSpec& spec, const v1::RunBest& best, bool simulate_again,
                                         const eval::EvaluatorFactory& evaluators = eval::DefaultEvaluatorFactory());

// Whether summary.json's run has ended: its stop reason is neither "running" nor "cancelled".
bool RunEnded(const v1::RunSummary& summary);

// A run in `dir` that ended (summary.json's stop reason neither running nor cancelled) but was
// stopped before its best pair was checked (killed between the last summary and the check, or a
// Ctrl-C in its last generation): the check made now, as the run would have made it, into
// best.json and summary.json. `spec` must be the run's (spec.json; INVALID_ARGUMENT otherwise).
// Returns whether it wrote anything (false: already checked, or no best pair); FAILED_PRECONDITION
// for a run that has not ended, DATA_LOSS for a best distance without its best.json.
absl::StatusOr<bool> CheckEndedRun(const v1::ExperimentSpec& spec, const std::string& dir,
                                   const eval::EvaluatorFactory& evaluators = eval::DefaultEvaluatorFactory());

// One pair on `base` at `physics` (resolved and valid), on one thread: e.g. a run's best pair in a
// second engine (sim::SecondEngineParams). INTERNAL when the evaluator returns no finite distance.
absl::StatusOr<v1::Evaluation> EvaluateOnePair(const model::Robot& base, const v1::SimulationParams& physics,
                                               const v1::EvaluationPair& pair,
                                               const eval::EvaluatorFactory& evaluators = eval::DefaultEvaluatorFactory());

// history.csv of these rows (io/history_csv.h).
std::string HistoryCsv(const std::vector<opt::GenerationStats>& history);

}  // namespace coevo::api
