// `coevo paper`: the paper's claim, tested: per robot, the controllers alone and the co-evolution
// at the paper's protocol and the controllers alone at the co-evolution's evaluations, seeds per
// arm, rank tests between the arms (also at matched evaluation counts, and the A/A row), Holm over
// every comparison and robot, the same tests at the check physics, over the second half of the
// run and in a second engine, the paper's Figs. 6c-9c and box plots.
// `coevo compare`: the GA against NLopt algorithms on the controllers at equal evaluation budgets.
// Both keep one run directory per run and skip runs of the same spec that have already completed,
// so a long study can be stopped, continued and spread over machines.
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
#include "api/statistics.h"
#include "api/experiment_spec.h"
#include "api/local_run.h"
#include "eval/evaluator.h"
#include "cli/commands.h"
#include "cli/plotting.h"
#include "cli/run_files.h"
#include "io/message_file.h"
#include "model/motion.h"
#include "model/random.h"
#include "model/robot.h"
#include "optimizers/controller_optimizers.h"
#include "sim/engines.h"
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

using api::Quantile;

// "median [first quartile, third quartile]" in `format`, or "-" for no values.
std::string MedianIqr(const std::vector<double>& v, const char* format = "%.2f") {
  if (v.empty()) return "-";
  const std::string f = absl::StrCat(format, " [", format, ", ", format, "]");
  char buf[128];
  std::snprintf(buf, sizeof buf, f.c_str(), Quantile(v, 0.5), Quantile(v, 0.25), Quantile(v, 0.75));
  return buf;
}

// `value` in `format`, or "-" when it is NaN; a value that prints as zero prints without a minus.
std::string Format(double value, const char* format) {
  if (std::isnan(value)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  if (value < 0 && std::string(buf).find_first_of("123456789") == std::string::npos) {
    std::snprintf(buf, sizeof buf, format, 0.0);
  }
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

// OK when `dir` holds no spec.json or the one `spec` resolves to; FAILED_PRECONDITION naming the
// first difference otherwise (a study's directory reused with other flags, or after a default
// changed), so that a run is never counted under a spec it did not run.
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

// Runs `spec` into `dir` unless a completed run of the same spec is already there; returns its
// curve.
absl::StatusOr<RunCurve> RunOrReuse(const v1::ExperimentSpec& spec, const std::string& dir, int threads,
                                    const std::string& evaluator) {
  if (Completed(dir)) {
    if (auto s = SameSpec(spec, dir); !s.ok()) return s;
  }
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

std::string PhysicsLine(const v1::SimulationParams& p) {
  const std::string numerics =
      p.engine() == v1::ENGINE_BULLET_HINGE
          ? absl::StrCat(p.solver_iterations(), " solver iterations, joint ERP ", p.erp(),
                         ", penetration split below ", p.split_impulse_depth_cm(), " cm")
          : absl::StrCat("servo velocity gain ", p.mujoco().servo_velocity_gain_kg_cm2_s(),
                         " kg*cm^2/s, contact time constant ", p.mujoco().contact_time_constant_s(), " s");
  return absl::StrCat("timestep ", p.timestep_s(), " s, ", p.control_steps(), " control steps of ",
                      p.control_period_s(), " s, settle ", p.settle_time_s(), " s, ", numerics, ", friction ",
                      p.friction(), ", module mass ", p.module_mass_kg(), " kg, servo ", p.servo_max_torque_ncm(),
                      " N*cm / ", p.servo_max_speed_deg_s(), " deg/s / gain ", p.servo_gain_per_s(),
                      " 1/s, self-collision ", p.self_collision() ? "on" : "off", ", engine ", sim::EngineLabel(p));
}

struct PaperFlags {
  int seeds = 10;
  unsigned generations = 100;
  unsigned population = 60;
  std::optional<unsigned> steps;
  // --params: FILE (every robot) or ROBOT=FILE (that robot), repeatable; unset fields take defaults.
  std::vector<std::string> params;
  v1::SimulationParams physics;                              // of the robots no ROBOT=FILE names
  std::map<std::string, v1::SimulationParams> robot_physics;  // from the ROBOT=FILE ones
  std::vector<std::string> robots = {"worm5", "linear7", "quadruped16", "spider17"};
  std::string out = "paper";
  std::string markdown;  // also write the study's section into this file
  bool no_run = false;   // only tabulate the completed runs already there
  bool ablations = false;  // also the arms that separate the search space from the method
  int threads = 0;
  std::string evaluator = "bullet";
};

struct PaperFigure {
  const char* robot;
  double controllers_cm;
  double coevolution_cm;
};
constexpr unsigned kPaperGenerations = 100, kPaperPopulation = 60;  // its Tables I and II
constexpr PaperFigure kPaper[] = {{"worm5", 20.96, 54.48},
                                  {"linear7", 37.45, 65.48},
                                  {"quadruped16", 42.56, 69.64},
                                  {"spider17", 31.80, 94.58}};

// The study's three arms. Co-evolution evaluates both populations every generation, so it makes
// twice the evaluations of controllers alone at the same generations; the third arm gives the
// controllers alone the co-evolution's number of evaluations (twice the generations).
struct Arm {
  const char* id;     // in run directory names
  const char* short_label;
  v1::ExperimentMode mode;
  unsigned generation_factor;
  v1::ConfigurationOptimizer configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_UNSPECIFIED;
};
// The ablations (--ablations) give the controllers alone the co-evolution's evaluations from
// another starting pose: the one the co-evolution run of the same seed index found (its best
// pair's motion sequence applied to the base), or one a random motion sequence makes. Co-evolution
// that beats the first is more than a searched starting pose; a random pose that beats the base
// says any pose change helps. The third ablation co-evolves the controllers against configurations
// that learn nothing (CONFIGURATION_OPTIMIZER_RANDOM: motion sequences drawn anew every
// generation): co-evolution that beats it gains from evolving the configuration, not from
// varying it.
constexpr Arm kArms[] = {
    {"controllers", "controllers", v1::MODE_CONTROLLERS, 1},
    {"coevolution", "co-evolution", v1::MODE_COEVOLUTION, 1},
    {"controllers-equal", "controllers, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"controllers-coevolved-pose", "controllers from the co-evolved pose, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"controllers-random-pose", "controllers from a random pose, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"coevolution-random-configurations", "co-evolution against random configurations", v1::MODE_COEVOLUTION, 1,
     v1::CONFIGURATION_OPTIMIZER_RANDOM},
};
constexpr size_t kArmCount = std::size(kArms);
enum ArmIndex : size_t {
  kControllers = 0,
  kCoevolution = 1,
  kControllersEqual = 2,
  kCoevolvedPose = 3,
  kRandomPose = 4,
  kRandomConfigurations = 5
};
constexpr size_t kPaperArmCount = 3;  // the arms before the ablations

// The pairs of arms compared: first against second, the first read at the evaluations of
// `first_read_at`'s budget (its best so far then; the first arm itself: at its end), so that arms
// of different budgets also compare at equal evaluations. Reading part way is possible for the
// best distance only: a run keeps no other best pair than its last.
struct Comparison {
  ArmIndex first, second, first_read_at;
  const char* label;
};
enum ComparisonIndex : size_t { kPrimary = 0, kProtocol = 1, kCoevolutionEarly = 2, kAA = 3, kLonger = 4, kFirstAblation = 5 };
constexpr Comparison kComparisons[] = {
    {kCoevolution, kControllersEqual, kCoevolution,
     "co-evolution against controllers at equal evaluations (the primary endpoint)"},
    {kCoevolution, kControllers, kCoevolution, "co-evolution against controllers, the paper's protocol (equal generations)"},
    {kCoevolution, kControllers, kControllers,
     "co-evolution at the protocol's controllers' evaluations (half its budget) against them"},
    {kControllersEqual, kControllers, kControllers,
     "A/A: controllers at equal evaluations, read at the protocol's budget, against the protocol's controllers"},
    {kControllersEqual, kControllers, kControllersEqual, "controllers: twice the generations against the paper's protocol"},
    {kCoevolution, kCoevolvedPose, kCoevolution, "ablation: co-evolution against controllers from its own best pose"},
    {kCoevolution, kRandomPose, kCoevolution, "ablation: co-evolution against controllers from a random pose"},
    {kCoevolvedPose, kControllersEqual, kCoevolvedPose,
     "ablation: controllers from the co-evolved pose against controllers from the base"},
    {kRandomPose, kControllersEqual, kRandomPose, "ablation: controllers from a random pose against controllers from the base"},
    {kCoevolution, kRandomConfigurations, kCoevolution, "ablation: co-evolution against co-evolution with random configurations"},
};
constexpr size_t kComparisonCount = std::size(kComparisons);

size_t ArmCount(const PaperFlags& f) { return f.ablations ? kArmCount : kPaperArmCount; }
size_t ComparisonCount(const PaperFlags& f) { return f.ablations ? kComparisonCount : kFirstAblation; }
constexpr double kAlpha = 0.05;

// The arms' seeds are disjoint (controllers 1..N, co-evolution 1001.., controllers at equal
// evaluations 2001..), so that the arms are the independent samples the rank test assumes: with
// a shared seed, the controllers at equal evaluations would repeat the protocol's run for its
// first generations, and the co-evolution would start from the same controllers.
constexpr int kSeedsPerArm = 1000;
int ArmSeed(size_t arm, int k) { return static_cast<int>(arm) * kSeedsPerArm + k; }
constexpr std::uint64_t kBootstrapSeed = 1;

const PaperFigure* PaperFigureOf(const std::string& robot) {
  for (const auto& p : kPaper) {
    if (robot == p.robot) return &p;
  }
  return nullptr;
}

std::uint64_t ArmGenerations(const PaperFlags& f, const Arm& arm) { return std::uint64_t{f.generations} * arm.generation_factor; }

std::uint64_t ArmEvaluations(const PaperFlags& f, const Arm& arm) {
  const std::uint64_t per_generation =
      arm.mode == v1::MODE_COEVOLUTION ? 2 * std::uint64_t{f.population} : std::uint64_t{f.population};
  return ArmGenerations(f, arm) * per_generation;
}

std::string ArmBudget(const PaperFlags& f, const Arm& arm) {
  return absl::StrCat(ArmGenerations(f, arm), " generations of ", f.population, ", ", ArmEvaluations(f, arm),
                      " evaluations");
}

// FNV-1a of `bytes`, lower 32 bits in 8 hex digits: stable across platforms and versions, for
// directory names.
std::string Hash8(const std::string& bytes) {
  std::uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08llx", static_cast<unsigned long long>(hash & 0xffffffffull));
  return hex;
}

// "" for the default physics; otherwise "-{rate}hz-{iterations}it" and, when any other field differs
// from its default, "-x" and 8 hex digits of a hash of those fields. The control steps are the
// key's own "-s" part.
std::string PhysicsKey(const v1::SimulationParams& given) {
  v1::SimulationParams physics = given;
  physics.clear_control_steps();
  const v1::SimulationParams resolved = sim::ResolveParams(physics);
  if (google::protobuf::util::MessageDifferencer::Equals(resolved, sim::ResolveParams({}))) return "";
  // The Bullet hinge world is keyed by its iterations, as every study made before there were
  // engines ("-1920hz-60it"); another engine by its name ("-960hz-mujoco"). The rest is compared
  // with that engine's defaults.
  v1::SimulationParams engine_only;
  engine_only.set_engine(resolved.engine());
  const v1::SimulationParams defaults = sim::ResolveParams(engine_only);
  const bool bullet = resolved.engine() == v1::ENGINE_BULLET_HINGE;
  const sim::EngineInfo* engine = sim::FindEngine(resolved.engine());
  std::string key = absl::StrCat("-", Format(1.0 / resolved.timestep_s(), "%.4g"), "hz-",
                                 bullet ? absl::StrCat(resolved.solver_iterations(), "it")
                                        : std::string(engine != nullptr ? engine->name : "engine"));
  // Only the fields that differ from their defaults enter the hash, so that a field added to the
  // schema later (taking its default) leaves the keys of committed studies as they are.
  v1::SimulationParams rest = resolved;
  rest.clear_timestep_s();
  rest.clear_engine();
  if (bullet) rest.clear_solver_iterations();
  const auto* reflection = rest.GetReflection();
  const auto* descriptor = rest.GetDescriptor();
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const auto* field = descriptor->field(i);
    v1::SimulationParams a, b;
    reflection->SwapFields(&a, &rest, {field});  // move the field out of `rest` into `a`
    b.CopyFrom(defaults);
    for (int j = 0; j < descriptor->field_count(); ++j) {
      if (j != i) b.GetReflection()->ClearField(&b, descriptor->field(j));
    }
    if (!google::protobuf::util::MessageDifferencer::Equals(a, b)) reflection->SwapFields(&a, &rest, {field});
  }
  if (rest.ByteSizeLong() > 0) {
    std::string bytes;
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    rest.SerializeToCodedStream(&coded);
    coded.Trim();
    absl::StrAppend(&key, "-x", Hash8(bytes));
  }
  return key;
}

// The physics `robot` runs at: its own --params ROBOT=FILE, or the study's.
const v1::SimulationParams& PhysicsOf(const PaperFlags& f, const std::string& robot) {
  const auto it = f.robot_physics.find(robot);
  return it == f.robot_physics.end() ? f.physics : it->second;
}

// The control steps of `robot`'s runs when --steps or its --params file sets them.
std::optional<unsigned> StepsOf(const PaperFlags& f, const std::string& robot) {
  if (f.steps) return f.steps;
  const v1::SimulationParams& physics = PhysicsOf(f, robot);
  if (physics.has_control_steps()) return physics.control_steps();
  return std::nullopt;
}

std::string GenerationsKey(const PaperFlags& f) { return absl::StrCat("g", f.generations, "-p", f.population); }

// The directory under --out that holds `robot`'s runs: one per budget and physics (its control
// steps as "-sS"), so that studies accumulate side by side and never mix, and a robot's runs are
// reused by any study of that budget that runs it at the same physics.
std::string BudgetKey(const PaperFlags& f, const std::string& robot) {
  const std::optional<unsigned> steps = StepsOf(f, robot);
  return absl::StrCat(GenerationsKey(f), steps ? absl::StrCat("-s", *steps) : "", PhysicsKey(PhysicsOf(f, robot)));
}

bool OnePhysics(const PaperFlags& f) {
  for (const auto& robot : f.robots) {
    if (BudgetKey(f, robot) != BudgetKey(f, f.robots.front())) return false;
  }
  return true;
}

// The study's own key (its paper.md's directory, its --markdown markers): the robots' directory when
// they all run at one physics; otherwise "gG-pP[-sS]-per-robot-x" and a hash of the robots' keys.
std::string StudyKey(const PaperFlags& f) {
  if (OnePhysics(f)) return BudgetKey(f, f.robots.front());
  std::vector<std::string> pairs;
  for (const auto& robot : f.robots) pairs.push_back(absl::StrCat(robot, "=", BudgetKey(f, robot)));
  std::sort(pairs.begin(), pairs.end());
  return absl::StrCat(GenerationsKey(f), f.steps ? absl::StrCat("-s", *f.steps) : "", "-per-robot-x",
                      Hash8(absl::StrJoin(pairs, ";")));
}

// The spec of one run: the budget in generations and in evaluations (they end together).
v1::ExperimentSpec ArmSpec(const PaperFlags& f, const std::string& robot, const Arm& arm, int seed) {
  // `seed` is the run's own (ArmSeed).
  v1::ExperimentSpec spec;
  spec.set_name(absl::StrCat(robot, "-", arm.id, "-seed", seed));
  spec.set_robot(robot);
  spec.set_mode(arm.mode);
  spec.set_generations(static_cast<std::uint32_t>(ArmGenerations(f, arm)));
  spec.set_evaluations(ArmEvaluations(f, arm));
  spec.mutable_configuration_ga()->set_population_size(f.population);
  spec.mutable_controller_ga()->set_population_size(f.population);
  spec.set_seed(seed);
  if (arm.configuration_optimizer != v1::CONFIGURATION_OPTIMIZER_UNSPECIFIED) {
    spec.set_configuration_optimizer(arm.configuration_optimizer);
  }
  *spec.mutable_physics() = PhysicsOf(f, robot);
  if (f.steps) spec.mutable_physics()->set_control_steps(*f.steps);
  return spec;
}

// What a run's best pair did beyond its fitness: the measures the study tests besides it.
struct RunMeasures {
  std::optional<double> net_cm;          // from the settled start (best.json)
  std::optional<double> second_half_cm;  // over the second half of the run
  std::optional<double> second_engine_cm;  // in sim::SecondEngineParams (second_engine.json)
};

// A best pair locomotes when the second half of its run covers at least this share of its net
// distance: a steady gait covers half, a single fold or fall forward at the start none.
constexpr double kLocomotionShare = 0.25;
std::optional<bool> Locomotes(const RunMeasures& m) {
  if (!m.net_cm || !m.second_half_cm) return std::nullopt;
  return *m.net_cm > 0 && *m.second_half_cm >= kLocomotionShare * *m.net_cm;
}

// What the study keeps of one arm of one robot: its completed runs.
struct ArmRuns {
  std::vector<RunCurve> runs;
  std::vector<RunMeasures> measures;  // one per run
  int missing = 0;
  std::vector<double> Finals() const {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.summary.best_distance_cm());
    return v;
  }
  // What the runs made and took, as their summary.json files record it.
  double Evaluations() const {
    double total = 0;
    for (const auto& r : runs) total += static_cast<double>(r.summary.evaluations());
    return total;
  }
  double WallSeconds() const {
    double total = 0;
    for (const auto& r : runs) total += r.summary.wall_s();
    return total;
  }
  // The same best pairs re-simulated at the check physics (of the runs that recorded it).
  std::vector<double> CheckFinals() const {
    std::vector<double> v;
    for (const auto& r : runs) {
      if (r.summary.has_best_check_distance_cm()) v.push_back(r.summary.best_check_distance_cm());
    }
    return v;
  }
  template <typename Field>
  std::vector<double> Of(Field field) const {
    std::vector<double> v;
    for (const auto& m : measures) {
      if (const std::optional<double> x = m.*field; x) v.push_back(*x);
    }
    return v;
  }
  // The best distance so far of every run after `evaluations` evaluations (its last generation
  // that ended within them); runs with no such generation are left out.
  std::vector<double> BestSoFarAt(std::uint64_t evaluations) const {
    std::vector<double> v;
    for (const auto& r : runs) {
      std::optional<double> best;
      for (size_t g = 0; g < r.evaluations.size() && g < r.best_so_far.size(); ++g) {
        if (static_cast<std::uint64_t>(r.evaluations[g]) <= evaluations) best = r.best_so_far[g];
      }
      if (best) v.push_back(*best);
    }
    return v;
  }
  // "k of n" runs whose best pair locomotes, of the runs that recorded both distances.
  std::string LocomotingShare() const {
    int yes = 0, known = 0;
    for (const auto& m : measures) {
      if (const std::optional<bool> l = Locomotes(m); l) {
        ++known;
        yes += *l ? 1 : 0;
      }
    }
    return known == 0 ? "-" : absl::StrCat(yes, " of ", known);
  }
};

// What the tests compare: the runs' best distances, the same pairs at the check physics (a verdict
// that rests on the solver's error does not hold there), over the second half of the run (what a
// fold at the start does not earn) and in a second engine (a verdict about the robots, not about
// one model of their physics).
enum Measure : size_t { kBestDistance = 0, kCheckDistance = 1, kSecondHalf = 2, kSecondEngine = 3 };
constexpr size_t kMeasureCount = 4;
constexpr const char* kMeasureLabels[] = {"the best distance", "at the check physics", "over the second half",
                                          "in the second engine"};

// The values `arm` (`read_at`'s budget when it is not the arm itself) gives the tests under measure
// `m`; nullopt when that is not testable: a best pair part way through a run under any measure
// but the best distance.
std::optional<std::vector<double>> MeasureOf(const PaperFlags& f, const ArmRuns& arm, ArmIndex arm_index,
                                             ArmIndex read_at, Measure m) {
  if (read_at != arm_index) {
    if (m != kBestDistance) return std::nullopt;
    return arm.BestSoFarAt(ArmEvaluations(f, kArms[read_at]));
  }
  switch (m) {
    case kBestDistance: return arm.Finals();
    case kCheckDistance: return arm.CheckFinals();
    case kSecondHalf: return arm.Of(&RunMeasures::second_half_cm);
    case kSecondEngine: return arm.Of(&RunMeasures::second_engine_cm);
  }
  return std::nullopt;
}

struct RobotResult {
  std::string robot;
  std::string dir;               // its runs' study directory
  v1::SimulationParams physics;  // resolved, as its runs' specs hold it
  std::array<ArmRuns, kArmCount> arms;
  bool HasRuns() const {
    return std::any_of(arms.begin(), arms.end(), [](const ArmRuns& a) { return !a.runs.empty(); });
  }
};

struct TestResult {
  api::MannWhitney u;
  double a12 = std::numeric_limits<double>::quiet_NaN();
  api::Interval ci{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  double median_difference = std::numeric_limits<double>::quiet_NaN();
  double p_holm = std::numeric_limits<double>::quiet_NaN();
  bool tested = false;
  bool testable = true;  // false: the measure has no value part way through a run
  size_t n_first = 0, n_second = 0;  // the runs tested of each arm
};

// Per measure and comparison, a test per robot.
using StudyTests = std::array<std::array<std::vector<TestResult>, kComparisonCount>, kMeasureCount>;

std::string Verdict(const TestResult& t) {
  if (!t.tested || std::isnan(t.p_holm)) return "-";
  if (t.p_holm >= kAlpha) return "no difference detected";
  return t.a12 > 0.5 ? "better" : "worse";
}

// "verdict (p Holm, A12, difference [CI] cm)".
std::string VerdictCell(const TestResult& t) {
  if (!t.tested) return "-";
  return absl::StrCat("**", Verdict(t), "** (p ", Format(t.p_holm, "%.3g"), " after Holm, A12 ", Format(t.a12, "%.2f"),
                      ", ", Format(t.median_difference, "%+.2f"), " cm [", Format(t.ci.low, "%.2f"), ", ",
                      Format(t.ci.high, "%.2f"), "])");
}

std::string CheckPhysicsLine(const v1::SimulationParams& p) {
  const v1::SimulationParams c = sim::CheckParams(p);
  if (c.engine() != v1::ENGINE_BULLET_HINGE) return absl::StrCat("timestep ", c.timestep_s(), " s, ", sim::EngineLabel(c));
  return absl::StrCat("timestep ", c.timestep_s(), " s, ", c.solver_iterations(), " solver iterations");
}

// `target` relative to the directory `from_dir`, for links in a markdown file there.
std::string RelativeTo(const std::string& target, const std::string& from_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path t = fs::weakly_canonical(fs::absolute(target), ec);
  const fs::path d = fs::weakly_canonical(fs::absolute(from_dir.empty() ? "." : from_dir), ec);
  const fs::path rel = t.lexically_relative(d);
  return rel.empty() ? target : rel.generic_string();
}

// The tests of one measure: a row per comparison and robot.
std::string TestsTable(const PaperFlags& f, const std::vector<RobotResult>& results,
                       const std::array<std::vector<TestResult>, kComparisonCount>& tests) {
  std::string s =
      "| robot | first against second | runs | U | p | method | p after Holm | A12 | difference of medians [95% CI] "
      "(cm) | verdict |\n|---|---|---:|---:|---:|---|---:|---:|---:|---|\n";
  for (size_t c = 0; c < ComparisonCount(f); ++c) {
    for (size_t i = 0; i < results.size(); ++i) {
      const TestResult& t = tests[c][i];
      absl::StrAppend(&s, "| ", results[i].robot, " | ", kComparisons[c].label, " | ");
      if (!t.testable) {
        absl::StrAppend(&s, "- | no best pair kept part way | - | - | - | - | - | - |\n");
        continue;
      }
      absl::StrAppend(&s, t.n_first, " / ", t.n_second, " | ");
      if (!t.tested) {
        absl::StrAppend(&s, "- | - | - | - | - | - | - |\n");
        continue;
      }
      absl::StrAppend(&s, Format(t.u.u, "%g"), " | ", Format(t.u.p, "%.3g"), " | ", t.u.Method(), " | ",
                      Format(t.p_holm, "%.3g"), " | ", Format(t.a12, "%.2f"), " | ",
                      Format(t.median_difference, "%+.2f"), " [", Format(t.ci.low, "%.2f"), ", ",
                      Format(t.ci.high, "%.2f"), "] | ", Verdict(t), " |\n");
    }
  }
  return s;
}

// Per robot, how the two engines rank the same best pairs (every arm's): Spearman's rho of the
// distances at the run's physics against the second engine's, and the median ratio.
std::string EngineAgreementTable(const std::vector<RobotResult>& results) {
  std::string s = "| robot | best pairs | Spearman rho | median distance in the second engine / at the run's physics |\n"
                  "|---|---:|---:|---:|\n";
  for (const auto& r : results) {
    std::vector<double> here, there, ratio;
    for (const auto& arm : r.arms) {
      for (size_t k = 0; k < arm.runs.size(); ++k) {
        if (!arm.measures[k].second_engine_cm) continue;
        here.push_back(arm.runs[k].summary.best_distance_cm());
        there.push_back(*arm.measures[k].second_engine_cm);
        if (here.back() > 0) ratio.push_back(there.back() / here.back());
      }
    }
    absl::StrAppend(&s, "| ", r.robot, " | ", here.size(), " | ",
                    here.size() >= 3 ? Format(api::SpearmanRho(here, there), "%.2f") : "-", " | ",
                    ratio.empty() ? "-" : Format(Quantile(ratio, 0.5), "%.2f"), " |\n");
  }
  return s;
}

// The evaluations the missing runs would make, and the hours they would take at the evaluations
// per second that the completed runs of their arm (else of their robot) recorded.
std::string RemainingWork(const PaperFlags& f, const std::vector<RobotResult>& results) {
  double evaluations = 0, seconds = 0;
  int untimed = 0;
  for (const auto& r : results) {
    double robot_evaluations = 0, robot_wall = 0;
    for (const auto& arm : r.arms) {
      robot_evaluations += arm.Evaluations();
      robot_wall += arm.WallSeconds();
    }
    for (size_t a = 0; a < kArmCount; ++a) {
      const ArmRuns& arm = r.arms[a];
      if (arm.missing == 0) continue;
      const double arm_evaluations = arm.Evaluations(), arm_wall = arm.WallSeconds();
      const double rate = arm_wall > 0 ? arm_evaluations / arm_wall : robot_wall > 0 ? robot_evaluations / robot_wall : 0;
      const double more = static_cast<double>(arm.missing) * static_cast<double>(ArmEvaluations(f, kArms[a]));
      evaluations += more;
      if (rate > 0) {
        seconds += more / rate;
      } else {
        untimed += arm.missing;
      }
    }
  }
  std::string s = absl::StrCat("They would make ", Format(evaluations, "%.0f"), " evaluations more");
  if (seconds > 0) {
    const std::string duration = seconds >= 3600 ? absl::StrCat(Format(seconds / 3600, "%.1f"), " hours")
                                 : seconds >= 60  ? absl::StrCat(Format(seconds / 60, "%.0f"), " minutes")
                                                  : absl::StrCat(Format(std::max(seconds, 1.0), "%.0f"), " seconds");
    absl::StrAppend(&s, ": about ", duration,
                    " at the evaluations per second that the completed runs of their arm (else of their robot) ",
                    "recorded, on the machine those ran on");
  }
  if (untimed > 0) {
    absl::StrAppend(&s, seconds > 0 ? "; " : " (", untimed, untimed == 1 ? " run" : " runs",
                    " of them with no timed run of their robot to time them by", seconds > 0 ? "" : ")");
  }
  return absl::StrCat(s, ".");
}

// The engines of the robots' runs, "mujoco newton at 960 Hz" (each once, in the robots' order).
std::string EngineLabelsOf(const std::vector<RobotResult>& results) {
  std::vector<std::string> labels;
  for (const auto& r : results) {
    const std::string label =
        absl::StrCat(sim::EngineLabel(r.physics), " at ", Format(1.0 / r.physics.timestep_s(), "%.4g"), " Hz");
    if (std::find(labels.begin(), labels.end(), label) == labels.end()) labels.push_back(label);
  }
  return absl::StrJoin(labels, "; ");
}

// The study's section: budgets, physics, the final bests beside their impulses, check, second-half
// and second-engine distances, the tests, the verdicts and the figures, with links relative to
// `link_dir`.
std::string PaperSection(const PaperFlags& f, const std::vector<RobotResult>& results,
                         const StudyTests& tests, const std::string& study_dir, const std::string& link_dir) {
  std::string s = absl::StrCat(
      "Budget `", StudyKey(f), "`: ", f.generations, " generations of ", f.population,
      " per population (the paper: 100 of 60), ", f.seeds, " seeds per arm and robot. The arms:\n\n",
      "- **controllers**: the controllers alone on the robot's fixed configuration, the paper's first test: ",
      ArmBudget(f, kArms[kControllers]), ";\n",
      "- **co-evolution**: the configuration and the controllers, the paper's second test: ",
      ArmBudget(f, kArms[kCoevolution]), " (both populations are evaluated every generation);\n",
      "- **controllers, equal evaluations**: the controllers alone at the co-evolution's number of evaluations: ",
      ArmBudget(f, kArms[kControllersEqual]), f.ablations ? ";\n" : ".\n\n",
      f.ablations ? absl::StrCat("- **controllers from the co-evolved pose** (ablation): the controllers alone from the ",
                                 "pose that the co-evolution run of the same seed index found (its best pair's motion ",
                                 "sequence applied to the base): ", ArmBudget(f, kArms[kCoevolvedPose]), ";\n",
                                 "- **controllers from a random pose** (ablation): the controllers alone from the pose ",
                                 "a random motion sequence (drawn from the run's seed) makes: ",
                                 ArmBudget(f, kArms[kRandomPose]), ";\n",
                                 "- **co-evolution against random configurations** (ablation): the configurations ",
                                 "drawn anew every generation (they learn nothing), the controllers co-evolved against ",
                                 "them: ", ArmBudget(f, kArms[kRandomConfigurations]), ".\n\n")
                  : std::string(),
      "Seeds ", ArmSeed(kControllers, 1), "..", ArmSeed(kControllers, f.seeds), ", ", ArmSeed(kCoevolution, 1), "..",
      ArmSeed(kCoevolution, f.seeds), " and ", ArmSeed(kControllersEqual, 1), "..", ArmSeed(kControllersEqual, f.seeds),
      f.ablations ? absl::StrCat(" (the ablations: ", ArmSeed(kCoevolvedPose, 1), "..,  ", ArmSeed(kRandomPose, 1), ".. and ",
                                 ArmSeed(kRandomConfigurations, 1), "..)")
                  : std::string(),
      " respectively: disjoint, so that the arms are independent samples (a shared seed would make the controllers at ",
      "equal evaluations repeat the protocol's run for its first generations). ");
  if (OnePhysics(f)) {
    const v1::SimulationParams& physics = results.front().physics;
    absl::StrAppend(&s, "Physics: ", PhysicsLine(physics), ". Check physics: ", CheckPhysicsLine(physics),
                    ". Second engine: ", PhysicsLine(sim::SecondEngineParams(physics)), ".\n\n");
  } else {
    absl::StrAppend(&s, "Physics, robot by robot (each robot's runs are in the directory of its budget and physics):\n\n");
    for (const auto& r : results) {
      absl::StrAppend(&s, "- ", r.robot, " (`", BudgetKey(f, r.robot), "`): ", PhysicsLine(r.physics),
                      "; check physics: ", CheckPhysicsLine(r.physics), "; second engine: ",
                      PhysicsLine(sim::SecondEngineParams(r.physics)), ".\n");
    }
    absl::StrAppend(&s, "\n");
  }
  absl::StrAppend(
      &s, "**The primary endpoint**, declared before the runs: the final best distance (the paper's fitness) of ",
      "co-evolution against controllers at equal evaluations, at the runs' physics. Every other row is secondary. ",
      "Holm's correction runs over every comparison and robot of a table (", ComparisonCount(f),
      " comparisons, among them the A/A row: two samples of the same search, which must show no difference).\n\n");

  int missing = 0;
  for (const auto& r : results) {
    for (const auto& a : r.arms) missing += a.missing;
  }
  absl::StrAppend(
      &s, "#### Final best distances\n\n",
      "The best distance of each run, median [interquartile range] over its seeds; beside it, of the same best ",
      "pairs, the peak contact impulse (the largest single contact impulse of a physics step, kg*cm/s), the ",
      "distance at the check physics and the share kept there, the distance over the second half of the run, the ",
      "runs whose best pair locomotes (its second half covers at least ", Format(100 * kLocomotionShare, "%.0f"),
      "% of its net distance: a steady gait covers half, a single fold at the start none), and the distance in the ",
      "second engine. Wall time: all the runs of the row together, as their summary.json files record it.\n\n",
      "| robot | arm | budget | runs | best distance (cm) | the paper (cm) | peak contact impulse | ",
      "at the check physics (cm) | kept | second half (cm) | locomotes | in the second engine (cm) | ",
      "wall time (s) | evaluations/s |\n",
      "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& r : results) {
    const PaperFigure* paper = PaperFigureOf(r.robot);
    for (size_t a = 0; a < ArmCount(f); ++a) {
      const ArmRuns& arm = r.arms[a];
      std::vector<double> impulse, kept;
      for (const auto& run : arm.runs) {
        impulse.push_back(run.summary.best_peak_contact_impulse());
        if (run.summary.has_best_kept_fraction()) kept.push_back(run.summary.best_kept_fraction());
      }
      const std::vector<double> check = arm.CheckFinals();
      const double wall = arm.WallSeconds(), evaluations = arm.Evaluations();
      std::string paper_cm = "-";
      if (paper && a == kControllers) paper_cm = Format(paper->controllers_cm, "%.2f");
      if (paper && a == kCoevolution) paper_cm = Format(paper->coevolution_cm, "%.2f");
      absl::StrAppend(&s, "| ", r.robot, " | ", kArms[a].short_label, " | ", ArmGenerations(f, kArms[a]), " x ",
                      f.population, " = ", ArmEvaluations(f, kArms[a]), " | ", arm.runs.size(),
                      arm.missing ? absl::StrCat(" of ", arm.runs.size() + arm.missing) : "", " | ",
                      MedianIqr(arm.Finals()), " | ", paper_cm, " | ", MedianIqr(impulse, "%.3g"), " | ",
                      MedianIqr(check), " | ", kept.empty() ? "-" : Format(Quantile(kept, 0.5), "%.2f"), " | ",
                      MedianIqr(arm.Of(&RunMeasures::second_half_cm)), " | ", arm.LocomotingShare(), " | ",
                      MedianIqr(arm.Of(&RunMeasures::second_engine_cm)), " | ",
                      arm.runs.empty() ? "-" : Format(wall, "%.0f"), " | ",
                      wall > 0 ? Format(evaluations / wall, "%.1f") : "-", " |\n");
    }
  }
  if (missing > 0) {
    absl::StrAppend(&s, "\n", missing, " run", missing == 1 ? " is" : "s are",
                    " not there yet; the statistics are over the runs that are. ", RemainingWork(f, results), "\n");
  }

  absl::StrAppend(
      &s, "\n#### Tests\n\n",
      "Per robot and comparison (first against second): the two-sided Mann-Whitney U test of the final best ",
      "distances (U of the first arm; exact null distribution without ties and up to ", api::kMannWhitneyExactMax,
      " runs an arm, the normal approximation with tie and continuity corrections otherwise), its p-value ",
      "adjusted by Holm's method over every comparison and robot of the table, the Vargha-Delaney A12 (the chance ",
      "that a run of the first arm beats one of the second; 0.5: none), and a 95% percentile bootstrap interval of ",
      "the difference of the medians (", api::kBootstrapResamples, " resamples, generator seed ", kBootstrapSeed,
      "). A first arm read at another arm's budget is its runs' best distance so far at that many evaluations. ",
      "Verdict at alpha ", kAlpha, " after Holm: **better** or **worse** (the first arm against the second, ",
      "by A12), or **no difference detected**.\n\n", TestsTable(f, results, tests[kBestDistance]),
      "\n#### Tests at the check physics\n\n",
      "The same tests on the same best pairs re-simulated at the check physics (Holm's correction over this table): ",
      "a difference found above that does not hold here rests on the solver's error rather than on the gaits. ",
      "Rows that read a run part way have no best pair to re-simulate.\n\n",
      TestsTable(f, results, tests[kCheckDistance]),
      "\n#### Tests over the second half of the run\n\n",
      "The same best pairs measured over the second half of their run only (at the runs' physics): locomotion, ",
      "which a single fold or fall forward at the start does not earn.\n\n",
      TestsTable(f, results, tests[kSecondHalf]),
      "\n#### Tests in the second engine\n\n",
      "The same best pairs re-simulated in the second engine (another model of the same robots' physics, at its ",
      "own converging setting, named under the budget above). A verdict that holds in both ",
      "engines is about the robots; one that holds in one is about that model.\n\n",
      TestsTable(f, results, tests[kSecondEngine]),
      "\nHow the two engines rank the best pairs:\n\n", EngineAgreementTable(results));

  absl::StrAppend(&s, "\n#### Verdicts\n\n", "| robot | comparison");
  for (size_t m = 0; m < kMeasureCount; ++m) absl::StrAppend(&s, " | ", kMeasureLabels[m]);
  absl::StrAppend(&s, " |\n|---|---|---|---|---|---|\n");
  std::vector<size_t> verdict_rows = {kPrimary, kProtocol, kAA};
  for (size_t c = kFirstAblation; c < ComparisonCount(f); ++c) verdict_rows.push_back(c);
  for (size_t i = 0; i < results.size(); ++i) {
    for (const size_t c : verdict_rows) {
      absl::StrAppend(&s, "| ", results[i].robot, " | ", kComparisons[c].label);
      for (size_t m = 0; m < kMeasureCount; ++m) absl::StrAppend(&s, " | ", VerdictCell(tests[m][c][i]));
      absl::StrAppend(&s, " |\n");
    }
  }
  absl::StrAppend(
      &s, "\nThe paper's one run per robot (PhysX, ", kPaperGenerations, " generations of ", kPaperPopulation,
      " per population) beside this study's medians [interquartile range] over its seeds (", EngineLabelsOf(results),
      ", ", f.generations, " generations of ", f.population, "), and the verdicts:\n\n",
      "| robot | the paper: controllers / co-evolution (cm) | here: controllers (cm) | here: co-evolution (cm) | ",
      "here, the paper's protocol | the primary endpoint: in one engine or in two |\n|---|---|---|---|---|---|\n");
  for (size_t i = 0; i < results.size(); ++i) {
    const PaperFigure* paper = PaperFigureOf(results[i].robot);
    const std::string v = Verdict(tests[kBestDistance][kProtocol][i]);
    std::string paper_cell = "-";
    if (paper) {
      paper_cell = absl::StrCat(Format(paper->controllers_cm, "%.2f"), " / ", Format(paper->coevolution_cm, "%.2f"),
                                ": co-evolution better");
    }
    const std::string here = Verdict(tests[kBestDistance][kPrimary][i]);
    const std::string there = Verdict(tests[kSecondEngine][kPrimary][i]);
    std::string engines = "-";
    if (here != "-" && there != "-") {
      engines = here == there ? absl::StrCat(here, " in both engines") : absl::StrCat(here, " here, ", there, " in the second engine");
    }
    absl::StrAppend(&s, "| ", results[i].robot, " | ", paper_cell, " | ", MedianIqr(results[i].arms[kControllers].Finals()),
                    " | ", MedianIqr(results[i].arms[kCoevolution].Finals()), " | ", v,
                    paper && v != "-" ? (v == "better" ? ": agrees" : ": differs") : "", " | ", engines, " |\n");
  }

  absl::StrAppend(&s, "\n#### Figures\n\n",
                  "Median best distance so far against evaluations, with the interquartile range over seeds shaded ",
                  "(the paper's Figs. 6c-9c), and the final best of every run per arm (box: quartiles, bar: ",
                  "median, whiskers: smallest and largest). Every run: [`paper.md`](",
                  RelativeTo(study_dir + "/paper.md", link_dir), ").\n\n");
  for (const auto& r : results) {
    if (!r.HasRuns()) {
      absl::StrAppend(&s, "| ", r.robot, " |\n|---|\n| no completed run yet |\n\n");
      continue;
    }
    absl::StrAppend(&s, "| ", r.robot, " |  |\n|---|---|\n| ![", r.robot, "](",
                    RelativeTo(absl::StrCat(r.dir, "/", r.robot, ".png"), link_dir), ") | ![", r.robot,
                    " final bests](", RelativeTo(absl::StrCat(r.dir, "/", r.robot, "-box.png"), link_dir),
                    ") |\n\n");
  }
  return s;
}

// Every run's best beside its impulse, its check, second-half and second-engine distances.
std::string RunsTable(const std::vector<RobotResult>& results) {
  std::string s =
      "| robot | arm | seed | best distance (cm) | peak contact impulse | at the check physics (cm) | kept | "
      "second half (cm) | in the second engine (cm) | evaluations | wall time (s) |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  auto cm = [](const std::optional<double>& x) { return x ? Format(*x, "%.2f") : std::string("-"); };
  for (const auto& r : results) {
    for (size_t a = 0; a < kArmCount; ++a) {
      for (size_t k = 0; k < r.arms[a].runs.size(); ++k) {
        const v1::RunSummary& m = r.arms[a].runs[k].summary;
        const RunMeasures& more = r.arms[a].measures[k];
        absl::StrAppend(&s, "| ", r.robot, " | ", kArms[a].short_label, " | ", m.seed(), " | ",
                        Format(m.best_distance_cm(), "%.2f"), " | ", Format(m.best_peak_contact_impulse(), "%.3g"),
                        " | ", m.has_best_check_distance_cm() ? Format(m.best_check_distance_cm(), "%.2f") : "-",
                        " | ", m.has_best_kept_fraction() ? Format(m.best_kept_fraction(), "%.2f") : "-", " | ",
                        cm(more.second_half_cm), " | ", cm(more.second_engine_cm), " | ", m.evaluations(), " | ",
                        Format(m.wall_s(), "%.1f"), " |\n");
      }
    }
  }
  return s;
}

// Writes `section` into `path` between its markers: replacing what is between them when the file
// has them, appending them with the section when it has not, creating the file when it is missing.
absl::Status WriteMarkdownSection(const std::string& path, const std::string& key, const std::string& section) {
  const std::string begin = absl::StrCat("<!-- coevo paper ", key, ": begin (written by coevo paper --markdown) -->\n");
  const std::string end = absl::StrCat("<!-- coevo paper ", key, ": end -->\n");
  std::string text;
  const bool exists = FileExists(path);
  if (exists) {
    if (auto s = io::ReadFile(path, &text); !s.ok()) return s;
  }
  const size_t b = text.find(begin);
  const size_t e = b == std::string::npos ? std::string::npos : text.find(end, b);
  if (b != std::string::npos && e != std::string::npos) {
    text = absl::StrCat(text.substr(0, b + begin.size()), section, text.substr(e));
  } else {
    if (!text.empty() && text.back() != '\n') text += "\n";
    absl::StrAppend(&text, text.empty() ? "" : "\n", begin, section, end);
  }
  return io::WriteFileAtomically(path, text);
}

// Reads the SimulationParams file `path` into `physics` (unset fields stay unset) and checks that
// they resolve to valid physics; errors name the flag, the file and the field.
absl::Status ReadPhysicsFlag(const std::string& path, v1::SimulationParams* physics) {
  if (path.empty()) return absl::OkStatus();
  if (auto s = io::ReadMessageFile(path, physics); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("--params: ", s.message()));
  }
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
      if (auto s = ReadPhysicsFlag(entry, &f->physics); !s.ok()) return s;
      continue;
    }
    const std::string robot = entry.substr(0, eq);
    if (eq + 1 == entry.size()) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": no file after \"", robot, "=\""));
    }
    if (std::find(f->robots.begin(), f->robots.end(), robot) == f->robots.end()) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": ", robot, " is not among --robots (",
                                                     absl::StrJoin(f->robots, ","), ")"));
    }
    if (f->robot_physics.count(robot) > 0) {
      return absl::InvalidArgumentError(absl::StrCat("--params ", entry, ": a second file for ", robot));
    }
    if (auto s = ReadPhysicsFlag(entry.substr(eq + 1), &f->robot_physics[robot]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// The starting pose an ablation arm's controllers evolve from, as a configuration: `base` after the
// best pair's motion sequence of the co-evolution run in `coevolution_dir` (NOT_FOUND while that
// run has no best pair), or after a random motion sequence drawn from `seed`.
absl::StatusOr<v1::Configuration> PoseAfter(const model::Robot& base, const v1::MotionSequence& motions,
                                            const std::string& name) {
  auto posed = model::ApplyMotionSequence(base, motions);
  if (!posed.ok()) return posed.status();
  v1::Configuration configuration = model::RobotToProto(posed->robot);
  configuration.set_name(name);
  return configuration;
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

// The measures of the run in `dir` beyond its fitness: the best pair's net and second-half distances
// (best.json), and its distance in the second engine: from second_engine.json when that holds the
// evaluation at sim::SecondEngineParams(physics), else simulated now (unless `simulate` is false)
// and written there. A run written before a measure existed has none of it.
absl::StatusOr<RunMeasures> ReadRunMeasures(const std::string& dir, const model::Robot& base,
                                            const v1::SimulationParams& physics, bool simulate) {
  RunMeasures m;
  v1::RunBest best;
  if (!FileExists(dir + "/best.json")) return m;  // a run that never had a best pair
  if (auto s = io::ReadMessageFile(dir + "/best.json", &best); !s.ok()) return s;
  // The best pair's evaluation at `params`, from `file` in the run directory when that holds it,
  // else simulated and written there; nullopt when not there and `simulate` is false.
  auto evaluation_at = [&](const v1::SimulationParams& params,
                           const std::string& file) -> absl::StatusOr<std::optional<v1::Evaluation>> {
    const std::string path = absl::StrCat(dir, "/", file);
    v1::Evaluation stored;
    if (io::ReadMessageFile(path, &stored).ok() &&
        google::protobuf::util::MessageDifferencer::Equals(stored.params(), params)) {
      return std::optional<v1::Evaluation>(stored);
    }
    if (!simulate) return std::optional<v1::Evaluation>();
    auto evaluation = api::EvaluateOnePair(base, params, best.pair(), eval::DefaultEvaluatorFactory());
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
  return m;
}

int RunPaper(const PaperFlags& given) {
  PaperFlags flags = given;
  if (flags.robots.empty()) return ReportError(absl::InvalidArgumentError("--robots: name at least one robot"));
  for (size_t i = 0; i < flags.robots.size(); ++i) {
    if (flags.robots[i].empty()) return ReportError(absl::InvalidArgumentError("--robots: an empty robot name"));
    // Twice, a robot would be tested twice, and Holm's correction would count it twice.
    if (std::find(flags.robots.begin(), flags.robots.begin() + i, flags.robots[i]) != flags.robots.begin() + i) {
      return ReportError(absl::InvalidArgumentError(absl::StrCat("--robots: ", flags.robots[i], " named twice")));
    }
  }
  if (auto s = ReadPaperPhysics(&flags); !s.ok()) return ReportError(s);
  if (flags.seeds < 1 || flags.seeds >= kSeedsPerArm) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat("--seeds: must be in [1, ", kSeedsPerArm - 1, "]")));
  }
  if (flags.generations < 1) return ReportError(absl::InvalidArgumentError("--generations: must be at least 1"));
  if (flags.population < 1) return ReportError(absl::InvalidArgumentError("--population: must be at least 1"));
  // The study's paper.md goes into its robots' directory when they run at one physics, else into a
  // directory of its own beside theirs.
  const std::string study_dir = absl::StrCat(flags.out, "/", StudyKey(flags));
  // --no-run tabulates what is there: a robot whose directory is missing has all its runs missing,
  // but at least one robot's directory must be there.
  bool any_there = false;
  for (const auto& robot : flags.robots) {
    const std::string dir = absl::StrCat(flags.out, "/", BudgetKey(flags, robot));
    if (!flags.no_run) {
      if (auto s = MakeDir(flags.out); !s.ok()) return ReportError(s);
      if (auto s = MakeDir(dir); !s.ok()) return ReportError(s);
    }
    any_there = any_there || FileExists(dir);
  }
  if (!any_there) {
    return ReportError(absl::NotFoundError(absl::StrCat(flags.out, "/", BudgetKey(flags, flags.robots.front()),
                                                        ": no study of this budget and physics there")));
  }
  if (auto s = MakeDir(study_dir); !s.ok()) return ReportError(s);
  InterruptGuard interrupts;
  std::vector<RobotResult> results;
  for (const auto& robot : flags.robots) {
    RobotResult result;
    result.robot = robot;
    result.dir = absl::StrCat(flags.out, "/", BudgetKey(flags, robot));
    // The physics the runs run with (every run of a robot has the same; SameSpec sees to it).
    result.physics = api::ResolveSpec(ArmSpec(flags, robot, kArms[0], 1)).physics();
    auto prepared = api::PrepareExperiment(ArmSpec(flags, robot, kArms[0], 1));
    if (!prepared.ok()) return ReportError(prepared.status());
    // Seed by seed, the three arms of each seed in turn: a study stopped part way has as many runs
    // in every arm, so that the arms can be compared before the study is complete.
    for (int seed = 1; seed <= flags.seeds; ++seed) {
      for (size_t a = 0; a < ArmCount(flags); ++a) {
        v1::ExperimentSpec spec = ArmSpec(flags, robot, kArms[a], ArmSeed(a, seed));
        if (a == kCoevolvedPose || a == kRandomPose) {
          const std::string coevolution_dir =
              absl::StrCat(result.dir, "/", ArmSpec(flags, robot, kArms[kCoevolution], ArmSeed(kCoevolution, seed)).name());
          auto pose = a == kCoevolvedPose ? CoevolvedPose(prepared->robot, coevolution_dir)
                                          : RandomPose(prepared->robot, spec.seed());
          if (!pose.ok() && absl::IsNotFound(pose.status()) && flags.no_run) {
            ++result.arms[a].missing;  // the co-evolution run it starts from is not there yet
            continue;
          }
          if (!pose.ok()) return ReportError(pose.status());
          spec.clear_robot();
          *spec.mutable_configuration() = *std::move(pose);
        }
        const std::string dir = absl::StrCat(result.dir, "/", spec.name());
        absl::StatusOr<RunCurve> curve = absl::NotFoundError("not run");
        if (flags.no_run) {
          if (!Completed(dir)) {
            ++result.arms[a].missing;
            continue;
          }
          if (auto s = SameSpec(spec, dir); !s.ok()) return ReportError(s);
          curve = ReadRunCurve(dir);
          if (!curve.ok()) return ReportError(curve.status());
        } else {
          curve = RunOrReuse(spec, dir, flags.threads, flags.evaluator);
          if (!curve.ok()) return StudyStopped(curve.status());
        }
        // An ablation run's base is its posed configuration.
        auto run_base = api::PrepareExperiment(spec);
        if (!run_base.ok()) return ReportError(run_base.status());
        auto measures = ReadRunMeasures(dir, run_base->robot, result.physics, !flags.no_run);
        if (!measures.ok()) return ReportError(measures.status());
        result.arms[a].runs.push_back(*std::move(curve));
        result.arms[a].measures.push_back(*measures);
      }
    }
    results.push_back(std::move(result));
  }

  // The tests, and Holm's correction per measure over every comparison and robot tested.
  StudyTests tests;
  for (size_t m = 0; m < kMeasureCount; ++m) {
    std::vector<double> p;
    for (size_t c = 0; c < kComparisonCount; ++c) {
      const Comparison& cmp = kComparisons[c];
      for (const auto& r : results) {
        TestResult t;
        const auto x = MeasureOf(flags, r.arms[cmp.first], cmp.first, cmp.first_read_at, static_cast<Measure>(m));
        const auto y = MeasureOf(flags, r.arms[cmp.second], cmp.second, cmp.second, static_cast<Measure>(m));
        t.testable = x && y;
        if (t.testable) {
          t.n_first = x->size();
          t.n_second = y->size();
        }
        if (x && y && !x->empty() && !y->empty()) {
          t.tested = true;
          t.u = api::MannWhitneyU(*x, *y);
          t.a12 = api::VarghaDelaneyA12(*x, *y);
          t.median_difference = api::Median(*x) - api::Median(*y);
          t.ci = api::BootstrapMedianDifference(*x, *y, 0.95, api::kBootstrapResamples, kBootstrapSeed);
        }
        p.push_back(t.tested ? t.u.p : std::numeric_limits<double>::quiet_NaN());
        tests[m][c].push_back(t);
      }
    }
    const std::vector<double> adjusted = api::HolmAdjust(p);
    for (size_t c = 0; c < kComparisonCount; ++c) {
      for (size_t i = 0; i < results.size(); ++i) tests[m][c][i].p_holm = adjusted[c * results.size() + i];
    }
  }

  // Figures, of the robots with runs.
  for (const auto& r : results) {
    if (!r.HasRuns()) continue;
    std::vector<Series> lines;
    std::vector<BoxGroup> boxes;
    for (size_t a = 0; a < ArmCount(flags); ++a) {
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
      lines.push_back(MedianSeries(absl::StrCat(kArms[a].short_label, " (", ArmGenerations(flags, kArms[a]),
                                                " generations, ", arm.runs.size(), " seeds)"),
                                   curves, x, /*band=*/true));
      boxes.push_back({kArms[a].short_label, arm.Finals()});
    }
    PlotLabels labels;
    labels.title = absl::StrCat(r.robot, ": best distance so far, median and interquartile range over the seeds");
    labels.x = "evaluations";
    if (auto s = PlotLines(lines, labels, absl::StrCat(r.dir, "/", r.robot, ".png")); !s.ok()) {
      return ReportError(s);
    }
    PlotLabels box_labels;
    box_labels.title = absl::StrCat(r.robot, ": final best distance of each run (", BudgetKey(flags, r.robot), ")");
    box_labels.x = "arm";
    if (auto s = PlotBoxes(boxes, box_labels, absl::StrCat(r.dir, "/", r.robot, "-box.png")); !s.ok()) {
      return ReportError(s);
    }
  }

  const std::string doc = absl::StrCat("# The paper's claim, tested (", StudyKey(flags), ")\n\n",
                                       PaperSection(flags, results, tests, study_dir, study_dir),
                                       "#### Every run\n\n", RunsTable(results));
  if (auto s = io::WriteFileAtomically(study_dir + "/paper.md", doc); !s.ok()) return ReportError(s);
  if (!flags.markdown.empty()) {
    const std::string link_dir = std::filesystem::path(flags.markdown).parent_path().string();
    const std::string section = PaperSection(flags, results, tests, study_dir, link_dir);
    if (auto s = WriteMarkdownSection(flags.markdown, StudyKey(flags), section); !s.ok()) return ReportError(s);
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
  std::string evaluator = "bullet";
};

int RunCompare(const CompareFlags& flags) {
  v1::SimulationParams given_physics;
  if (auto s = ReadPhysicsFlag(flags.params_file, &given_physics); !s.ok()) return ReportError(s);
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
      if (auto s = opt::ChooseControllerOptimizer(algorithm, &spec); !s.ok()) return StudyStopped(s);
      spec.set_generations(0);
      spec.set_evaluations(flags.evaluations);
      for (const auto& row : opt::ControllerOptimizers()) row.set_population(flags.population, &spec);
      spec.set_seed(seed);
      *spec.mutable_physics() = given_physics;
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
  auto* cmd = app.add_subcommand(
      "paper", "The paper's claim, tested: robots x {controllers, co-evolution, controllers at equal evaluations} "
               "x seeds, with rank tests");
  cmd->add_option("--seeds", flags->seeds, "Seeds per arm and robot (1..N)")->capture_default_str();
  cmd->add_option("--generations", flags->generations,
                  "Generations of the paper's protocol (controllers at equal evaluations: twice as many)")
      ->capture_default_str();
  cmd->add_option("--population", flags->population, "Size of each population")->capture_default_str();
  cmd->add_option("--steps", flags->steps, "Control steps per evaluation (default 100)");
  cmd->add_option("--params", flags->params,
                  "SimulationParams FILE for every robot, or ROBOT=FILE for one robot's runs (repeat it; an entry "
                  "with no / or . before its first = is ROBOT=FILE: write ./a=b.json for such a file); unset "
                  "fields take defaults. Other physics than the defaults name the directory of the runs: "
                  "gG-pP-RATEhz-ITERATIONSit[-xHASH]; robots at different physics put paper.md into "
                  "gG-pP-per-robot-xHASH");
  cmd->add_option("--robots", flags->robots, "Robots")->delimiter(',')->capture_default_str();
  cmd->add_option("--out", flags->out,
                  "Studies' directory: OUT/gG-pP[-sS][physics] holds a run directory per run of the robots at that "
                  "budget and physics, ROBOT.png, ROBOT-box.png and (robots at one physics) paper.md")
      ->capture_default_str();
  cmd->add_option("--markdown", flags->markdown,
                  "Also write the study's tables and figures into FILE, between its markers for the study's "
                  "directory name (appended when FILE has none)");
  cmd->add_flag("--no-run", flags->no_run, "Run nothing: tabulate the completed runs already under --out");
  cmd->add_flag("--ablations", flags->ablations,
                "Also the ablation arms: the controllers alone at equal evaluations from the co-evolved pose of the "
                "same seed index, and from a random pose");
  cmd->add_option("--threads", flags->threads, "Worker threads; 0 = all cores")->capture_default_str();
  cmd->add_option("--evaluator", flags->evaluator, EvaluatorFlagHelp())->capture_default_str();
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
  cmd->add_option("--params", flags->params_file, "SimulationParams file for every run; unset fields take defaults");
  cmd->add_option("--out", flags->out, "Study directory (compare.md, compare.png, run directories)")
      ->capture_default_str();
  cmd->add_option("--threads", flags->threads, "Worker threads; 0 = all cores")->capture_default_str();
  cmd->add_option("--evaluator", flags->evaluator, EvaluatorFlagHelp())->capture_default_str();
  cmd->callback([flags, exit_code] { *exit_code = RunCompare(*flags); });
}

}  // namespace coevo::cli
