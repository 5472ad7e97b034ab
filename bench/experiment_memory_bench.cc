// What one experiment costs a server: for each spec, in a fresh child process, the resident
// memory a registry holds after Create and after the first generation boundary (every pair of
// generation 0 asked and told a fitness), the time of that closing Tell, what is left once the
// experiment is deleted, and the estimate
// api::EstimateExperimentCost gives; the figures behind the constants of api/experiments/experiment_cost.cc
// and the --max-experiment-mb default (docs/SERVICE.md, "Limits").
//
// Usage: coevo_bench_experiment_memory [SPEC ...]
//   SPEC: comma-separated key=value of pop (both populations), hidden, mode (controllers or
//   coevolution), nlopt (0/1), instances, nlopt_pop, max_length, tournament, gens (generations
//   to drive, default 1) and evals (stop after that many tells); e.g. "pop=10000,hidden=256".
//   Without arguments, a built-in list.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "api/experiments/experiment_cost.h"
#include "api/experiments/experiment_spec.h"
#include "api/service/registry.h"
#include "api/service/server.h"
#include "api/store/sqlite_store.h"

namespace {

using namespace coevo;

// Resident and peak resident memory of this process, in bytes (/proc/self/status).
std::pair<double, double> Resident() {
  std::ifstream status("/proc/self/status");
  std::string line;
  double rss = 0, hwm = 0;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::atof(line.c_str() + 6) * 1024;
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::atof(line.c_str() + 6) * 1024;
  }
  return {rss, hwm};
}

v1::ExperimentSpec SpecOf(const std::string& text) {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(100);
  spec.set_seed(1);
  spec.mutable_physics()->set_control_steps(8);
  for (absl::string_view kv : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    std::pair<std::string, std::string> p = absl::StrSplit(kv, absl::MaxSplits('=', 1));
    std::uint32_t v = 0;
    if (p.first != "mode" && !absl::SimpleAtoi(p.second, &v)) {
      std::fprintf(stderr, "bad value in %s\n", std::string(kv).c_str());
      std::exit(2);
    }
    if (p.first == "pop") {
      spec.mutable_configuration_ga()->set_population_size(v);
      spec.mutable_controller_ga()->set_population_size(v);
    } else if (p.first == "hidden") {
      spec.set_hidden_size(v);
    } else if (p.first == "mode") {
      spec.set_mode(p.second == "controllers" ? v1::MODE_CONTROLLERS
                    : p.second == "joint"     ? v1::MODE_JOINT
                                              : v1::MODE_COEVOLUTION);
    } else if (p.first == "nlopt") {
      if (v) spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
    } else if (p.first == "instances") {
      spec.mutable_nlopt()->set_instances(v);
    } else if (p.first == "nlopt_pop") {
      spec.mutable_nlopt()->set_nlopt_population(v);
    } else if (p.first == "max_length") {
      spec.mutable_configuration_ga()->set_max_length(v);
    } else if (p.first == "tournament") {
      spec.mutable_configuration_ga()->set_tournament_size(v);
    } else if (p.first == "gens") {
      // how long to drive it (read by main): the spec runs at least that long
      spec.set_generations(std::max<std::uint32_t>(100, v + 1));
    } else if (p.first == "evals") {
      // read by main
    } else {
      std::fprintf(stderr, "unknown key %s\n", p.first.c_str());
      std::exit(2);
    }
  }
  return spec;
}

// In the child: create, then ask and tell every pair until `generations` generations have
// closed (or `evaluations` were told), timing the slowest tell (a generation boundary); print a row.
int Measure(const std::string& text, int generations, std::uint64_t evaluations) {
  const v1::ExperimentSpec spec = SpecOf(text);
  api::ServerOptions options = api::DefaultServerOptions();
  // Every per-field limit at its default except the memory budget: measured, not refused.
  options.limits.max_experiment_mb = 1 << 20;
  auto prepared = api::PrepareExperiment(spec, options.limits);
  if (!prepared.ok()) {
    std::printf("%-44s refused: %s\n", text.c_str(), std::string(prepared.status().message()).c_str());
    return 0;
  }
  const api::ExperimentCost cost = api::EstimateExperimentCost(prepared->spec);
  // A file, as a server keeps it: the page cache is not this process's memory.
  char dir[] = "/tmp/coevo-memory-XXXXXX";
  if (::mkdtemp(dir) == nullptr) return 1;
  auto store = *api::SqliteStore::Open(std::string(dir) + "/coevo.db");
  auto registry = *api::Registry::Open(store.get(), options);
  const double before = Resident().first;
  auto t0 = std::chrono::steady_clock::now();
  auto e = registry->Create(spec);
  if (!e.ok()) {
    std::printf("%-44s create: %s\n", text.c_str(), std::string(e.status().message()).c_str());
    return 1;
  }
  const double create_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double created = Resident().first;
  double slowest_tell_s = 0;
  std::uint64_t told = 0;
  for (int round = 0;; ++round) {
    auto x = registry->Get(e->id(), false);
    if (!x.ok() || (x->state() != v1::RUNNING && x->state() != v1::CREATED)) break;
    if (static_cast<int>(x->generation()) >= generations || (evaluations > 0 && told >= evaluations)) break;
    auto asked = registry->Ask(e->id(), v1::POPULATION_UNSPECIFIED, 4096, absl::StrCat("bench-", round));
    if (!asked.ok() || asked->tasks_size() == 0) break;
    std::vector<v1::PairFitness> results;
    for (const auto& t : asked->tasks()) {
      v1::PairFitness r;
      r.set_id(t.id());
      r.set_distance_cm(static_cast<double>(t.id() % 97));
      results.push_back(r);
    }
    t0 = std::chrono::steady_clock::now();
    if (auto r = registry->Tell(e->id(), results); !r.ok()) {
      std::printf("%-44s tell: %s\n", text.c_str(), std::string(r.status().message()).c_str());
      return 1;
    }
    slowest_tell_s = std::max(slowest_tell_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    told += results.size();
  }
  const auto [after, peak] = Resident();
  // And once it is deleted: what the server gives back.
  if (auto d = registry->Delete(e->id()); !d.ok()) {
    std::printf("%-44s delete: %s\n", text.c_str(), std::string(d.message()).c_str());
    return 1;
  }
  const double deleted = Resident().first;
  const double mib = 1024.0 * 1024.0;
  std::printf("%-44s pairs %6llu  create %6.1f MiB %5.2f s  after %7llu tells %6.1f MiB (peak %6.1f)  "
              "slowest tell %5.2f s  estimate %6.1f MiB  deleted %6.1f MiB\n",
              text.c_str(), static_cast<unsigned long long>(cost.pairs_per_generation), (created - before) / mib,
              create_s, static_cast<unsigned long long>(told), (after - before) / mib, (peak - before) / mib,
              slowest_tell_s, cost.bytes / mib, (deleted - before) / mib);
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> specs(argv + 1, argv + argc);
  if (specs.empty()) {
    specs = {"pop=60,gens=3",
             "pop=60,hidden=256,gens=3",
             "pop=1000,gens=3",
             "pop=1000,hidden=256,gens=3",
             "pop=1000,max_length=256,gens=3",
             "pop=1000,mode=controllers,hidden=256,gens=3",
             "pop=2000,hidden=256,gens=2",
             "pop=1000,tournament=1000,gens=3",
             "pop=60,nlopt=1,hidden=64,evals=20000",
             "pop=64,nlopt=1,hidden=64,instances=8,nlopt_pop=2000,evals=20000"};
  }
  for (const auto& s : specs) {
    int generations = 1;
    std::uint64_t evaluations = 0;
    for (absl::string_view kv : absl::StrSplit(s, ',', absl::SkipEmpty())) {
      std::pair<std::string, std::string> p = absl::StrSplit(kv, absl::MaxSplits('=', 1));
      if (p.first == "gens") (void)absl::SimpleAtoi(p.second, &generations);
      if (p.first == "evals") (void)absl::SimpleAtoi(p.second, &evaluations);
    }
    std::fflush(stdout);
    const pid_t child = ::fork();
    if (child == 0) std::_Exit(Measure(s, generations, evaluations));
    int status = 0;
    ::waitpid(child, &status, 0);
  }
  return 0;
}
