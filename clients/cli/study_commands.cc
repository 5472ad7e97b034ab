// `coevo paper`: the paper's table (4 robots x {controllers, coevolution} x seeds) beside the
// paper's figures, with a plot per robot. `coevo compare`: the GA against NLopt algorithms on the
// controllers at equal evaluation budgets. Both keep one run directory per run and skip runs that
// have already completed, so a long study can be stopped and continued.
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "api/local_run.h"
#include "cli/commands.h"
#include "cli/plotting.h"
#include "cli/run_files.h"
#include "io/message_file.h"
#include "sim/params.h"

namespace coevo::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStudyInterrupt(int) { g_stop.store(true); }

// Ctrl-C stops the study after the current batch; the handler is in place while this lives.
class InterruptGuard {
 public:
  InterruptGuard() : previous_(std::signal(SIGINT, OnStudyInterrupt)) { g_stop.store(false); }
  ~InterruptGuard() { std::signal(SIGINT, previous_); }

 private:
  void (*previous_)(int);
};

// The exit code of a study that stopped on `status`: interrupted runs are kept for next time.
int StudyStopped(const absl::Status& status) {
  const int code = ReportError(status);
  return status.code() == absl::StatusCode::kCancelled ? kExitInterrupted : code;
}

// Quantile with linear interpolation between order statistics (R's type 7).
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

std::string MedianIqr(const std::vector<double>& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.2f [%.2f, %.2f]", Quantile(v, 0.5), Quantile(v, 0.25), Quantile(v, 0.75));
  return buf;
}

// The median in `format`, or "-" for no values (runs made before the field existed).
std::string MedianOf(const std::vector<double>& v, const char* format) {
  if (v.empty()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, Quantile(v, 0.5));
  return buf;
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

bool Completed(const std::string& dir) {
  v1::RunSummary summary;
  if (!io::ReadMessageFile(dir + "/summary.json", &summary).ok()) return false;
  return summary.stop_reason() != "running" && summary.stop_reason() != "cancelled";
}

// Runs `spec` into `dir` unless a completed run is already there; returns its curve.
absl::StatusOr<RunCurve> RunOrReuse(const v1::ExperimentSpec& spec, const std::string& dir, int threads,
                                    const std::string& evaluator) {
  if (!Completed(dir)) {
    auto backend = EvaluatorBackend(evaluator);
    if (!backend.ok()) return backend.status();
    api::LocalRunOptions options;
    options.evaluators = *std::move(backend);
    options.out_dir = dir;
    options.threads = threads;
    options.cancel = &g_stop;
    // An interrupted run of the same spec continues from its last generation (the files end as
    // an uninterrupted run's); anything else in the directory is started again from scratch.
    options.resume = FileExists(dir + "/spec.json") && FileExists(absl::StrCat(dir, "/", api::kCheckpointFile));
    std::fprintf(stderr, "%s %s ...\n", options.resume ? "resuming" : "running", dir.c_str());
    absl::StatusOr<api::LocalRunResult> result = absl::UnknownError("not run");
    if (options.resume) {
      result = api::RunLocally(spec, options);
      if (!result.ok() && !g_stop.load() &&
          (result.status().code() == absl::StatusCode::kInvalidArgument ||
           result.status().code() == absl::StatusCode::kDataLoss)) {
        std::fprintf(stderr, "  cannot resume (%s): running it again\n", std::string(result.status().message()).c_str());
        options.resume = false;
      }
    }
    if (!options.resume) {
      (void)std::system(absl::StrCat("rm -rf '", dir, "'").c_str());
      result = api::RunLocally(spec, options);
    }
    if (!result.ok()) return result.status();
    if (g_stop.load()) return absl::CancelledError("interrupted: completed runs are kept, run again to continue");
    std::fprintf(stderr, "  best %.3f cm after %llu evaluations, %.1f s\n", result->summary.best_distance_cm(),
                 static_cast<unsigned long long>(result->summary.evaluations()), result->summary.wall_s());
  } else {
    std::fprintf(stderr, "reusing %s\n", dir.c_str());
  }
  return ReadRunCurve(dir);
}

absl::Status MakeDir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return absl::PermissionDeniedError(absl::StrCat(dir, ": cannot create directory"));
  }
  return absl::OkStatus();
}

// Median over runs of a per-generation (or per-point) series, up to the shortest run.
Series MedianSeries(const std::string& label, const std::vector<std::vector<double>>& runs,
                    const std::vector<double>& x) {
  Series s{label, {}, {}, {}, {}};
  size_t n = x.size();
  for (const auto& r : runs) n = std::min(n, r.size());
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> column;
    for (const auto& r : runs) column.push_back(r[i]);
    s.x.push_back(x[i]);
    s.y.push_back(Quantile(column, 0.5));
  }
  return s;
}

std::string PhysicsLine(const v1::SimulationParams& p) {
  return absl::StrCat("timestep ", p.timestep_s(), " s, ", p.control_steps(), " control steps of ",
                      p.control_period_s(), " s, settle ", p.settle_time_s(), " s, ", p.solver_iterations(),
                      " solver iterations, joint ERP ", p.erp(), ", penetration split below ",
                      p.split_impulse_depth_cm(), " cm, friction ", p.friction(), ", module mass ",
                      p.module_mass_kg(), " kg, servo ", p.servo_max_torque_ncm(), " N*cm / ",
                      p.servo_max_speed_deg_s(), " deg/s / gain ", p.servo_gain_per_s(),
                      " 1/s, self-collision ", p.self_collision() ? "on" : "off");
}

struct PaperFlags {
  int seeds = 3;
  unsigned generations = 100;
  unsigned population = 60;
  std::optional<unsigned> steps;
  std::vector<std::string> robots = {"worm5", "linear7", "quadruped16", "spider17"};
  std::string out = "paper";
  int threads = 0;
  std::string evaluator = "bullet";
};

struct PaperFigure {
  const char* robot;
  double controllers_cm;
  double coevolution_cm;
};
constexpr PaperFigure kPaper[] = {{"worm5", 20.96, 54.48},
                                  {"linear7", 37.45, 65.48},
                                  {"quadruped16", 42.56, 69.64},
                                  {"spider17", 31.80, 94.58}};

int RunPaper(const PaperFlags& flags) {
  if (flags.seeds < 1) return ReportError(absl::InvalidArgumentError("--seeds: must be at least 1"));
  if (auto s = MakeDir(flags.out); !s.ok()) return ReportError(s);
  InterruptGuard interrupts;
  std::string table =
      "| robot | controllers (paper) | controllers, median [IQR] | coevolution (paper) | "
      "coevolution, median [IQR] | coevolution > controllers | peak contact impulse, controllers / coevolution | "
      "kept at the check physics, controllers / coevolution |\n|---|---:|---:|---:|---:|---|---:|---:|\n";
  v1::SimulationParams physics;
  for (const auto& robot : flags.robots) {
    const PaperFigure* paper = nullptr;
    for (const auto& f : kPaper) paper = robot == f.robot ? &f : paper;
    std::map<std::string, std::vector<double>> finals, impulses, kept;
    std::vector<Series> lines;
    for (const char* mode : {"controllers", "coevolution"}) {
      std::vector<std::vector<double>> curves;
      for (int seed = 1; seed <= flags.seeds; ++seed) {
        v1::ExperimentSpec spec;
        spec.set_name(absl::StrCat(robot, "-", mode, "-seed", seed));
        spec.set_robot(robot);
        spec.set_mode(std::string(mode) == "controllers" ? v1::MODE_CONTROLLERS : v1::MODE_COEVOLUTION);
        spec.set_generations(flags.generations);
        spec.mutable_configuration_ga()->set_population_size(flags.population);
        spec.mutable_controller_ga()->set_population_size(flags.population);
        spec.set_seed(seed);
        if (flags.steps) spec.mutable_physics()->set_control_steps(*flags.steps);
        physics = api::ResolveSpec(spec).physics();
        auto curve = RunOrReuse(spec, absl::StrCat(flags.out, "/", spec.name()), flags.threads, flags.evaluator);
        if (!curve.ok()) return StudyStopped(curve.status());
        finals[mode].push_back(curve->summary.best_distance_cm());
        impulses[mode].push_back(curve->summary.best_peak_contact_impulse());
        if (curve->summary.has_best_kept_fraction()) kept[mode].push_back(curve->summary.best_kept_fraction());
        curves.push_back(curve->best_so_far);
      }
      std::vector<double> x;
      for (unsigned g = 0; g < flags.generations; ++g) x.push_back(g);
      lines.push_back(MedianSeries(absl::StrCat(mode, " (median of ", flags.seeds, ")"), curves, x));
    }
    const double c = Quantile(finals["controllers"], 0.5), e = Quantile(finals["coevolution"], 0.5);
    absl::StrAppend(&table, "| ", robot, " | ", paper ? absl::StrCat(paper->controllers_cm) : "-", " | ",
                    MedianIqr(finals["controllers"]), " | ", paper ? absl::StrCat(paper->coevolution_cm) : "-",
                    " | ", MedianIqr(finals["coevolution"]), " | ", e > c ? "yes" : "no", " | ",
                    MedianOf(impulses["controllers"], "%.3g"), " / ", MedianOf(impulses["coevolution"], "%.3g"), " | ",
                    MedianOf(kept["controllers"], "%.2f"), " / ", MedianOf(kept["coevolution"], "%.2f"), " |\n");
    PlotLabels labels;
    labels.title = absl::StrCat(robot, ": best distance so far");
    if (auto s = PlotLines(lines, labels, absl::StrCat(flags.out, "/", robot, ".png")); !s.ok()) return ReportError(s);
  }
  const std::string doc = absl::StrCat(
      "# The paper's table, measured\n\nBest distance (cm) of the best individual at the end of each run, median ",
      "and interquartile range over seeds 1..", flags.seeds, "; ", flags.generations, " generations of ",
      flags.population, " per population (the paper: 100 of 60). Beside them, medians over seeds of the best ",
      "pair's peak contact impulse (kg*cm/s, the largest single contact impulse of a physics step) and of the share ",
      "of its distance it keeps at the check physics (half the timestep, three times the solver iterations). ",
      "The paper's figures are single runs in ",
      "PhysX; ours are in Bullet with: ", PhysicsLine(physics), ".\n\n", table,
      "\nPlots: ", absl::StrJoin(flags.robots, ", ", [](std::string* o, const std::string& r) {
        absl::StrAppend(o, "`", r, ".png`");
      }), " (median best-so-far per generation).\n");
  if (auto s = io::WriteFileAtomically(flags.out + "/paper.md", doc); !s.ok()) return ReportError(s);
  std::printf("%s", doc.c_str());
  return kExitOk;
}

struct CompareFlags {
  std::string robot = "worm5";
  std::string algorithms = "ga,GN_CRS2_LM,GN_ISRES,GN_ESCH,GN_DIRECT_L,LN_BOBYQA,LN_COBYLA,LN_SBPLX,LN_NELDERMEAD";
  unsigned long long evaluations = 600;
  unsigned population = 60;
  int seeds = 3;
  double target = 10.0;
  std::optional<unsigned> steps;
  std::string out = "compare";
  int threads = 0;
  std::string evaluator = "bullet";
};

int RunCompare(const CompareFlags& flags) {
  if (flags.seeds < 1) return ReportError(absl::InvalidArgumentError("--seeds: must be at least 1"));
  if (flags.evaluations < 1) return ReportError(absl::InvalidArgumentError("--evaluations: must be at least 1"));
  if (auto s = MakeDir(flags.out); !s.ok()) return ReportError(s);
  const std::vector<std::string> algorithms = absl::StrSplit(flags.algorithms, ',', absl::SkipEmpty());
  InterruptGuard interrupts;
  std::string table = absl::StrCat(
      "| algorithm | final best, median [IQR] (cm) | runs reaching ", flags.target,
      " cm | evaluations to reach it, median |\n|---|---:|---:|---:|\n");
  std::vector<Series> lines;
  v1::SimulationParams physics;
  for (const auto& algorithm : algorithms) {
    std::vector<double> finals, to_target;
    std::vector<std::vector<double>> curves;
    std::vector<double> x;
    for (int seed = 1; seed <= flags.seeds; ++seed) {
      v1::ExperimentSpec spec;
      spec.set_name(absl::StrCat(flags.robot, "-", algorithm, "-seed", seed));
      spec.set_robot(flags.robot);
      spec.set_mode(v1::MODE_CONTROLLERS);
      if (algorithm == "ga") {
        spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_GA);
      } else {
        spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
        spec.mutable_nlopt()->set_algorithm(algorithm);
      }
      spec.set_generations(0);
      spec.set_evaluations(flags.evaluations);
      spec.mutable_controller_ga()->set_population_size(flags.population);
      spec.mutable_nlopt()->set_generation_size(flags.population);
      spec.set_seed(seed);
      if (flags.steps) spec.mutable_physics()->set_control_steps(*flags.steps);
      physics = api::ResolveSpec(spec).physics();
      auto curve = RunOrReuse(spec, absl::StrCat(flags.out, "/", spec.name()), flags.threads, flags.evaluator);
      if (!curve.ok()) return StudyStopped(curve.status());
      finals.push_back(curve->summary.best_distance_cm());
      for (size_t g = 0; g < curve->best_so_far.size(); ++g) {
        if (curve->best_so_far[g] >= flags.target) {
          to_target.push_back(static_cast<double>(curve->evaluations[g]));
          break;
        }
      }
      curves.push_back(curve->best_so_far);
      if (x.empty()) {
        for (long long e : curve->evaluations) x.push_back(static_cast<double>(e));
      }
    }
    absl::StrAppend(&table, "| ", algorithm, " | ", MedianIqr(finals), " | ", to_target.size(), " of ", flags.seeds,
                    " | ", to_target.empty() ? std::string("-") : absl::StrCat(Quantile(to_target, 0.5)), " |\n");
    lines.push_back(MedianSeries(algorithm, curves, x));
  }
  PlotLabels labels;
  labels.title = absl::StrCat(flags.robot, ", controllers only: best distance so far (median of ", flags.seeds, ")");
  labels.x = "evaluations";
  if (auto s = PlotLines(lines, labels, flags.out + "/compare.png"); !s.ok()) return ReportError(s);
  const std::string doc = absl::StrCat(
      "# GA against NLopt on the controllers\n\n", flags.robot, ", controllers mode, ", flags.evaluations,
      " evaluations per run (generation rows of ", flags.population, "), seeds 1..", flags.seeds,
      ". Physics: ", PhysicsLine(physics), ".\n\n", table, "\nConvergence curves: `compare.png`.\n");
  if (auto s = io::WriteFileAtomically(flags.out + "/compare.md", doc); !s.ok()) return ReportError(s);
  std::printf("%s", doc.c_str());
  return kExitOk;
}

}  // namespace

void RegisterPaper(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<PaperFlags>();
  auto* cmd = app.add_subcommand("paper", "Run the paper's table: robots x {controllers, coevolution} x seeds");
  cmd->add_option("--seeds", flags->seeds, "Seeds per cell (1..N)")->capture_default_str();
  cmd->add_option("--generations", flags->generations, "Generations per run")->capture_default_str();
  cmd->add_option("--population", flags->population, "Size of each population")->capture_default_str();
  cmd->add_option("--steps", flags->steps, "Control steps per evaluation (default 100)");
  cmd->add_option("--robots", flags->robots, "Robots")->delimiter(',')->capture_default_str();
  cmd->add_option("--out", flags->out, "Study directory (paper.md, ROBOT.png, a run directory per run)")
      ->capture_default_str();
  cmd->add_option("--threads", flags->threads, "Worker threads; 0 = all cores")->capture_default_str();
  cmd->add_option("--evaluator", flags->evaluator, kEvaluatorFlagHelp)->capture_default_str();
  cmd->callback([flags, exit_code] { *exit_code = RunPaper(*flags); });
}

void RegisterCompare(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<CompareFlags>();
  auto* cmd = app.add_subcommand("compare", "Compare the GA with NLopt algorithms on the controllers at equal budgets");
  cmd->add_option("--robot", flags->robot, "Built-in robot")->capture_default_str();
  cmd->add_option("--algorithms", flags->algorithms, "Comma-separated: ga and NLopt names")->capture_default_str();
  cmd->add_option("--evaluations", flags->evaluations, "Evaluations per run")->capture_default_str();
  cmd->add_option("--population", flags->population, "GA population and NLopt generation rows")->capture_default_str();
  cmd->add_option("--seeds", flags->seeds, "Seeds per algorithm (1..N)")->capture_default_str();
  cmd->add_option("--target", flags->target, "Target distance (cm) for evaluations-to-target")->capture_default_str();
  cmd->add_option("--steps", flags->steps, "Control steps per evaluation (default 100)");
  cmd->add_option("--out", flags->out, "Study directory (compare.md, compare.png, run directories)")
      ->capture_default_str();
  cmd->add_option("--threads", flags->threads, "Worker threads; 0 = all cores")->capture_default_str();
  cmd->add_option("--evaluator", flags->evaluator, kEvaluatorFlagHelp)->capture_default_str();
  cmd->callback([flags, exit_code] { *exit_code = RunCompare(*flags); });
}

}  // namespace coevo::cli
