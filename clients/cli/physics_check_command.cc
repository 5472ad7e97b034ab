// `coevo physics-check`: the convergence study of the physics settings (api/experiments/physics_check.h).
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/physics_check.h"
#include "cli/commands.h"
#include "cli/plotting.h"
#include "coevo/v1/experiment.pb.h"
#include "io/message_file.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/random.h"
#include "sim/params.h"

namespace coevo::cli {
namespace {

struct PhysicsCheckFlags {
  std::vector<std::string> robots;
  std::vector<std::string> runs;
  int random_pairs = 64;
  std::uint64_t seed = 1;
  int hidden = model::kDefaultHiddenSize;
  std::string ladder_file;
  std::string base_file;
  std::string out;
  int threads = 0;
};

// The best pair of a run directory, with the physics it was evolved under.
absl::StatusOr<api::CheckedPair> BestPairOf(const std::string& dir) {
  v1::ExperimentSpec spec;
  if (auto s = io::ReadMessageFile(dir + "/spec.json", &spec); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--run ", dir, ": not a run directory (", s.message(), ")"));
  }
  v1::RunBest best;
  if (auto s = io::ReadMessageFile(dir + "/best.json", &best); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--run ", dir, ": no best pair yet (", s.message(), ")"));
  }
  auto prepared = api::PrepareExperiment(spec);
  if (!prepared.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--run ", dir, "/spec.json: ", prepared.status().message()));
  }
  api::CheckedPair pair;
  pair.robot = spec.has_configuration() ? spec.configuration().name() : spec.robot();
  pair.source = dir;
  pair.base = prepared->robot;
  pair.pair = best.pair();
  pair.base_params = prepared->spec.physics();
  pair.evolved_distance_cm = best.evaluation().distance_cm();
  return pair;
}

// --random-pairs random pairs per robot: pair i draws its genomes from (seed, i), as `coevo
// evaluate --seed` does.
absl::Status AddRandomPairs(const PhysicsCheckFlags& flags, const std::vector<std::string>& robots,
                            const v1::SimulationParams& base, std::vector<api::CheckedPair>* pairs) {
  for (const auto& name : robots) {
    auto robot = model::BuiltinRobot(name);
    if (!robot.ok()) return absl::InvalidArgumentError(absl::StrCat("--robot: ", robot.status().message()));
    for (int i = 0; i < flags.random_pairs; ++i) {
      model::Rng rng(model::DeriveSeed({flags.seed, static_cast<std::uint64_t>(i)}));
      api::CheckedPair pair;
      pair.robot = name;
      pair.source = "random";
      pair.index = i;
      pair.base = *robot;
      *pair.pair.mutable_motions() = model::RandomMotionSequence(rng, robot->module_count());
      *pair.pair.mutable_controller() = model::RandomController(rng, flags.hidden);
      pair.base_params = base;
      pairs->push_back(std::move(pair));
    }
  }
  return absl::OkStatus();
}

// Rank correlation against cost, a line per robot through its rungs in order of cost, into
// OUT/rungs.png.
absl::Status PlotRungs(const api::PhysicsCheckResult& result, const std::string& reference, const std::string& out) {
  std::map<std::string, std::vector<std::pair<double, double>>> points;
  for (const auto& s : result.rungs) {
    if (s.rung != "reference" && !std::isnan(s.spearman)) points[s.robot].push_back({s.cpu_ms_per_evaluation, s.spearman});
  }
  std::vector<Series> series;
  for (auto& [robot, p] : points) {
    std::sort(p.begin(), p.end());
    Series s{robot, {}, {}, {}, {}};
    for (const auto& [x, y] : p) {
      s.x.push_back(x);
      s.y.push_back(y);
    }
    series.push_back(std::move(s));
  }
  if (!series.empty()) {
    PlotLabels labels;
    labels.title = absl::StrCat("rank correlation with the reference (", reference, ")");
    labels.x = "CPU ms per evaluation";
    labels.y = "Spearman rho";
    labels.y_range = "[-1:1]";
    labels.points = true;
    return PlotLines(series, labels, out + "/rungs.png");
  }
  return absl::OkStatus();
}

int RunPhysicsCheck(const PhysicsCheckFlags& flags) {
  if (flags.out.empty()) return ReportError(absl::InvalidArgumentError("--out: required"));
  if (flags.random_pairs < 0) return ReportError(absl::InvalidArgumentError("--random-pairs: must not be negative"));
  if (flags.hidden < 1 || flags.hidden > model::kMaxHiddenSize) {
    return ReportError(absl::InvalidArgumentError("--hidden: must be in 1..256"));
  }
  api::PhysicsCheckOptions options;
  options.threads = flags.threads;
  if (!flags.ladder_file.empty()) {
    if (auto s = ReadMessageFlag("--ladder", flags.ladder_file, &options.ladder); !s.ok()) return ReportError(s);
  }
  v1::SimulationParams base;
  if (!flags.base_file.empty()) {
    if (auto s = ReadMessageFlag("--base", flags.base_file, &base); !s.ok()) return ReportError(s);
  }
  std::vector<std::string> robots = flags.robots;
  if (robots.empty() && flags.runs.empty()) robots = {"worm5", "linear7", "quadruped16", "spider17"};
  if (auto s = AddRandomPairs(flags, robots, base, &options.pairs); !s.ok()) return ReportError(s);
  for (const auto& dir : flags.runs) {
    auto pair = BestPairOf(dir);
    if (!pair.ok()) return ReportError(pair.status());
    options.pairs.push_back(std::move(*pair));
  }
  if (flags.ladder_file.empty() && !options.pairs.empty()) {
    // The built-in ladder in the engine of the physics checked: --base's, else the first run's.
    const v1::Engine engine = sim::ResolveParams(options.pairs.front().base_params).engine();
    options.ladder = api::DefaultPhysicsLadder(engine);
    const v1::SimulationParams reference = sim::ResolveParams(options.ladder.reference().params());
    std::fprintf(stderr, "the built-in ladder, in the engine of the physics checked, against the reference %s at %.0f Hz\n",
                 sim::EngineLabel(reference).c_str(), 1 / reference.timestep_s());
  }
  if (::mkdir(flags.out.c_str(), 0755) != 0 && errno != EEXIST) {
    return ReportError(absl::PermissionDeniedError(absl::StrCat("--out ", flags.out, ": cannot create")));
  }
  options.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  auto result = api::RunPhysicsCheck(options);
  if (!result.ok()) return ReportError(result.status());

  const std::string markdown = api::RungSummariesMarkdown(*result);
  for (const auto& [file, text] : std::vector<std::pair<std::string, std::string>>{
           {"evaluations.csv", api::CheckedEvaluationsCsv(options, *result)},
           {"rungs.csv", api::RungSummariesCsv(*result)},
           {"rungs.md", markdown}}) {
    if (auto s = io::WriteFileAtomically(flags.out + "/" + file, text); !s.ok()) return ReportError(s);
  }
  if (auto s = PlotRungs(*result, options.ladder.reference().name(), flags.out); !s.ok()) return ReportError(s);
  std::printf("%s", markdown.c_str());
  return kExitOk;
}

}  // namespace

void RegisterPhysicsCheck(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<PhysicsCheckFlags>();
  auto* cmd = app.add_subcommand(
      "physics-check", "Convergence study: pairs under a ladder of physics settings against a fine reference");
  cmd->add_option("--robot", flags->robots, "Built-in robot for random pairs (repeat; default: the four)");
  cmd->add_option("--run", flags->runs, "Run directory whose best pair is checked (repeat)");
  cmd->add_option("--random-pairs", flags->random_pairs, "Seeded random pairs per robot")->capture_default_str();
  cmd->add_option("--seed", flags->seed, "Seed of the random pairs")->capture_default_str();
  cmd->add_option("--hidden", flags->hidden, "Hidden neurons of random controllers")->capture_default_str();
  cmd->add_option("--ladder", flags->ladder_file, "PhysicsLadder file (rungs and reference); default: built in, in the engine of the physics checked (--base's, else the first --run's)");
  cmd->add_option("--base", flags->base_file, "SimulationParams under every rung of the random pairs");
  AddThreadsFlag(cmd, &flags->threads);
  cmd->add_option("--out", flags->out, "Directory for evaluations.csv, rungs.csv, rungs.md and rungs.png")->required();
  cmd->callback([flags, exit_code] { *exit_code = RunPhysicsCheck(*flags); });
}

}  // namespace coevo::cli
