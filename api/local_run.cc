#include "api/local_run.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "io/history_csv.h"
#include "absl/strings/str_cat.h"
#include "io/message_file.h"
#include "optimizers/controller_optimizers.h"
#include "sim/params.h"

namespace coevo::api {
namespace {

using Clock = std::chrono::steady_clock;

// Measures the time spent evaluating, to report the optimizers' own share of a run.
class TimedEvaluator : public eval::Evaluator {
 public:
  explicit TimedEvaluator(eval::Evaluator& inner) : inner_(inner) {}
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const std::vector<v1::EvaluationPair>& pairs) override {
    const auto start = Clock::now();
    auto result = inner_.Evaluate(pairs);
    seconds_ += std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }
  double seconds() const { return seconds_; }

 private:
  eval::Evaluator& inner_;
  double seconds_ = 0;
};

absl::Status MakeDirectory(const std::string& dir) {
  std::string path;
  for (size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      path = dir.substr(0, i);
      if (!path.empty() && ::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
        return absl::PermissionDeniedError(absl::StrCat("--out ", dir, ": cannot create ", path, ": ",
                                                        std::strerror(errno)));
      }
    }
  }
  return absl::OkStatus();
}

bool Exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

v1::RunBest BestRecord(const opt::BestPair& pair) {
  v1::RunBest best;
  best.set_id(pair.id);
  best.set_generation(pair.generation);
  *best.mutable_pair() = pair.pair;
  *best.mutable_evaluation() = pair.evaluation;
  return best;
}

}  // namespace

absl::StatusOr<v1::Evaluation> EvaluateOnePair(const model::Robot& base, const v1::SimulationParams& physics,
                                               const v1::EvaluationPair& pair, const eval::EvaluatorFactory& evaluators) {
  eval::EvaluatorOptions one_thread;  // a single pair
  one_thread.max_threads = 1;
  auto evaluator = eval::MakeEvaluator(evaluators, base, physics, one_thread);
  if (!evaluator.ok()) return evaluator.status();
  auto result = (*evaluator)->Evaluate({pair});
  if (!result.ok()) return result.status();
  if (result->size() != 1 || !std::isfinite(result->front().distance_cm())) {
    return absl::InternalError("the evaluator returned no finite distance for the pair");
  }
  return result->front();
}

absl::StatusOr<v1::RunBest> CheckBestPair(const model::Robot& base, const v1::SimulationParams& physics,
                                          const opt::BestPair& pair, const eval::EvaluatorFactory& evaluators) {
  v1::RunBest best = BestRecord(pair);
  auto check = EvaluateOnePair(base, sim::CheckParams(physics), pair.pair, evaluators);
  if (!check.ok()) return check.status();
  *best.mutable_check() = *std::move(check);
  if (pair.evaluation.distance_cm() > 0) {
    best.set_kept_fraction(best.check().distance_cm() / pair.evaluation.distance_cm());
  }
  return best;
}

std::string HistoryCsv(const std::vector<opt::GenerationStats>& history) {
  std::vector<v1::GenerationStats> rows;
  rows.reserve(history.size());
  for (const auto& row : history) rows.push_back(opt::ToProto(row));
  return io::HistoryCsv(rows);
}

absl::StatusOr<LocalRunResult> RunLocally(const v1::ExperimentSpec& raw, const LocalRunOptions& options) {
  if (!options.evaluators) return absl::InvalidArgumentError("evaluators: no evaluator factory given");
  auto prepared = PrepareExperiment(raw);
  if (!prepared.ok()) return prepared.status();
  // An external population's genomes come from a client, through a server: nothing here proposes them.
  if (prepared->spec.controller_optimizer() == v1::CONTROLLER_OPTIMIZER_EXTERNAL) {
    return absl::InvalidArgumentError(
        "spec.controller_optimizer: CONTROLLER_OPTIMIZER_EXTERNAL: a client proposes the controllers (Propose), so "
        "the experiment runs on a server (coevo serve, then coevo submit or CreateExperiment), not here");
  }
  if (prepared->spec.mode() == v1::MODE_COEVOLUTION &&
      prepared->spec.configuration_optimizer() == v1::CONFIGURATION_OPTIMIZER_EXTERNAL) {
    return absl::InvalidArgumentError(
        "spec.configuration_optimizer: CONFIGURATION_OPTIMIZER_EXTERNAL: a client proposes the motion sequences "
        "(Propose), so the experiment runs on a server (coevo serve, then coevo submit or CreateExperiment), not "
        "here");
  }
  LocalRunResult result;
  result.spec = prepared->spec;
  // The back end first: a run it cannot start leaves no run directory behind.
  eval::EvaluatorOptions eval_options;
  eval_options.max_threads = options.threads;
  auto evaluator = eval::MakeEvaluator(options.evaluators, prepared->robot, result.spec.physics(), eval_options);
  if (!evaluator.ok()) return evaluator.status();
  const std::string& dir = options.out_dir;
  if (options.resume) {
    if (dir.empty()) return absl::InvalidArgumentError("--resume: needs the run directory");
    v1::ExperimentSpec stored;
    if (auto s = io::ReadMessageFile(dir + "/spec.json", &stored); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("--resume ", dir, ": ", s.message()));
    }
    // Resolved again, so that a run written before a spec field was added still resumes.
    if (ResolveSpec(stored).SerializeAsString() != result.spec.SerializeAsString()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--resume ", dir, ": the spec differs from the one the run was started with (spec.json)"));
    }
  } else if (!dir.empty()) {
    if (Exists(dir + "/spec.json")) {
      return absl::AlreadyExistsError(absl::StrCat("--out ", dir, ": already holds a run (spec.json); ",
                                                   "choose another directory or remove it"));
    }
    if (auto s = MakeDirectory(dir); !s.ok()) return s;
    if (auto s = io::WriteMessageFile(dir + "/spec.json", result.spec); !s.ok()) return s;
  }

  TimedEvaluator timed(**evaluator);
  auto coevolution = opt::Coevolution::Create(prepared->options);
  if (!coevolution.ok()) return coevolution.status();
  if (options.resume && Exists(dir + "/" + kCheckpointFile)) {
    std::string bytes;
    v1::CoevolutionState state;
    if (auto s = io::ReadFile(dir + "/" + kCheckpointFile, &bytes); !s.ok()) return s;
    if (!state.ParseFromString(bytes)) {
      return absl::DataLossError(absl::StrCat("--resume ", dir, ": ", kCheckpointFile, " is not a CoevolutionState"));
    }
    if (auto s = (*coevolution)->RestoreState(state); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("--resume ", dir, ": ", kCheckpointFile, ": ", s.message()));
    }
  }

  v1::RunSummary& summary = result.summary;
  summary.set_name(result.spec.name());
  summary.set_robot(result.spec.has_configuration() ? result.spec.configuration().name() : result.spec.robot());
  summary.set_mode(ModeName(result.spec.mode()));
  summary.set_controller_optimizer(opt::ControllerOptimizerLabel(result.spec));
  summary.set_seed(result.spec.seed());
  // A resumed run's times go on from those its earlier processes recorded (summary.json, written
  // with the checkpoint at every generation), so that its evaluations per second are the run's.
  double earlier_wall_s = 0, earlier_evaluator_s = 0;
  if (options.resume) {
    v1::RunSummary earlier;
    if (io::ReadMessageFile(dir + "/summary.json", &earlier).ok() && std::isfinite(earlier.wall_s()) &&
        std::isfinite(earlier.evaluator_s()) && earlier.wall_s() >= 0 && earlier.evaluator_s() >= 0) {
      earlier_wall_s = earlier.wall_s();
      earlier_evaluator_s = earlier.evaluator_s();
    }
  }
  const auto start = Clock::now();
  absl::Status write_error;
  auto update = [&](const opt::Coevolution& run) {
    summary.set_stop_reason(opt::StopReasonName(run.stop_reason()));
    summary.set_stop_message(run.stop_message());
    summary.set_evaluations(run.evaluations());
    int generations = 0;
    for (const auto& row : run.history()) generations = std::max(generations, row.generation + 1);
    summary.set_generations(generations);
    summary.set_best_distance_cm(run.best_pair() ? run.best_pair()->evaluation.distance_cm() : 0.0);
    summary.set_best_peak_contact_impulse(run.best_pair() ? run.best_pair()->evaluation.peak_contact_impulse() : 0.0);
    summary.set_wall_s(earlier_wall_s + std::chrono::duration<double>(Clock::now() - start).count());
    summary.set_evaluator_s(earlier_evaluator_s + timed.seconds());
    summary.set_evaluations_per_s(summary.wall_s() > 0 ? run.evaluations() / summary.wall_s() : 0);
    if (dir.empty() || !write_error.ok()) return;
    absl::Status s = io::WriteFileAtomically(dir + "/history.csv", HistoryCsv(run.history()));
    if (s.ok() && run.best_pair()) s = io::WriteMessageFile(dir + "/best.json", BestRecord(*run.best_pair()));
    if (s.ok()) s = io::WriteMessageFile(dir + "/summary.json", summary);
    write_error = s;
  };

  opt::RunOptions run_options;
  run_options.cancel = options.cancel;
  opt::Coevolution& run = **coevolution;
  run_options.on_generation = [&](const opt::GenerationStats& row) {
    update(run);
    // The whole state, so that an interrupted run can be resumed from its last generation (not
    // after a cancel: that state would resume as cancelled).
    if (!dir.empty() && write_error.ok()) {
      std::string bytes;
      run.SaveState().SerializeToString(&bytes);
      write_error = io::WriteFileAtomically(dir + "/" + kCheckpointFile, bytes);
    }
    if (options.on_row) options.on_row(row, summary);
  };
  absl::Status status = run.Run(timed, run_options);
  update(run);
  if (!status.ok()) return status;
  if (run.best_pair() && !(options.cancel != nullptr && options.cancel->load())) {
    // Every result checked: the best pair again at the finer check physics.
    auto check = CheckBestPair(prepared->robot, result.spec.physics(), *run.best_pair(), options.evaluators);
    if (!check.ok()) return check.status();
    summary.set_best_check_distance_cm(check->check().distance_cm());
    if (check->has_kept_fraction()) summary.set_best_kept_fraction(check->kept_fraction());
    summary.set_best_second_half_distance_cm(check->evaluation().second_half_distance_cm());
    summary.set_best_check_second_half_distance_cm(check->check().second_half_distance_cm());
    if (!dir.empty() && write_error.ok()) {
      write_error = io::WriteMessageFile(dir + "/best.json", *check);
      if (write_error.ok()) write_error = io::WriteMessageFile(dir + "/summary.json", summary);
    }
  }
  if (!write_error.ok()) return write_error;
  result.history = run.history();
  result.best = run.best_pair();
  return result;
}

}  // namespace coevo::api
