// Evaluations on MPI ranks against one process (docs/PERFORMANCE.md, "On MPI ranks").
//
//   coevo_bench_mpi --threads 2 ROBOT...                      one process, its own threads
//   mpirun -np 3 coevo_bench_mpi --mpi ROBOT...               rank 0 and two worker ranks
//   ... --control-steps 1 --settle-s 0 --pairs 400             near-free pairs: rank 0's own cost
//
// Prints, per robot, the median wall time of a batch of pairs (the same pairs in both modes),
// evaluations per second, and under MPI the CPU time rank 0 spends per pair (handing it out,
// serializing it, reading its result back), from which the number of worker ranks at which rank 0
// would saturate: ranks x threads per rank / seconds per evaluation = 1 / rank 0's seconds per pair.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "eval/local_evaluator.h"
#include "eval/mpi_evaluator.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/random.h"
#include "sim/params.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace coevo;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(usage.ru_utime) + s(usage.ru_stime);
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

struct Timing {
  double wall_s = 0;     // median per batch
  double rank0_cpu_s = 0;  // median per batch, this process's CPU time
};

Timing TimeBatches(eval::Evaluator& evaluator, const std::vector<v1::EvaluationPair>& pairs, int repetitions) {
  std::vector<double> wall, cpu;
  for (int r = 0; r < repetitions; ++r) {
    const double cpu0 = ProcessCpuSeconds();
    const auto start = Clock::now();
    auto results = evaluator.Evaluate(pairs);
    wall.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    cpu.push_back(ProcessCpuSeconds() - cpu0);
    if (!results.ok()) {
      std::fprintf(stderr, "%s\n", std::string(results.status().message()).c_str());
      std::exit(1);
    }
  }
  return {Median(wall), Median(cpu)};
}

}  // namespace

int main(int argc, char** argv) {
  std::unique_ptr<eval::MpiSession> mpi(eval::MpiSession::Start(&argc, &argv));
  if (mpi && mpi->rank() > 0) return mpi->RunWorker();
  bool use_mpi = false;
  int threads = 2, pairs_count = 16, repetitions = 3, control_steps = 0;
  double settle_s = -1;
  std::vector<std::string> robots;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::atoi(argv[++i]) : 0; };
    if (a == "--mpi") use_mpi = true;
    else if (a == "--threads") threads = next();
    else if (a == "--pairs") pairs_count = next();
    else if (a == "--repetitions") repetitions = next();
    else if (a == "--control-steps") control_steps = next();  // 0: the default physics
    else if (a == "--settle-s") settle_s = i + 1 < argc ? std::atof(argv[++i]) : 0;  // < 0: the default
    else robots.push_back(a);
  }
  if (robots.empty()) robots = {"worm5", "spider17"};
  if (use_mpi && (!mpi || mpi->size() < 2)) {
    std::fprintf(stderr, "--mpi: run under mpirun -np N, N >= 2\n");
    return 2;
  }
  v1::SimulationParams given;
  if (control_steps > 0) given.set_control_steps(control_steps);
  if (settle_s >= 0) given.set_settle_time_s(settle_s);
  const auto physics = sim::ResolveParams(given);
  std::printf("| robot | mode | pairs | control steps | wall per batch (median of %d) | evaluations/s | rank 0 CPU per pair |\n",
              repetitions);
  std::printf("|---|---|---:|---:|---:|---:|---:|\n");
  for (const std::string& name : robots) {
    auto robot = model::BuiltinRobot(name);
    if (!robot.ok()) {
      std::fprintf(stderr, "%s\n", std::string(robot.status().message()).c_str());
      return 2;
    }
    eval::EvaluatorOptions options;
    options.max_threads = threads;
    auto made = eval::MakeEvaluator(use_mpi ? eval::MpiEvaluatorFactory() : eval::DefaultEvaluatorFactory(), *robot,
                                    physics, options);
    if (!made.ok()) {
      std::fprintf(stderr, "%s\n", std::string(made.status().message()).c_str());
      return 1;
    }
    const auto pairs = Pairs(*robot, pairs_count);
    (void)(*made)->Evaluate({pairs.front()});  // warm-up: the ranks' hellos, first allocations
    const Timing t = TimeBatches(**made, pairs, repetitions);
    const std::string mode =
        use_mpi ? std::to_string(mpi->size() - 1) + " worker ranks" : std::to_string(threads) + " threads, one process";
    std::printf("| %s | %s | %d | %u | %.3f s | %.2f | %s |\n", name.c_str(), mode.c_str(), pairs_count,
                physics.control_steps(), t.wall_s, pairs_count / t.wall_s,
                use_mpi ? (std::to_string(static_cast<int>(1e6 * t.rank0_cpu_s / pairs_count)) + " us").c_str() : "-");
    std::fflush(stdout);
  }
  return 0;
}
