// `coevo robots` and `coevo evaluate`.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "api/experiments/experiment_spec.h"
#include "cli/commands.h"
#include "coevo/v1/sim.pb.h"
#include "eval/local_evaluator.h"
#include "io/message_file.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/motion.h"
#include "model/random.h"
#include "sim/params.h"

namespace coevo::cli {
namespace {

int Report(const absl::Status& status) { return ReportError(status); }

// Pairs are built in memory before they are evaluated: the service's 4096 pairs a request is
// plenty for a measurement, and a bound keeps a typo from allocating without end.
constexpr int kMaxEvaluateCount = 100000;

struct EvaluateFlags {
  std::string robot;
  std::string robot_file;
  std::string motions_file;
  std::string controller_file;
  std::string params_file;
  std::string trajectory_file;
  std::uint64_t seed = 1;
  int count = 1;
  int threads = 0;
  int hidden = model::kDefaultHiddenSize;
  std::optional<unsigned> steps;
  bool timing = false;
  std::string format = "jsonl";
};

absl::StatusOr<model::Robot> LoadRobot(const std::string& name, const std::string& file) {
  if (!name.empty() && !file.empty()) {
    return absl::InvalidArgumentError("--robot and --robot-file: give one, not both");
  }
  if (!file.empty()) {
    v1::Configuration config;
    if (auto s = ReadMessageFlag("--robot-file", file, &config); !s.ok()) return s;
    return api::ResolveRobot("", &config, {}, absl::StrCat(file, ": "));
  }
  if (name.empty()) return absl::InvalidArgumentError("--robot NAME or --robot-file FILE is required");
  return api::ResolveRobot(name, nullptr, {}, "");
}

// The pairs `coevo evaluate` evaluates: pair i's genomes from --motions / --controller, or drawn
// from its own generator, (seed, i).
absl::StatusOr<std::vector<v1::EvaluationPair>> EvaluatedPairs(const EvaluateFlags& flags, const model::Robot& robot) {
  std::optional<v1::MotionSequence> motions;
  std::optional<v1::ControllerGenome> controller;
  // A genome from a file is checked as it is read, with eval::ValidatePair's checks and field
  // names, so that its error names the file too.
  if (!flags.motions_file.empty()) {
    motions.emplace();
    if (auto s = ReadMessageFlag("--motions", flags.motions_file, &*motions); !s.ok()) return s;
    if (auto s = model::ValidateMotionSequence(*motions, robot.module_count()); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("--motions ", flags.motions_file, ": motions.", s.message()));
    }
  }
  if (!flags.controller_file.empty()) {
    controller.emplace();
    if (auto s = ReadMessageFlag("--controller", flags.controller_file, &*controller); !s.ok()) return s;
    if (auto s = model::Controller::Create(*controller).status(); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("--controller ", flags.controller_file, ": ", s.message()));
    }
  }
  std::vector<v1::EvaluationPair> pairs(flags.count);
  for (int i = 0; i < flags.count; ++i) {
    model::Rng rng(model::DeriveSeed({flags.seed, static_cast<std::uint64_t>(i)}));
    *pairs[i].mutable_motions() = motions ? *motions : model::RandomMotionSequence(rng, robot.module_count());
    *pairs[i].mutable_controller() = controller ? *controller : model::RandomController(rng, flags.hidden);
  }
  return pairs;
}

// Every pair evaluated one at a time on this thread, its trajectory recorded: one JSON line each
// in `trajectories`.
absl::StatusOr<std::vector<v1::Evaluation>> EvaluateRecording(const model::Robot& robot,
                                                              const std::vector<v1::EvaluationPair>& pairs,
                                                              const v1::SimulationParams& params,
                                                              std::string* trajectories) {
  std::vector<v1::Evaluation> evals;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (auto s = eval::ValidatePair(robot, pairs[i]); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("pairs[", i, "].", s.message()));
    }
    v1::Trajectory trajectory;
    auto e = eval::EvaluatePair(robot, pairs[i], params, {}, &trajectory);
    if (!e.ok()) return e.status();
    evals.push_back(*e);
    *trajectories += io::ToJson(trajectory) + "\n";
  }
  return evals;
}

// The evaluations as --format asks: a table (with the engine and timestep that made them) or JSON
// lines.
void PrintEvaluations(const EvaluateFlags& flags, std::vector<v1::Evaluation>& results, double wall) {
  if (flags.format == "table") {
    // Which engine and timestep made the distances is part of them.
    if (!results.empty()) {
      const auto& p = results.front().params();
      std::printf("physics: %s, %.4g Hz\n", sim::EngineLabel(p).c_str(), 1.0 / p.timestep_s());
    }
    std::printf("%4s %12s %8s %8s  %s\n", "pair", "distance_cm", "applied", "skipped", "status");
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& e = results[i];
      std::printf("%4zu %12.3f %8u %8u  %s\n", i, e.distance_cm(), e.actions_applied(),
                  e.actions_skipped(), e.failed() ? ("failed: " + e.failure_reason()).c_str() : "ok");
    }
    return;
  }
  for (auto& e : results) {
    if (flags.timing) e.set_wall_s(wall / flags.count);
    std::cout << io::ToJson(e) << "\n";
  }
}

int RunEvaluate(const EvaluateFlags& flags) {
  auto robot = LoadRobot(flags.robot, flags.robot_file);
  if (!robot.ok()) return Report(robot.status());
  v1::SimulationParams params;
  if (!flags.params_file.empty()) {
    if (auto s = ReadMessageFlag("--params", flags.params_file, &params); !s.ok()) return Report(s);
  }
  if (flags.steps) params.set_control_steps(*flags.steps);
  if (flags.count < 1 || flags.count > kMaxEvaluateCount) {
    return Report(absl::InvalidArgumentError(absl::StrCat("--count: must be in 1..", kMaxEvaluateCount)));
  }
  if (flags.hidden < 1 || flags.hidden > model::kMaxHiddenSize) {
    return Report(absl::InvalidArgumentError("--hidden: must be in 1..256"));
  }
  auto pairs = EvaluatedPairs(flags, *robot);
  if (!pairs.ok()) return Report(pairs.status());
  eval::EvaluatorOptions options;
  options.max_threads = flags.threads;
  auto evaluator = eval::LocalEvaluator::Create(*robot, params, options);
  if (!evaluator.ok()) return Report(evaluator.status());

  const auto start = std::chrono::steady_clock::now();
  std::string trajectories;
  absl::StatusOr<std::vector<v1::Evaluation>> results =
      flags.trajectory_file.empty() ? (*evaluator)->Evaluate(*pairs)
                                    : EvaluateRecording(*robot, *pairs, (*evaluator)->params(), &trajectories);
  if (!results.ok()) return Report(results.status());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.trajectory_file.empty()) {
    if (auto s = io::WriteFileAtomically(flags.trajectory_file, trajectories); !s.ok()) return Report(s);
  }
  PrintEvaluations(flags, *results, wall);
  if (flags.timing) {
    std::fprintf(stderr, "{\"pairs\": %d, \"wall_s\": %.4f, \"evaluations_per_s\": %.3f}\n", flags.count,
                 wall, flags.count / wall);
  }
  return kExitOk;
}

}  // namespace

int ReportError(const absl::Status& status) {
  std::fprintf(stderr, "coevo: error: %s\n", std::string(status.message()).c_str());
  switch (status.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kAlreadyExists:
    case absl::StatusCode::kResourceExhausted:
      return kExitBadInput;
    default:
      return kExitFailure;
  }
}

void RegisterRobots(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("robots", "List the built-in robots");
  cmd->callback([exit_code] {
    for (const auto& r : model::BuiltinRobots()) {
      std::printf("%-12s %2d modules  %s\n", r.name.c_str(), r.module_count, r.description.c_str());
    }
    *exit_code = kExitOk;
  });
}

void RegisterEvaluate(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<EvaluateFlags>();
  auto* cmd = app.add_subcommand("evaluate", "Evaluate (motion sequence, controller) pairs in physics");
  cmd->add_option("--robot", flags->robot, "Built-in robot (see `coevo robots`)");
  cmd->add_option("--robot-file", flags->robot_file, "Configuration file (.json or text format)");
  cmd->add_option("--motions", flags->motions_file, "MotionSequence file; default: seeded random");
  cmd->add_option("--controller", flags->controller_file, "ControllerGenome file; default: seeded random");
  cmd->add_option("--params", flags->params_file, "SimulationParams file; unset fields take defaults");
  AddStepsFlag(cmd, &flags->steps, "Control steps (overrides the params file)");
  cmd->add_option("--seed", flags->seed, "Seed of the random genomes")->capture_default_str();
  cmd->add_option("--count", flags->count, "Number of pairs")->capture_default_str();
  cmd->add_option("--hidden", flags->hidden, "Hidden neurons of random controllers")->capture_default_str();
  AddThreadsFlag(cmd, &flags->threads);
  cmd->add_option("--trajectory", flags->trajectory_file,
                  "Write every half-module's pose at every control step (one JSON Trajectory per pair per line)");
  cmd->add_option("--format", flags->format, "jsonl: one Evaluation per line; table: a summary")
      ->check(CLI::IsMember({"jsonl", "table"}))
      ->capture_default_str();
  cmd->add_flag("--timing", flags->timing, "Add wall-clock figures (outputs then differ run to run)");
  cmd->callback([flags, exit_code] { *exit_code = RunEvaluate(*flags); });
}

}  // namespace coevo::cli
