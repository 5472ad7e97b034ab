#include "api/study/runs.h"

#include <sys/stat.h>

#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/local_run.h"
#include "api/study/text.h"
#include "io/finite.h"
#include "io/message_file.h"
#include "model/motion.h"
#include "model/random.h"
#include "sim/params.h"

namespace coevo::study {
namespace {

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// `base` after `motions`, named `name`.
absl::StatusOr<v1::Configuration> PoseAfter(const model::Robot& base, const v1::MotionSequence& motions,
                                            const std::string& name) {
  auto posed = model::ApplyMotionSequence(base, motions);
  if (!posed.ok()) return posed.status();
  v1::Configuration configuration = model::RobotToProto(posed->robot);
  configuration.set_name(name);
  return configuration;
}

}  // namespace

absl::Status MakeDirectory(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return absl::PermissionDeniedError(absl::StrCat(dir, ": cannot create directory"));
  }
  return absl::OkStatus();
}

bool Completed(const std::string& dir) {
  v1::RunSummary summary;
  if (!io::ReadMessageFile(dir + "/summary.json", &summary).ok()) return false;
  return api::RunEnded(summary);
}

absl::Status SameSpec(const v1::ExperimentSpec& spec, const std::string& dir) {
  v1::ExperimentSpec stored;
  if (!io::ReadMessageFile(dir + "/spec.json", &stored).ok()) return absl::OkStatus();
  google::protobuf::util::MessageDifferencer differencer;
  std::string report;
  differencer.ReportDifferencesToString(&report);
  // The stored spec resolved again: a field added to the spec since the run was written takes its
  // default there too, so that a committed study stays reusable by later versions.
  if (differencer.Compare(api::ResolveSpec(stored), api::ResolveSpec(spec))) return absl::OkStatus();
  const std::string first = report.substr(0, report.find('\n'));
  return absl::FailedPreconditionError(absl::StrCat(
      dir, " holds a completed run of another spec (", first,
      "): choose another --out, or move that run away to run it again"));
}

absl::StatusOr<RunCurve> RunOrReuse(const v1::ExperimentSpec& spec, const std::string& dir, const Runner& runner) {
  if (Completed(dir)) {
    if (auto s = SameSpec(spec, dir); !s.ok()) return s;
  }
  if (!Completed(dir)) {
    api::LocalRunOptions options;
    options.evaluators = runner.evaluators;
    options.out_dir = dir;
    options.threads = runner.threads;
    options.cancel = runner.cancel;
    // An interrupted run of the same spec continues from its last generation (the files end as
    // an uninterrupted run's); anything else in the directory is started again from scratch.
    options.resume = FileExists(dir + "/spec.json") && FileExists(absl::StrCat(dir, "/", api::kCheckpointFile));
    runner.Log(absl::StrCat(options.resume ? "resuming" : "running", " ", dir, " ...\n"));
    absl::StatusOr<api::LocalRunResult> result = absl::UnknownError("not run");
    if (options.resume) {
      result = api::RunLocally(spec, options);
      if (!result.ok() && !runner.Cancelled() &&
          (result.status().code() == absl::StatusCode::kInvalidArgument ||
           result.status().code() == absl::StatusCode::kDataLoss)) {
        runner.Log(absl::StrCat("  cannot resume (", result.status().message(), "): running it again\n"));
        options.resume = false;
      }
    }
    if (!options.resume) {
      std::error_code removed;
      std::filesystem::remove_all(dir, removed);
      if (removed) return absl::PermissionDeniedError(absl::StrCat(dir, ": cannot clear for a new run: ", removed.message()));
      result = api::RunLocally(spec, options);
    }
    if (!result.ok()) return result.status();
    if (runner.Cancelled()) return absl::CancelledError("interrupted: completed runs are kept, run again to continue");
    runner.Log(absl::StrFormat("  best %.3f cm after %llu evaluations, %.1f s\n", result->summary.best_distance_cm(),
                               static_cast<unsigned long long>(result->summary.evaluations()), result->summary.wall_s()));
  } else {
    // A run killed between its last summary and its best pair's check is checked now.
    auto checked = api::CheckEndedRun(spec, dir, runner.evaluators);
    if (!checked.ok()) return checked.status();
    runner.Log(absl::StrCat("reusing ", dir, *checked ? " (its best pair checked now)" : "", "\n"));
  }
  return ReadRunCurve(dir);
}

absl::StatusOr<v1::Configuration> CoevolvedPose(const model::Robot& base, const std::string& coevolution_dir) {
  v1::RunBest best;
  if (!Completed(coevolution_dir) || !FileExists(coevolution_dir + "/best.json")) {
    return absl::NotFoundError(absl::StrCat(coevolution_dir, ": no completed co-evolution run to take the pose of"));
  }
  if (auto s = io::ReadMessageFile(coevolution_dir + "/best.json", &best); !s.ok()) return s;
  return PoseAfter(base, best.pair().motions(),
                   absl::StrCat(base.name, " posed by ", std::filesystem::path(coevolution_dir).filename().string()));
}
constexpr std::uint64_t kRandomPoseStream = 0x706f7365;  // "pose"
absl::StatusOr<v1::Configuration> RandomPose(const model::Robot& base, std::uint64_t seed) {
  model::Rng rng(model::DeriveSeed({seed, kRandomPoseStream}));
  return PoseAfter(base, model::RandomMotionSequence(rng, base.module_count()),
                   absl::StrCat(base.name, " posed at random (seed ", seed, ")"));
}

absl::StatusOr<RunMeasures> ReadRunMeasures(const std::string& dir, const model::Robot& base,
                                            const v1::SimulationParams& physics, bool simulate,
                                            const eval::EvaluatorFactory& evaluators) {
  RunMeasures m;
  v1::RunBest best;
  if (!FileExists(dir + "/best.json")) return m;  // a run that never had a best pair
  if (auto s = io::ReadMessageFile(dir + "/best.json", &best); !s.ok()) return s;
  if (auto s = io::CheckFinite(best, dir + "/best.json"); !s.ok()) return s;
  // The best pair's evaluation at `params`, from `file` in the run directory when that holds it,
  // else simulated and written there; nullopt when not there and `simulate` is false.
  auto evaluation_at = [&](const v1::SimulationParams& params,
                           const std::string& file) -> absl::StatusOr<std::optional<v1::Evaluation>> {
    const std::string path = absl::StrCat(dir, "/", file);
    v1::Evaluation stored;
    // Both resolved again, as SameSpec compares specs: a knob added to the schema since the file
    // was written takes its default in both, so that a committed study keeps its measures.
    if (io::ReadMessageFile(path, &stored).ok() &&
        google::protobuf::util::MessageDifferencer::Equals(sim::ResolveParams(stored.params()),
                                                           sim::ResolveParams(params))) {
      // A stored number that is not finite is never tabulated: simulated again where allowed.
      const absl::Status finite = io::CheckFinite(stored, path);
      if (finite.ok()) return std::optional<v1::Evaluation>(stored);
      if (!simulate) return finite;
    }
    if (!simulate) return std::optional<v1::Evaluation>();
    auto evaluation = api::EvaluateOnePair(base, params, best.pair(), evaluators);
    if (!evaluation.ok()) return evaluation.status();
    if (auto s = io::WriteMessageFile(path, *evaluation); !s.ok()) return s;
    return std::optional<v1::Evaluation>(*evaluation);
  };
  v1::Evaluation at_run = best.evaluation();
  if (!at_run.has_second_half_distance_cm()) {
    // A run written before evaluations measured the second half: its best pair again, at its own
    // physics (the same bits, so the same distance, now with both measures).
    auto again = evaluation_at(physics, "best_remeasured.json");
    if (!again.ok()) return again.status();
    if (*again && (*again)->distance_cm() == at_run.distance_cm()) at_run = **again;
  }
  if (at_run.has_net_distance_cm()) m.net_cm = at_run.net_distance_cm();
  if (at_run.has_second_half_distance_cm()) m.second_half_cm = at_run.second_half_distance_cm();
  auto second = evaluation_at(sim::SecondEngineParams(physics), "second_engine.json");
  if (!second.ok()) return second.status();
  if (*second) m.second_engine_cm = (*second)->distance_cm();
  auto turned = evaluation_at(sim::TurnedParams(physics), "turned.json");
  if (!turned.ok()) return turned.status();
  if (*turned) m.turned_cm = (*turned)->distance_cm();
  return m;
}

absl::Status PrepareStudyDirectories(const StudyOptions& f, const std::string& out, bool no_run) {
  // no_run tabulates what is there: a robot whose directory is missing has all its runs missing,
  // but at least one robot's directory must be there.
  bool any_there = false;
  for (const auto& robot : f.robots) {
    const std::string dir = absl::StrCat(out, "/", BudgetKey(f, robot));
    if (!no_run) {
      if (auto s = MakeDirectory(out); !s.ok()) return s;
      if (auto s = MakeDirectory(dir); !s.ok()) return s;
    }
    any_there = any_there || FileExists(dir);
  }
  if (!any_there) {
    return absl::NotFoundError(
        absl::StrCat(out, "/", BudgetKey(f, f.robots.front()), ": no study of this budget and physics there"));
  }
  return MakeDirectory(absl::StrCat(out, "/", StudyKey(f)));
}

std::string StudyProgressLine(int done, int total, std::uint64_t evaluations_left, double seconds_so_far,
                              std::uint64_t evaluations_so_far) {
  std::string line = absl::StrCat("  ", done, " of ", total, total == 1 ? " run" : " runs", " done");
  if (evaluations_left > 0) {
    absl::StrAppend(&line, "; ", evaluations_left, " evaluations left");
    if (seconds_so_far > 0 && evaluations_so_far > 0) {
      const double rate = static_cast<double>(evaluations_so_far) / seconds_so_far;
      absl::StrAppend(&line, ", about ", ApproximateDuration(static_cast<double>(evaluations_left) / rate), " at ",
                      Format(rate, "%.2f"), " evaluations/s");
    }
  }
  return line + "\n";
}

namespace {

// The run directory of `robot`'s arm `a` at seed index `seed` (an ablation's pose changes its
// configuration, never its name).
std::string ArmRunDir(const StudyOptions& f, const std::string& out, const std::string& robot, size_t a, int seed) {
  return absl::StrCat(out, "/", BudgetKey(f, robot), "/", ArmSpec(f, robot, kArms[a], ArmSeed(a, seed)).name());
}

}  // namespace

absl::StatusOr<std::vector<RobotResult>> CollectStudy(const StudyOptions& f, const std::string& out, bool no_run,
                                                      const Runner& runner) {
  // Whether this invocation runs arm `a`'s missing run of `seed` (--arms and --shard).
  auto runs = [&f](size_t a, int seed) { return RunsArm(f, a) && RunsSeed(f, seed); };
  // What this invocation runs, for the progress lines: the runs not completed yet of the arms it runs.
  int runs_total = 0, runs_done = 0;
  std::uint64_t evaluations_left = 0, evaluations_done = 0;
  double seconds_done = 0;
  if (!no_run) {
    for (const auto& robot : f.robots) {
      for (int seed = 1; seed <= f.seeds; ++seed) {
        for (size_t a = 0; a < ArmCount(f); ++a) {
          if (!runs(a, seed) || Completed(ArmRunDir(f, out, robot, a, seed))) continue;
          ++runs_total;
          evaluations_left += ArmEvaluations(f, kArms[a]);
        }
      }
    }
  }
  std::vector<RobotResult> results;
  for (const auto& robot : f.robots) {
    RobotResult result;
    result.robot = robot;
    result.dir = absl::StrCat(out, "/", BudgetKey(f, robot));
    // The physics the runs run with (every run of a robot has the same; SameSpec sees to it).
    auto prepared = api::PrepareExperiment(ArmSpec(f, robot, kArms[0], 1));
    if (!prepared.ok()) return prepared.status();
    result.physics = prepared->spec.physics();  // resolved
    // Seed by seed, the three arms of each seed in turn: a study stopped part way has as many runs
    // in every arm, so that the arms can be compared before the study is complete.
    for (int seed = 1; seed <= f.seeds; ++seed) {
      for (size_t a = 0; a < ArmCount(f); ++a) {
        // An arm or a seed that is not run has its completed runs read, as --no-run reads every arm's.
        const bool read_only = no_run || !runs(a, seed);
        v1::ExperimentSpec spec = ArmSpec(f, robot, kArms[a], ArmSeed(a, seed));
        if (a == kCoevolvedPose || a == kRandomPose) {
          const std::string coevolution_dir = ArmRunDir(f, out, robot, kCoevolution, seed);
          auto pose = a == kCoevolvedPose ? CoevolvedPose(prepared->robot, coevolution_dir)
                                          : RandomPose(prepared->robot, spec.seed());
          if (!pose.ok() && absl::IsNotFound(pose.status()) && read_only) {
            ++result.arms[a].missing;  // the co-evolution run it starts from is not there yet
            continue;
          }
          if (!pose.ok()) return pose.status();
          spec.clear_robot();
          *spec.mutable_configuration() = *std::move(pose);
        }
        const std::string dir = ArmRunDir(f, out, robot, a, seed);
        absl::StatusOr<RunCurve> curve = absl::NotFoundError("not run");
        if (read_only) {
          if (!Completed(dir)) {
            ++result.arms[a].missing;
            continue;
          }
          if (auto s = SameSpec(spec, dir); !s.ok()) return s;
          curve = ReadRunCurve(dir);
          if (!curve.ok()) return curve.status();
        } else {
          const bool to_run = !Completed(dir);
          curve = RunOrReuse(spec, dir, runner);
          if (!curve.ok()) return curve.status();
          if (to_run) {
            ++runs_done;
            evaluations_left -= std::min(evaluations_left, ArmEvaluations(f, kArms[a]));
            evaluations_done += curve->summary.evaluations();
            seconds_done += curve->summary.wall_s();
            runner.Log(StudyProgressLine(runs_done, runs_total, evaluations_left, seconds_done, evaluations_done));
          }
        }
        // Measuring runs that are only read can take long (--no-run --measure): a Ctrl-C stops it
        // there, every measure simulated so far kept.
        if (read_only && runner.measure_read_runs && runner.Cancelled()) {
          return absl::CancelledError("interrupted: the measures simulated so far are kept, run again to continue");
        }
        // An ablation run's base is its posed configuration.
        auto run_base = api::PrepareExperiment(spec);
        if (!run_base.ok()) return run_base.status();
        auto measures = ReadRunMeasures(dir, run_base->robot, result.physics, !read_only || runner.measure_read_runs,
                                        runner.evaluators);
        if (!measures.ok()) return measures.status();
        result.arms[a].runs.push_back(*std::move(curve));
        result.arms[a].measures.push_back(*measures);
      }
    }
    results.push_back(std::move(result));
  }

  return results;
}

}  // namespace coevo::study
