// `coevo paper`: the paper's claim, tested: per robot, the controllers alone and the co-evolution
// at the paper's protocol and the controllers alone at the co-evolution's evaluations, seeds per
// arm, rank tests between the arms (also at matched evaluation counts, and the A/A row), Holm over
// every comparison and robot, the same tests at the check physics, over the second half of the
// run and in a second engine, the paper's Figs. 6c-9c and box plots.
// `coevo compare`: the GA against NLopt algorithms on the controllers at equal evaluation budgets.
// Both keep one run directory per run and skip runs of the same spec that have already completed,
// so a long study can be stopped, continued and spread over machines. The study itself (its design,
// runs, tests and tables) is api/study; here are its flags, its figures and its files.
#include <sys/stat.h>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/statistics.h"
#include "api/study/design.h"
#include "api/study/runs.h"
#include "api/study/tables.h"
#include "api/study/text.h"
#include "cli/commands.h"
#include "cli/plotting.h"
#include "io/message_file.h"
#include "optimizers/controller_optimizers.h"
#include "sim/params.h"

namespace coevo::cli {
namespace {

using api::Quantile;
using study::ArmCount;
using study::ArmGenerations;
using study::ArmRuns;
using study::BudgetKey;
using study::kArms;
using study::kSeedsPerArm;
using study::MedianIqr;
using study::PhysicsLine;
using study::RobotResult;
using study::StudyKey;
using study::StudyTests;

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

// Median over runs of a per-generation (or per-point) series, up to the shortest run; with
// `band`, also its interquartile range.
Series MedianSeries(const std::string& label, const std::vector<std::vector<double>>& runs,
                    const std::vector<double>& x, bool band = false) {
  Series s{label, {}, {}, {}, {}};
  size_t n = x.size();
  for (const auto& r : runs) n = std::min(n, r.size());
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> column;
    for (const auto& r : runs) column.push_back(r[i]);
    s.x.push_back(x[i]);
    s.y.push_back(Quantile(column, 0.5));
    if (band) {
      s.low.push_back(Quantile(column, 0.25));
      s.high.push_back(Quantile(column, 0.75));
    }
  }
  return s;
}

struct PaperFlags {
  study::StudyOptions study;
  // --params: FILE (every robot) or ROBOT=FILE (that robot), repeatable; unset fields take defaults.
  std::vector<std::string> params;
  std::string out = "paper";
  std::string markdown;  // also write the study's section into this file
  bool no_run = false;   // only tabulate the completed runs already there
  bool measure = false;  // simulate the measures the runs only read lack (a measure added since)
  std::string shard = "1/1";  // --shard K/N: run only every N-th seed from seed K
  int threads = 0;
  std::string evaluator = DefaultEvaluatorBackend();
};

// Reads the SimulationParams file `path` into `physics` (unset fields stay unset) and checks that
// they resolve to valid physics; errors name the flag, the file and the field.
absl::Status ReadPhysicsFlag(const std::string& path, v1::SimulationParams* physics) {
  if (path.empty()) return absl::OkStatus();
  if (auto s = ReadMessageFlag("--params", path, physics); !s.ok()) return s;
  if (auto s = sim::ValidateParams(sim::ResolveParams(*physics)); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("--params ", path, ": ", s.message()));
  }
  return absl::OkStatus();
}

// Reads --params into `f`: FILE for the study's physics, ROBOT=FILE for one robot's (an entry whose
// part before "=" holds no "/" or "."); each at most once, and ROBOT among --robots.
absl::Status ReadPaperPhysics(PaperFlags* f) {
  bool have_default = false;
  for (const auto& entry : f->params) {
    const size_t eq = entry.find('=');
    const bool per_robot = eq != std::string::npos && entry.find_first_of("/.") > eq;
    if (!per_robot) {
      if (have_default) {
        return absl::InvalidArgumentError(
            absl::StrCat("--params ", entry, ": a second file for every robot (name a robot: --params ROBOT=FILE)"));
      }
      have_default = true;
      if (auto s = ReadPhysicsFlag(entry, &f->study.physics); !s.ok()) return s;
      continue;
    }
    const std::string robot = entry.substr(0, eq);
    if (eq + 1 == entry.size()) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": no file after \"", robot, "=\""));
    }
    if (std::find(f->study.robots.begin(), f->study.robots.end(), robot) == f->study.robots.end()) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": ", robot, " is not among --robots (",
                                                     absl::StrJoin(f->study.robots, ","), ")"));
    }
    if (f->study.robot_physics.count(robot) > 0) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": a second file for ", robot));
    }
    if (auto s = ReadPhysicsFlag(entry.substr(eq + 1), &f->study.robot_physics[robot]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// Per robot with runs, its curves (median best so far and its interquartile band over the seeds,
// the paper's Figs. 6c-9c) and its box plot of the final bests of the arms with runs (each in its
// curve's colour), in its directory.
absl::Status PlotStudy(const study::StudyOptions& f, const std::vector<RobotResult>& results) {
  for (const auto& r : results) {
    if (!r.HasRuns()) continue;
    std::vector<Series> lines;
    std::vector<BoxGroup> boxes;
    for (size_t a = 0; a < ArmCount(f); ++a) {
      const ArmRuns& arm = r.arms[a];
      std::vector<std::vector<double>> curves;
      std::vector<double> x;
      for (const auto& run : arm.runs) {
        curves.push_back(run.best_so_far);
        if (x.empty() || run.evaluations.size() < x.size()) {
          x.clear();
          for (long long e : run.evaluations) x.push_back(static_cast<double>(e));
        }
      }
      // Each arm in its own colour in both figures, whichever arms have runs.
      const int colour = static_cast<int>(a % 8 + 1);
      lines.push_back(MedianSeries(absl::StrCat(kArms[a].short_label, " (", ArmGenerations(f, kArms[a]),
                                                " generations, ", arm.runs.size(), " seeds)"),
                                   curves, x, /*band=*/true));
      lines.back().colour = colour;
      // An arm with no run yet has no box: its column would be empty, its label crowd the others'.
      if (!arm.runs.empty()) boxes.push_back({kArms[a].short_label, arm.Finals(), colour});
    }
    PlotLabels labels;
    labels.title = absl::StrCat(r.robot, ": best distance so far, median and interquartile range over the seeds");
    labels.x = "evaluations";
    if (auto s = PlotLines(lines, labels, absl::StrCat(r.dir, "/", r.robot, ".png")); !s.ok()) {
      return s;
    }
    PlotLabels box_labels;
    box_labels.title = absl::StrCat(r.robot, ": final best distance of each run (", BudgetKey(f, r.robot), ")");
    box_labels.x = "arm";
    if (auto s = PlotBoxes(boxes, box_labels, absl::StrCat(r.dir, "/", r.robot, "-box.png")); !s.ok()) {
      return s;
    }
  }

  return absl::OkStatus();
}

int RunPaper(const PaperFlags& given) {
  PaperFlags flags = given;
  if (flags.study.robots.empty()) return ReportError(absl::InvalidArgumentError("--robots: name at least one robot"));
  for (size_t i = 0; i < flags.study.robots.size(); ++i) {
    if (flags.study.robots[i].empty()) return ReportError(absl::InvalidArgumentError("--robots: an empty robot name"));
    // Twice, a robot would be tested twice, and Holm's correction would count it twice.
    if (std::find(flags.study.robots.begin(), flags.study.robots.begin() + i, flags.study.robots[i]) != flags.study.robots.begin() + i) {
      return ReportError(absl::InvalidArgumentError(absl::StrCat("--robots: ", flags.study.robots[i], " named twice")));
    }
  }
  if (auto s = ReadPaperPhysics(&flags); !s.ok()) return ReportError(s);
  if (flags.study.seeds < 1 || flags.study.seeds >= kSeedsPerArm) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat("--seeds: must be in [1, ", kSeedsPerArm - 1, "]")));
  }
  if (flags.study.generations < 1) return ReportError(absl::InvalidArgumentError("--generations: must be at least 1"));
  if (flags.study.population < 1) return ReportError(absl::InvalidArgumentError("--population: must be at least 1"));
  if (auto s = study::ValidateRunArms(flags.study, "--arms"); !s.ok()) return ReportError(s);
  if (auto s = study::ParseShard(flags.shard, "--shard", &flags.study); !s.ok()) return ReportError(s);
  const std::string study_dir = absl::StrCat(flags.out, "/", StudyKey(flags.study));
  if (auto s = study::PrepareStudyDirectories(flags.study, flags.out, flags.no_run); !s.ok()) return ReportError(s);
  InterruptGuard interrupts;
  auto backend = EvaluatorBackend(flags.evaluator);
  if (!backend.ok()) return ReportError(backend.status());
  study::Runner runner{*std::move(backend), flags.threads, &g_stop, [](const std::string& line) {
                         std::fprintf(stderr, "%s", line.c_str());
                       }};
  runner.measure_read_runs = flags.measure;
  auto collected = study::CollectStudy(flags.study, flags.out, flags.no_run, runner);
  if (!collected.ok()) return StudyStopped(collected.status());
  const std::vector<RobotResult>& results = *collected;
  const StudyTests tests = study::RunTests(flags.study, results);

  if (auto s = PlotStudy(flags.study, results); !s.ok()) return ReportError(s);

  const std::string doc = study::StudyDocument(flags.study, results, tests, study_dir);
  if (auto s = io::WriteFileAtomically(study_dir + "/paper.md", doc); !s.ok()) return ReportError(s);
  if (!flags.markdown.empty()) {
    const std::string link_dir = std::filesystem::path(flags.markdown).parent_path().string();
    const std::string section = study::PaperSection(flags.study, results, tests, study_dir, link_dir);
    if (auto s = study::WriteMarkdownSection(flags.markdown, StudyKey(flags.study), section); !s.ok()) return ReportError(s);
  }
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
  std::string params_file;  // --params: physics of every run; unset fields take defaults
  std::string out = "compare";
  int threads = 0;
  std::string evaluator = DefaultEvaluatorBackend();
};

// The spec of one compare run; INVALID_ARGUMENT names the algorithm or the field it got wrong.
absl::StatusOr<v1::ExperimentSpec> CompareSpec(const CompareFlags& flags, const v1::SimulationParams& physics,
                                               const std::string& algorithm, int seed) {
  v1::ExperimentSpec spec;
  spec.set_name(absl::StrCat(flags.robot, "-", algorithm, "-seed", seed));
  spec.set_robot(flags.robot);
  spec.set_mode(v1::MODE_CONTROLLERS);
  if (auto s = opt::ChooseControllerOptimizer(algorithm, &spec); !s.ok()) return s;
  spec.set_generations(0);
  spec.set_evaluations(flags.evaluations);
  for (const auto& row : opt::ControllerOptimizers()) row.set_population(flags.population, &spec);
  spec.set_seed(seed);
  *spec.mutable_physics() = physics;
  if (flags.steps) spec.mutable_physics()->set_control_steps(*flags.steps);
  if (auto prepared = api::PrepareExperiment(spec); !prepared.ok()) return prepared.status();
  return spec;
}

int RunCompare(const CompareFlags& flags) {
  v1::SimulationParams given_physics;
  if (auto s = ReadPhysicsFlag(flags.params_file, &given_physics); !s.ok()) return ReportError(s);
  if (flags.seeds < 1) return ReportError(absl::InvalidArgumentError("--seeds: must be at least 1"));
  if (flags.evaluations < 1) return ReportError(absl::InvalidArgumentError("--evaluations: must be at least 1"));
  if (!std::isfinite(flags.target) || flags.target <= 0) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat("--target: ", flags.target, " must be a positive distance (cm)")));
  }
  const std::vector<std::string> algorithms = absl::StrSplit(flags.algorithms, ',', absl::SkipEmpty());
  if (algorithms.empty()) return ReportError(absl::InvalidArgumentError("--algorithms: names no algorithm"));
  // Every run's spec, checked before anything runs or is written: a misspelled robot or algorithm
  // costs no run.
  std::vector<std::vector<v1::ExperimentSpec>> specs;
  for (const auto& algorithm : algorithms) {
    specs.emplace_back();
    for (int seed = 1; seed <= flags.seeds; ++seed) {
      auto spec = CompareSpec(flags, given_physics, algorithm, seed);
      if (!spec.ok()) return ReportError(spec.status());
      specs.back().push_back(*std::move(spec));
    }
  }
  auto backend = EvaluatorBackend(flags.evaluator);
  if (!backend.ok()) return ReportError(backend.status());
  if (auto s = study::MakeDirectory(flags.out); !s.ok()) return ReportError(s);
  InterruptGuard interrupts;
  const study::Runner runner{*std::move(backend), flags.threads, &g_stop, [](const std::string& line) {
                               std::fprintf(stderr, "%s", line.c_str());
                             }};
  std::string table = absl::StrCat(
      "| algorithm | final best, median [IQR] (cm) | runs reaching ", flags.target,
      " cm | evaluations to reach it, median |\n|---|---:|---:|---:|\n");
  std::vector<Series> lines;
  const v1::SimulationParams physics = api::ResolveSpec(specs.front().front()).physics();
  for (size_t a = 0; a < algorithms.size(); ++a) {
    const std::string& algorithm = algorithms[a];
    std::vector<double> finals, to_target;
    std::vector<std::vector<double>> curves;
    std::vector<double> x;
    for (const v1::ExperimentSpec& spec : specs[a]) {
      auto curve = study::RunOrReuse(spec, absl::StrCat(flags.out, "/", spec.name()), runner);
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
  auto* cmd = app.add_subcommand(
      "paper", "The paper's claim, tested: robots x {controllers, co-evolution, controllers at equal evaluations} "
               "x seeds, with rank tests");
  cmd->add_option("--seeds", flags->study.seeds, "Seeds per arm and robot (1..N)")->capture_default_str();
  cmd->add_option("--generations", flags->study.generations,
                  "Generations of the paper's protocol (controllers at equal evaluations: twice as many)")
      ->capture_default_str();
  cmd->add_option("--population", flags->study.population, "Size of each population")->capture_default_str();
  AddStepsFlag(cmd, &flags->study.steps);
  cmd->add_option("--params", flags->params,
                  "SimulationParams FILE for every robot, or ROBOT=FILE for one robot's runs (repeat it; an entry "
                  "with no / or . before its first = is ROBOT=FILE: write ./a=b.json for such a file); unset "
                  "fields take defaults. Other physics than the defaults name the directory of the runs: "
                  "gG-pP-RATEhz-ITERATIONSit[-xHASH] in the Bullet hinge world, gG-pP-RATEhz-ENGINE[-xHASH] in "
                  "another; robots at different physics put paper.md into "
                  "gG-pP-per-robot-xHASH");
  cmd->add_option("--robots", flags->study.robots, "Robots")->delimiter(',')->capture_default_str();
  cmd->add_option("--out", flags->out,
                  "Studies' directory: OUT/gG-pP[-sS][physics] holds a run directory per run of the robots at that "
                  "budget and physics, ROBOT.png, ROBOT-box.png and (robots at one physics) paper.md")
      ->capture_default_str();
  cmd->add_option("--markdown", flags->markdown,
                  "Also write the study's tables and figures into FILE, between its markers for the study's "
                  "directory name (appended when FILE has none)");
  cmd->add_flag("--no-run", flags->no_run, "Run nothing: tabulate the completed runs already under --out");
  cmd->add_flag("--measure", flags->measure,
                "Also simulate, and keep in their directories, the measures of the best pairs (in the second engine, "
                "turned 45°, and the second half of a run written before that was measured) that the runs this "
                "invocation only reads lack (with --no-run: every run; a study written before a measure existed "
                "gains it, and no run is run)");
  cmd->add_flag("--ablations", flags->study.ablations,
                "Also the ablation arms: the controllers alone at equal evaluations from the co-evolved pose of the "
                "same seed index and from a random pose, co-evolution against random configurations, and one GA over "
                "the joint genome at equal evaluations");
  cmd->add_option("--arms", flags->study.run_arms,
                  "Run only these arms' missing runs (ids as in the run directories' names: controllers, coevolution, "
                  "controllers-equal, and with --ablations controllers-coevolved-pose, controllers-random-pose, "
                  "coevolution-random-configurations, joint); the other arms' completed runs are tabulated all the same")
      ->delimiter(',');
  cmd->add_option("--shard", flags->shard,
                  "K/N: run only the missing runs of seeds K, K+N, K+2N, ... (every arm of each), so that N "
                  "machines share a study without running a seed twice; the other seeds' completed runs are "
                  "tabulated all the same (copy the run directories together, then --no-run)")
      ->capture_default_str();
  AddThreadsFlag(cmd, &flags->threads);
  AddEvaluatorFlag(cmd, &flags->evaluator);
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
  AddStepsFlag(cmd, &flags->steps);
  cmd->add_option("--params", flags->params_file, "SimulationParams file for every run; unset fields take defaults");
  cmd->add_option("--out", flags->out, "Study directory (compare.md, compare.png, run directories)")
      ->capture_default_str();
  AddThreadsFlag(cmd, &flags->threads);
  AddEvaluatorFlag(cmd, &flags->evaluator);
  cmd->callback([flags, exit_code] { *exit_code = RunCompare(*flags); });
}

}  // namespace coevo::cli
