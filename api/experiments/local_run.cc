#include "api/experiments/local_run.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>

#include <google/protobuf/util/message_differencer.h>

#include "io/history_csv.h"
#include "absl/strings/str_cat.h"
#include "io/finite.h"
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

absl::StatusOr<v1::RunBest> CheckRunBest(const v1::ExperimentSpec& spec, const v1::RunBest& best, bool simulate_again,
                                         const eval::EvaluatorFactory& evaluators) {
  auto prepared = PrepareExperiment(spec);
  if (!prepared.ok()) return prepared.status();
  opt::BestPair pair;
  pair.id = best.id();
  pair.generation = static_cast<int>(best.generation());
  pair.pair = best.pair();
  pair.evaluation = best.evaluation();
  if (simulate_again) {
    auto evaluation = EvaluateOnePair(prepared->robot, prepared->spec.physics(), pair.pair, evaluators);
    if (!evaluation.ok()) return evaluation.status();
    pair.evaluation = *std::move(evaluation);
  }
  return CheckBestPair(prepared->robot, prepared->spec.physics(), pair, evaluators);
}

std::string HistoryCsv(const std::vector<opt::GenerationStats>& history) {
  std::vector<v1::GenerationStats> rows;
  rows.reserve(history.size());
  for (const auto& row : history) rows.push_back(opt::ToProto(row));
  return io::HistoryCsv(rows);
}

namespace {

// An external population's genomes come from a client, through a server: nothing here proposes them.
absl::Status CheckRunsHere(const v1::ExperimentSpec& spec) {
  if (spec.controller_optimizer() == v1::CONTROLLER_OPTIMIZER_EXTERNAL) {
    return absl::InvalidArgumentError(
        "spec.controller_optimizer: CONTROLLER_OPTIMIZER_EXTERNAL: a client proposes the controllers (Propose), so "
        "the experiment runs on a server (coevo serve, then coevo submit or CreateExperiment), not here");
  }
  if (spec.mode() == v1::MODE_COEVOLUTION && spec.configuration_optimizer() == v1::CONFIGURATION_OPTIMIZER_EXTERNAL) {
    return absl::InvalidArgumentError(
        "spec.configuration_optimizer: CONFIGURATION_OPTIMIZER_EXTERNAL: a client proposes the motion sequences "
        "(Propose), so the experiment runs on a server (coevo serve, then coevo submit or CreateExperiment), not "
        "here");
  }
  return absl::OkStatus();
}

// A resumed run's directory holds the same spec; a new one is made and gets its spec.json.
absl::Status PrepareRunDirectory(const std::string& dir, bool resume, const v1::ExperimentSpec& spec) {
  if (resume) {
    if (dir.empty()) return absl::InvalidArgumentError("--resume: needs the run directory");
    v1::ExperimentSpec stored;
    if (auto s = io::ReadMessageFile(dir + "/spec.json", &stored); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("--resume ", dir, ": ", s.message()));
    }
    // Resolved again, so that a run written before a spec field was added still resumes.
    if (ResolveSpec(stored).SerializeAsString() != spec.SerializeAsString()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--resume ", dir, ": the spec differs from the one the run was started with (spec.json)"));
    }
    // A process killed mid-write leaves its temporary file beside the one it was replacing.
    for (const char* file : {"history.csv", "best.json", "summary.json", kCheckpointFile}) {
      if (auto removed = io::RemoveStaleTemporariesBeside(absl::StrCat(dir, "/", file)); !removed.ok()) {
        return absl::Status(removed.status().code(), absl::StrCat("--resume ", dir, ": ", removed.status().message()));
      }
    }
    return absl::OkStatus();
  }
  if (dir.empty()) return absl::OkStatus();
  if (Exists(dir + "/spec.json")) {
    return absl::AlreadyExistsError(absl::StrCat("--out ", dir, ": already holds a run (spec.json); ",
                                                 "choose another directory or remove it"));
  }
  if (auto s = MakeDirectory(dir); !s.ok()) return s;
  return io::WriteMessageFile(dir + "/spec.json", spec);
}

// The state of the run's last generation, when `dir` holds one.
absl::Status RestoreCheckpoint(const std::string& dir, opt::Coevolution& run) {
  if (!Exists(dir + "/" + kCheckpointFile)) return absl::OkStatus();
  std::string bytes;
  v1::CoevolutionState state;
  if (auto s = io::ReadFile(dir + "/" + kCheckpointFile, &bytes); !s.ok()) return s;
  if (!state.ParseFromString(bytes)) {
    return absl::DataLossError(absl::StrCat("--resume ", dir, ": ", kCheckpointFile, " is not a CoevolutionState"));
  }
  if (auto s = run.RestoreState(state); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("--resume ", dir, ": ", kCheckpointFile, ": ", s.message()));
  }
  return absl::OkStatus();
}

// The summary's fields that the spec decides.
v1::RunSummary SummaryOf(const v1::ExperimentSpec& spec) {
  v1::RunSummary summary;
  summary.set_name(spec.name());
  summary.set_robot(spec.has_configuration() ? spec.configuration().name() : spec.robot());
  summary.set_mode(ModeName(spec.mode()));
  summary.set_controller_optimizer(opt::ControllerOptimizerLabel(spec));
  summary.set_seed(spec.seed());
  return summary;
}

// A resumed run's times go on from those its earlier processes recorded (summary.json, written
// with the checkpoint at every generation), so that its evaluations per second are the run's.
struct EarlierTimes {
  double wall_s = 0, evaluator_s = 0;
};
EarlierTimes ReadEarlierTimes(const std::string& dir) {
  EarlierTimes t;
  v1::RunSummary earlier;
  if (io::ReadMessageFile(dir + "/summary.json", &earlier).ok() && std::isfinite(earlier.wall_s()) &&
      std::isfinite(earlier.evaluator_s()) && earlier.wall_s() >= 0 && earlier.evaluator_s() >= 0) {
    t.wall_s = earlier.wall_s();
    t.evaluator_s = earlier.evaluator_s();
  }
  return t;
}

// The summary's fields that the run decides, as they stand now.
void UpdateSummary(const opt::Coevolution& run, v1::RunSummary& summary) {
  summary.set_stop_reason(opt::StopReasonName(run.stop_reason()));
  summary.set_stop_message(run.stop_message());
  summary.set_evaluations(run.evaluations());
  int generations = 0;
  for (const auto& row : run.history()) generations = std::max(generations, row.generation + 1);
  summary.set_generations(generations);
  summary.set_best_distance_cm(run.best_pair() ? run.best_pair()->evaluation.distance_cm() : 0.0);
  summary.set_best_peak_contact_impulse(run.best_pair() ? run.best_pair()->evaluation.peak_contact_impulse() : 0.0);
}

// The summary's fields of a checked best pair.
void RecordCheck(const v1::RunBest& checked, v1::RunSummary& summary) {
  summary.set_best_check_distance_cm(checked.check().distance_cm());
  if (checked.has_kept_fraction()) summary.set_best_kept_fraction(checked.kept_fraction());
  // A best.json written before evaluations measured the second half has none: none is recorded.
  if (checked.evaluation().has_second_half_distance_cm()) {
    summary.set_best_second_half_distance_cm(checked.evaluation().second_half_distance_cm());
  }
  if (checked.check().has_second_half_distance_cm()) {
    summary.set_best_check_second_half_distance_cm(checked.check().second_half_distance_cm());
  }
}

// Every result checked: the best pair again at the finer check physics, into the summary and,
// with a run directory, best.json.
absl::Status CheckBest(const model::Robot& base, const v1::SimulationParams& physics, const opt::BestPair& best,
                       const eval::EvaluatorFactory& evaluators, const std::string& dir, v1::RunSummary& summary) {
  auto check = CheckBestPair(base, physics, best, evaluators);
  if (!check.ok()) return check.status();
  RecordCheck(*check, summary);
  if (dir.empty()) return absl::OkStatus();
  if (auto s = io::WriteMessageFile(dir + "/best.json", *check); !s.ok()) return s;
  return io::WriteMessageFile(dir + "/summary.json", summary);
}

}  // namespace

bool RunEnded(const v1::RunSummary& summary) {
  return summary.stop_reason() != "running" && summary.stop_reason() != "cancelled";
}

absl::StatusOr<bool> CheckEndedRun(const v1::ExperimentSpec& spec, const std::string& dir,
                                   const eval::EvaluatorFactory& evaluators) {
  const std::string summary_path = dir + "/summary.json", best_path = dir + "/best.json";
  v1::RunSummary summary;
  if (auto s = io::ReadMessageFile(summary_path, &summary); !s.ok()) return s;
  if (!RunEnded(summary)) {
    return absl::FailedPreconditionError(
        absl::StrCat(summary_path, ": the run has not ended (", summary.stop_reason(), "): resume it instead"));
  }
  if (summary.has_best_check_distance_cm()) return false;
  // The check is made at the physics of the spec the run was made with, not of another.
  v1::ExperimentSpec stored;
  if (auto s = io::ReadMessageFile(dir + "/spec.json", &stored); !s.ok()) return s;
  if (!google::protobuf::util::MessageDifferencer::Equals(ResolveSpec(stored), ResolveSpec(spec))) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir, ": the spec differs from the one the run was made with (spec.json)"));
  }
  // A writer killed during the check's own writes leaves its temporary file there.
  for (const std::string& path : {best_path, summary_path}) {
    if (auto removed = io::RemoveStaleTemporariesBeside(path); !removed.ok()) return removed.status();
  }
  struct stat info {};
  if (::stat(best_path.c_str(), &info) != 0) {
    if (errno != ENOENT) return absl::PermissionDeniedError(absl::StrCat(best_path, ": ", std::strerror(errno)));
    if (summary.best_distance_cm() == 0) return false;  // a run that never had a best pair
    return absl::DataLossError(absl::StrCat(best_path, ": missing, though summary.json records a best distance of ",
                                            summary.best_distance_cm(), " cm"));
  }
  v1::RunBest best;
  if (auto s = io::ReadMessageFile(best_path, &best); !s.ok()) return s;
  if (auto s = io::CheckFinite(best, best_path); !s.ok()) return s;
  // best.json written with its check and the summary not yet: only the summary is behind.
  if (!best.has_check()) {
    auto checked = CheckRunBest(spec, best, /*simulate_again=*/false, evaluators);
    if (!checked.ok()) {
      return absl::Status(checked.status().code(), absl::StrCat(best_path, ": its best pair at the check physics: ",
                                                                checked.status().message()));
    }
    best = *std::move(checked);
    if (auto s = io::WriteMessageFile(best_path, best); !s.ok()) return s;
  }
  RecordCheck(best, summary);
  if (auto s = io::WriteMessageFile(summary_path, summary); !s.ok()) return s;
  return true;
}

absl::StatusOr<LocalRunResult> RunLocally(const v1::ExperimentSpec& raw, const LocalRunOptions& options) {
  if (!options.evaluators) return absl::InvalidArgumentError("evaluators: no evaluator factory given");
  auto prepared = PrepareExperiment(raw);
  if (!prepared.ok()) return prepared.status();
  if (auto s = CheckRunsHere(prepared->spec); !s.ok()) return s;
  LocalRunResult result;
  result.spec = prepared->spec;
  // The back end first: a run it cannot start leaves no run directory behind.
  eval::EvaluatorOptions eval_options;
  eval_options.max_threads = options.threads;
  auto evaluator = eval::MakeEvaluator(options.evaluators, prepared->robot, result.spec.physics(), eval_options);
  if (!evaluator.ok()) return evaluator.status();
  const std::string& dir = options.out_dir;
  if (auto s = PrepareRunDirectory(dir, options.resume, result.spec); !s.ok()) return s;
  TimedEvaluator timed(**evaluator);
  auto coevolution = opt::Coevolution::Create(prepared->options);
  if (!coevolution.ok()) return coevolution.status();
  opt::Coevolution& run = **coevolution;
  if (options.resume) {
    if (auto s = RestoreCheckpoint(dir, run); !s.ok()) return s;
  }

  v1::RunSummary& summary = result.summary;
  summary = SummaryOf(result.spec);
  const EarlierTimes earlier = options.resume ? ReadEarlierTimes(dir) : EarlierTimes{};
  const auto start = Clock::now();
  absl::Status write_error;
  auto update = [&] {
    UpdateSummary(run, summary);
    summary.set_wall_s(earlier.wall_s + std::chrono::duration<double>(Clock::now() - start).count());
    summary.set_evaluator_s(earlier.evaluator_s + timed.seconds());
    summary.set_evaluations_per_s(summary.wall_s() > 0 ? run.evaluations() / summary.wall_s() : 0);
    if (dir.empty() || !write_error.ok()) return;
    absl::Status s = io::WriteFileAtomically(dir + "/history.csv", HistoryCsv(run.history()));
    if (s.ok() && run.best_pair()) s = io::WriteMessageFile(dir + "/best.json", BestRecord(*run.best_pair()));
    if (s.ok()) s = io::WriteMessageFile(dir + "/summary.json", summary);
    write_error = s;
  };

  opt::RunOptions run_options;
  run_options.cancel = options.cancel;
  run_options.on_generation = [&](const opt::GenerationStats& row) {
    update();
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
  update();
  if (!status.ok()) return status;
  if (run.best_pair() && !(options.cancel != nullptr && options.cancel->load())) {
    // Written only while the files are (a write that failed is the run's error below).
    if (auto s = CheckBest(prepared->robot, result.spec.physics(), *run.best_pair(), options.evaluators,
                           write_error.ok() ? dir : std::string(), summary);
        !s.ok()) {
      return s;
    }
  }
  if (!write_error.ok()) return write_error;
  result.history = run.history();
  result.best = run.best_pair();
  return result;
}

}  // namespace coevo::api
