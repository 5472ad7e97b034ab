// The service under a soak (issue 14's target): N clients, each in turn creating a small
// experiment, asking and telling every pair of it to its end (a fitness computed from the pair,
// no simulation), and deleting it, for M minutes, against a `coevo serve` process of its own.
// Prints the errors and the server's resident memory (VmRSS) over time: its level after the first
// minute, the range after it, and the level once every client has stopped and every experiment
// is deleted.
//
// Usage: coevo_bench_soak --coevo PATH/coevo [--clients 64] [--minutes 10] [--sample-s 10]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "cpp/client.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace coevo;

double ResidentMib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0;
}

v1::ExperimentSpec SmallSpec(int k) {
  v1::ExperimentSpec spec;
  spec.set_name("soak-" + std::to_string(k));
  spec.set_robot("worm5");
  spec.set_generations(3);
  spec.mutable_configuration_ga()->set_population_size(6);
  spec.mutable_controller_ga()->set_population_size(6);
  spec.mutable_physics()->set_control_steps(8);
  spec.set_seed(static_cast<std::uint64_t>(k) + 1);
  return spec;
}

double Fitness(const v1::EvaluationPair& pair) {
  double s = 0;
  for (double w : pair.controller().weights()) s += w * w;
  return 10.0 / (1.0 + s) + 0.1 * pair.motions().actions_size();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Soak of the service: clients create, run and delete experiments in turn"};
  std::string coevo;
  int clients = 64;
  double minutes = 10, sample_s = 10;
  app.add_option("--coevo", coevo, "The coevo CLI (its `serve` is soaked)")->required();
  app.add_option("--clients", clients, "Concurrent clients")->check(CLI::Range(1, 1024));
  app.add_option("--minutes", minutes, "How long the clients run")->check(CLI::PositiveNumber);
  app.add_option("--sample-s", sample_s, "Seconds between memory samples")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  char dir[] = "/tmp/coevo-soak-XXXXXX";
  if (::mkdtemp(dir) == nullptr) return 1;
  const std::string db = std::string(dir) + "/coevo.db";
  const int port = 20000 + static_cast<int>(::getpid() % 20000);
  const std::string target = "127.0.0.1:" + std::to_string(port);
  const pid_t server = ::fork();
  if (server == 0) {
    const std::string listen = target, experiments = std::to_string(clients + 1);
    ::execl(coevo.c_str(), coevo.c_str(), "serve", "--listen", listen.c_str(), "--db", db.c_str(),
            "--max-experiments", experiments.c_str(), static_cast<char*>(nullptr));
    std::perror("exec");
    std::_Exit(127);
  }
  client::Client admin(target);
  for (int i = 0; i < 100 && !admin.ListExperiments().ok(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));

  std::atomic<bool> stop{false};
  std::atomic<long> errors{0}, experiments{0}, tells{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < clients; ++k) {
    threads.emplace_back([&, k] {
      client::Client c(target);
      const std::string key = "soak-" + std::to_string(k);
      for (int round = 0; !stop.load(); ++round) {
        auto e = c.CreateExperiment(SmallSpec(k * 100000 + round));
        if (!e.ok()) {
          ++errors;
          std::fprintf(stderr, "create: %s\n", std::string(e.status().message()).c_str());
          continue;
        }
        for (;;) {
          v1::AskRequest ask;
          ask.set_experiment_id(e->id());
          ask.set_count(16);
          ask.set_client_key(key);
          auto asked = c.AskPairs(ask);
          if (!asked.ok()) {
            ++errors;
            std::fprintf(stderr, "ask: %s\n", std::string(asked.status().message()).c_str());
            break;
          }
          if (asked->tasks_size() == 0) {
            if (asked->state() == v1::COMPLETED) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            continue;
          }
          std::vector<v1::PairFitness> results;
          for (const auto& t : asked->tasks()) {
            v1::PairFitness r;
            r.set_id(t.id());
            r.set_distance_cm(Fitness(t.pair()));
            results.push_back(r);
          }
          auto told = c.Tell(e->id(), results);
          if (!told.ok()) {
            ++errors;
            std::fprintf(stderr, "tell: %s\n", std::string(told.status().message()).c_str());
            break;
          }
          tells += static_cast<long>(results.size());
        }
        if (auto s = c.DeleteExperiment(e->id()); !s.ok()) {
          ++errors;
          std::fprintf(stderr, "delete: %s\n", std::string(s.message()).c_str());
        }
        ++experiments;
      }
    });
  }

  const auto start = Clock::now();
  double after_first_minute = 0, low = 1e300, high = 0;
  std::printf("%8s %10s %12s %10s %8s\n", "t_s", "rss_mib", "experiments", "tells", "errors");
  for (;;) {
    std::this_thread::sleep_for(std::chrono::duration<double>(sample_s));
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    const double rss = ResidentMib(server);
    std::printf("%8.0f %10.1f %12ld %10ld %8ld\n", t, rss, experiments.load(), tells.load(), errors.load());
    std::fflush(stdout);
    if (t >= 60 && after_first_minute == 0) after_first_minute = rss;
    if (t >= 60) {
      low = std::min(low, rss);
      high = std::max(high, rss);
    }
    if (t >= minutes * 60) break;
  }
  stop = true;
  for (auto& t : threads) t.join();
  auto left = admin.ListExperiments();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double final_rss = ResidentMib(server);
  std::printf("clients %d, %.1f min: %ld experiments created, run and deleted, %ld tells, %ld errors, %zu left\n",
              clients, minutes, experiments.load(), tells.load(), errors.load(), left.ok() ? left->size() : 0);
  if (after_first_minute > 0) {
    std::printf("server VmRSS: %.1f MiB after the first minute, %.1f..%.1f MiB after it (%+.1f%%..%+.1f%%), "
                "%.1f MiB once all deleted (%+.1f%%)\n",
                after_first_minute, low, high, 100 * (low / after_first_minute - 1), 100 * (high / after_first_minute - 1),
                final_rss, 100 * (final_rss / after_first_minute - 1));
  }
  ::kill(server, SIGTERM);
  int status = 0;
  ::waitpid(server, &status, 0);
  return errors.load() == 0 ? 0 : 1;
}
