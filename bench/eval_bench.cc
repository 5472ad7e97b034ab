// Evaluation throughput: evaluations per second per built-in robot with 1 thread and with all
// cores, parallel efficiency, microseconds per rigid body per physics step, and the share of
// world build and teardown. Prints a markdown table (docs/PERFORMANCE.md).
//
// Usage: coevo_bench_eval [--pairs-per-thread N] [--repetitions R] [--threads T] [--engine NAME] [ROBOT...]
// (--engine: bullet_hinge or mujoco at its defaults; without it, the default engine)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <utility>
#include <string>
#include <thread>
#include <vector>

#include "eval/local_evaluator.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/random.h"
#include "sim/params.h"
#include "sim/engines.h"
#include "sim/worlds.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace coevo;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<v1::EvaluationPair> Pairs(const model::Robot& robot, int count) {
  std::vector<v1::EvaluationPair> pairs(count);
  for (int i = 0; i < count; ++i) {
    model::Rng rng(model::DeriveSeed({2026, static_cast<std::uint64_t>(i)}));
    *pairs[i].mutable_motions() = model::RandomMotionSequence(rng, robot.module_count());
    *pairs[i].mutable_controller() = model::RandomController(rng, model::kDefaultHiddenSize);
  }
  return pairs;
}

std::unique_ptr<eval::LocalEvaluator> MakeEvaluator(const model::Robot& robot, const v1::SimulationParams& params,
                                                     int threads) {
  eval::EvaluatorOptions options;
  options.max_threads = threads;
  auto evaluator = eval::LocalEvaluator::Create(robot, params, options);
  if (!evaluator.ok()) {
    std::fprintf(stderr, "%s\n", std::string(evaluator.status().message()).c_str());
    std::exit(1);
  }
  return *std::move(evaluator);
}

double TimeOnce(eval::LocalEvaluator& evaluator, const std::vector<v1::EvaluationPair>& pairs) {
  const auto start = Clock::now();
  auto results = evaluator.Evaluate(pairs);
  const double s = Seconds(start);
  if (!results.ok()) std::exit(1);
  return s;
}

// Median wall times of evaluating `pairs` with 1 thread and with `threads` threads. The two
// alternate, repetition by repetition, so that a slow spell of a shared machine weighs on both.
std::pair<double, double> TimeBatches(const model::Robot& robot, const v1::SimulationParams& params,
                                      const std::vector<v1::EvaluationPair>& pairs, int threads, int repetitions) {
  auto serial = MakeEvaluator(robot, params, 1), parallel = MakeEvaluator(robot, params, threads);
  std::vector<double> serial_s, parallel_s;
  for (int r = 0; r < repetitions; ++r) {
    serial_s.push_back(TimeOnce(*serial, pairs));
    parallel_s.push_back(TimeOnce(*parallel, pairs));
  }
  return {Median(serial_s), Median(parallel_s)};
}

// Median time of building and destroying one world, over many.
double TimeBuild(const model::Robot& robot, const v1::SimulationParams& params, int repetitions) {
  auto pose = model::ComputePose(robot);
  std::vector<double> times;
  for (int r = 0; r < repetitions; ++r) {
    constexpr int kWorlds = 200;
    const auto start = Clock::now();
    for (int i = 0; i < kWorlds; ++i) sim::BuildWorld(robot, *pose, params)->reset();
    times.push_back(Seconds(start) / kWorlds);
  }
  return Median(times);
}

}  // namespace

int main(int argc, char** argv) {
  int pairs_per_thread = 4;
  int repetitions = 3;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::string> robots;
  std::string engine;  // --engine NAME (sim::Engines()): that engine at its defaults; else the default engine
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--pairs-per-thread") && i + 1 < argc) pairs_per_thread = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--repetitions") && i + 1 < argc) repetitions = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--engine") && i + 1 < argc) engine = argv[++i];
    else robots.push_back(argv[i]);
  }
  if (robots.empty()) robots = {"worm5", "linear7", "quadruped16", "spider17"};
  v1::SimulationParams given;
  if (!engine.empty()) {
    const sim::EngineInfo* row = sim::FindEngineByName(engine);
    if (row == nullptr) {
      std::fprintf(stderr, "--engine %s: not an engine of this build\n", engine.c_str());
      return 2;
    }
    given.set_engine(row->engine);
  }
  const auto params = sim::ResolveParams(given);
  const double steps = (params.settle_time_s() + params.control_steps() * params.control_period_s()) /
                       params.timestep_s();
  std::printf("Default physics (%s, timestep %.5f s, %u control steps of %.2f s, settle %.2f s, "
              "self-collision %s); %d pairs per thread, median of %d.\n\n",
              sim::EngineLabel(params).c_str(), params.timestep_s(), params.control_steps(),
              params.control_period_s(), params.settle_time_s(), params.self_collision() ? "on" : "off",
              pairs_per_thread, repetitions);
  std::printf("| robot | bodies | evals/s, 1 thread | evals/s, %d threads | parallel efficiency | "
              "us per body per step | build + teardown |\n",
              threads);
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& name : robots) {
    auto robot = model::BuiltinRobot(name);
    if (!robot.ok()) {
      std::fprintf(stderr, "%s\n", std::string(robot.status().message()).c_str());
      return 2;
    }
    const auto pairs = Pairs(*robot, pairs_per_thread * threads);
    const auto [serial, parallel] = TimeBatches(*robot, params, pairs, threads, repetitions);
    const double per_eval = serial / pairs.size();
    const double build = TimeBuild(*robot, params, repetitions);
    const int bodies = 2 * robot->module_count();
    const double rate1 = pairs.size() / serial, rate_n = pairs.size() / parallel;
    std::printf("| %s | %d | %.2f | %.2f | %.2f | %.2f | %.3f ms (%.2f%%) |\n", name.c_str(), bodies, rate1,
                rate_n, rate_n / (threads * rate1), 1e6 * per_eval / (steps * bodies), 1e3 * build,
                100 * build / per_eval);
    std::fflush(stdout);
  }
  return 0;
}
