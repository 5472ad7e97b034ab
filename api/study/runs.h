// How a study's runs are made and read back: one run directory per run, reused when it holds a
// completed run of the same spec, resumed when it holds an interrupted one, so that a long study
// can be stopped, continued and spread over machines.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "api/study/design.h"
#include "api/study/run_files.h"
#include "api/study/tables.h"
#include "coevo/v1/experiment.pb.h"
#include "eval/evaluator.h"
#include "model/robot.h"

namespace coevo::study {

// Where and how a study's runs run.
struct Runner {
  eval::EvaluatorFactory evaluators;            // the back end of the runs and of re-simulations
  int threads = 0;                              // 0 = all cores
  const std::atomic<bool>* cancel = nullptr;    // set: the current run stops, its files kept
  std::function<void(const std::string&)> log;  // progress lines ("running DIR ..."); none: silent
  // Also simulate the measures (ReadRunMeasures) that the runs only read lack (--no-run, or an arm
  // or seed not run here): a committed study gains a measure added since without running a run.
  bool measure_read_runs = false;
  void Log(const std::string& line) const {
    if (log) log(line);
  }
  bool Cancelled() const { return cancel != nullptr && cancel->load(); }
};

// Makes `dir` unless it is there; PERMISSION_DENIED naming it otherwise.
absl::Status MakeDirectory(const std::string& dir);
// True when `dir` holds the results of a run that ended (not running, not cancelled).
bool Completed(const std::string& dir);
// OK when `dir` holds no spec.json or the one `spec` resolves to; FAILED_PRECONDITION naming the
// first difference otherwise (a study's directory reused with other flags, or after a default
// changed), so that a run is never counted under a spec it did not run.
absl::Status SameSpec(const v1::ExperimentSpec& spec, const std::string& dir);
// Runs `spec` into `dir` unless a completed run of the same spec is already there; returns its
// curve. CANCELLED when `runner.cancel` stopped it (its files kept for next time).
absl::StatusOr<RunCurve> RunOrReuse(const v1::ExperimentSpec& spec, const std::string& dir, const Runner& runner);

// The starting pose of an ablation arm's controllers, as a configuration: `base` after the best
// pair's motion sequence of the co-evolution run in `coevolution_dir` (NOT_FOUND while that run
// has no best pair), or after a random motion sequence drawn from `seed`.
absl::StatusOr<v1::Configuration> CoevolvedPose(const model::Robot& base, const std::string& coevolution_dir);
absl::StatusOr<v1::Configuration> RandomPose(const model::Robot& base, std::uint64_t seed);

// The measures of the run in `dir` beyond its fitness: the best pair's net and second-half distances
// (best.json), its distance in the second engine and turned about the vertical: from
// second_engine.json (turned.json) when that holds the evaluation at sim::SecondEngineParams(physics)
// (sim::TurnedParams(physics)), else simulated now with `evaluators` (unless `simulate` is false) and
// written there. A run written before a measure existed has none of it.
absl::StatusOr<RunMeasures> ReadRunMeasures(const std::string& dir, const model::Robot& base,
                                            const v1::SimulationParams& physics, bool simulate,
                                            const eval::EvaluatorFactory& evaluators);

// The line a study prints after each run it ran: `done` of the `total` runs this invocation runs,
// and the time the `evaluations_left` take at the pace of the runs done so far (`seconds_so_far`
// for `evaluations_so_far`): "  3 of 30 runs done; 54000 evaluations left, about 7.9 hours at
// 1.90 evaluations/s".
std::string StudyProgressLine(int done, int total, std::uint64_t evaluations_left, double seconds_so_far,
                              std::uint64_t evaluations_so_far);

// Makes `out`, each robot's directory under it and the study's own (unless `no_run`); NOT_FOUND when
// `no_run` and no robot's directory is there.
absl::Status PrepareStudyDirectories(const StudyOptions& f, const std::string& out, bool no_run);
// Every run of the study under `out`, robot by robot, seed by seed (the arms of each seed in turn,
// so that a study stopped part way has as many runs in every arm; an arm RunsArm leaves out is
// read as with `no_run`): run or reused, or with
// `no_run` only those completed (the others counted missing). After each run it runs, it logs
// StudyProgressLine for the runs it has left.
absl::StatusOr<std::vector<RobotResult>> CollectStudy(const StudyOptions& f, const std::string& out, bool no_run,
                                                      const Runner& runner);

}  // namespace coevo::study
