// The service on loopback: Ask + Tell latency (median, p99) and throughput with 1, 8 and 64
// concurrent clients, with SQLite durability (WAL, synchronous=FULL); and the overhead of
// driving an experiment over gRPC (Run) against running it in process (RunLocally).
//
// Usage: coevo_bench_service [--iterations N] [--clients LIST] [--overhead-generations G]
//   --iterations N: round trips of the single client (8 clients do N/4 each, 64 do N/20)
//   --clients LIST: comma-separated client counts (default 1,8,64)
//   --think-ms T: each client pauses T ms between Ask and Tell (default 0: a closed loop); the
//                 pause is not counted in the latencies
//   --overhead-generations G: generations of the gRPC-against-in-process run (0: skip it)
//   --overhead-repetitions R: runs of each, alternating (default 3)
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include "api/experiments/local_run.h"
#include "api/service/server.h"
#include "bench_support.h"
#include "cpp/client.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace coevo;
using bench::Die;
using bench::Quantile;
using bench::TempDb;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// A server on a free loopback port with a fresh database of its own.
struct BenchServer {
  std::unique_ptr<api::Server> server;
  std::string db, target;
};

BenchServer StartServer() {
  api::ServeOptions options;
  options.listen = "127.0.0.1:0";
  options.db = TempDb();
  auto server = api::Server::Start(options);
  if (!server.ok()) Die("server", server.status());
  BenchServer out{*std::move(server), options.db, ""};
  out.target = "127.0.0.1:" + std::to_string(out.server->port());
  return out;
}

// `think_ms`: each client pauses this long between its Ask and its Tell, as a client that
// evaluates its pair itself does; 0 is a closed loop that saturates the machine.
void Latency(int clients, int iterations, double think_ms) {
  const BenchServer server = StartServer();
  const std::string& target = server.target;
  client::Client admin(target);
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_mode(v1::MODE_CONTROLLERS);
  // One generation holds every round trip: an Ask never waits at a generation boundary for the
  // other clients' last tells (it would get no pair, which this loop counts as an error).
  const int population = std::max(2, clients * iterations);
  if (population > api::SpecLimits{}.max_population) {
    std::fprintf(stderr, "--iterations: %d clients x %d round trips is more than a population of %d\n", clients,
                 iterations, api::SpecLimits{}.max_population);
    std::exit(2);
  }
  spec.mutable_controller_ga()->set_population_size(population);
  spec.set_generations(100);
  auto e = admin.CreateExperiment(spec);
  if (!e.ok()) Die("CreateExperiment", e.status());
  // Per client: Ask, Tell and the round trip, in ms.
  std::vector<std::vector<double>> per_client(clients), asks(clients), tells(clients);
  std::atomic<int> errors{0};
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (int k = 0; k < clients; ++k) {
    threads.emplace_back([&, k] {
      client::Client c(target);
      const std::string key = "client-" + std::to_string(k);
      for (int i = 0; i < iterations; ++i) {
        const auto t0 = Clock::now();
        auto tasks = c.AskPairs(e->id(), 1, key);
        if (!tasks.ok() || tasks->empty()) {
          ++errors;
          continue;
        }
        const auto asked = Clock::now();
        if (think_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(think_ms));
        const auto t1 = Clock::now();
        v1::PairFitness r;
        r.set_id((*tasks)[0].id());
        r.set_distance_cm(1.0);
        if (!c.Tell(e->id(), {r}).ok()) ++errors;
        const auto t2 = Clock::now();
        asks[k].push_back(Ms(asked - t0));
        tells[k].push_back(Ms(t2 - t1));
        per_client[k].push_back(Ms(asked - t0) + Ms(t2 - t1));
      }
    });
  }
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  auto flatten = [](const std::vector<std::vector<double>>& per) {
    std::vector<double> all;
    for (auto& v : per) all.insert(all.end(), v.begin(), v.end());
    return all;
  };
  const auto all = flatten(per_client), ask = flatten(asks), tell = flatten(tells);
  std::printf("| %d | %g | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f | %d |\n", clients, think_ms,
              all.size(),
              Quantile(all, 0.5), Quantile(all, 0.99), Quantile(ask, 0.5), Quantile(ask, 0.99), Quantile(tell, 0.5),
              Quantile(tell, 0.99), all.size() / wall, errors.load());
  std::fflush(stdout);
}

// The floors under Ask + Tell on this machine: a gRPC round trip that touches no disk
// (GetExperiment) with 1 and with `clients` clients, and a 4 KiB write + fdatasync next to the
// database (what a durable commit cannot go below).
void Floors(int clients, int iterations) {
  const BenchServer server = StartServer();
  const std::string& target = server.target;
  client::Client admin(target);
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  auto e = admin.CreateExperiment(spec);
  if (!e.ok()) Die("CreateExperiment", e.status());
  for (int n : {1, clients}) {
    std::vector<std::vector<double>> per(n);
    std::vector<std::thread> threads;
    for (int k = 0; k < n; ++k) {
      threads.emplace_back([&, k] {
        client::Client c(target);
        for (int i = 0; i < iterations; ++i) {
          const auto t0 = Clock::now();
          if (c.GetExperiment(e->id()).ok()) per[k].push_back(Ms(Clock::now() - t0));
        }
      });
    }
    for (auto& t : threads) t.join();
    std::vector<double> all;
    for (auto& v : per) all.insert(all.end(), v.begin(), v.end());
    std::printf("GetExperiment round trip (no disk), %d client%s: median %.3f ms, p99 %.3f ms\n", n, n > 1 ? "s" : "",
                Quantile(all, 0.5), Quantile(all, 0.99));
  }
  const std::string path = server.db + ".fsync-probe";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) Die("open", absl::UnavailableError(path));
  std::vector<double> syncs;
  char page[4096] = {};
  for (int i = 0; i < iterations; ++i) {
    const auto t0 = Clock::now();
    if (::pwrite(fd, page, sizeof page, 0) != static_cast<ssize_t>(sizeof page) || ::fdatasync(fd) != 0) {
      Die("write + fdatasync", absl::UnavailableError(path));
    }
    syncs.push_back(Ms(Clock::now() - t0));
  }
  ::close(fd);
  ::unlink(path.c_str());
  std::printf("4 KiB write + fdatasync next to the database: median %.3f ms, p99 %.3f ms\n\n", Quantile(syncs, 0.5),
              Quantile(syncs, 0.99));
}

// Alternates in-process and gRPC runs, `repetitions` of each, so that a slow spell of a shared
// machine weighs on both; reports the medians.
void Overhead(int generations, int repetitions) {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(generations);
  spec.mutable_configuration_ga()->set_population_size(20);
  spec.mutable_controller_ga()->set_population_size(20);
  spec.set_seed(4);
  std::vector<double> local_s, remote_s;
  for (int r = 0; r < repetitions; ++r) {
    {
      const auto t0 = Clock::now();
      auto local = api::RunLocally(spec, {});
      if (!local.ok()) Die("RunLocally", local.status());
      local_s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const BenchServer server = StartServer();
    client::Client c(server.target);
    const auto t0 = Clock::now();
    auto e = c.CreateExperiment(spec);
    if (!e.ok()) Die("CreateExperiment", e.status());
    if (auto s = c.Run(e->id(), [](const v1::Progress&) { return true; }); !s.ok()) Die("Run", s);
    remote_s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  const double local = Quantile(local_s, 0.5), remote = Quantile(remote_s, 0.5);
  std::printf("\nworm5 co-evolution, %d generations of 20 per population, default physics, median of %d: in process "
              "%.2f s, over gRPC (Run, SQLite) %.2f s: %+.2f%%\n",
              generations, repetitions, local, remote, 100 * (remote / local - 1));
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 200;
  int generations = 10;
  std::vector<int> client_counts = {1, 8, 64};
  double think_ms = 0;
  int repetitions = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) {
      iterations = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--overhead-generations") && i + 1 < argc) {
      generations = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--overhead-repetitions") && i + 1 < argc) {
      repetitions = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--think-ms") && i + 1 < argc) {
      think_ms = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--clients") && i + 1 < argc) {
      client_counts.clear();
      for (const char* p = argv[++i]; *p;) {
        char* end = nullptr;
        const long n = std::strtol(p, &end, 10);
        if (end == p || n < 1) {
          std::fprintf(stderr, "--clients: expected comma-separated positive counts, got '%s'\n", argv[i]);
          return 2;
        }
        client_counts.push_back(static_cast<int>(n));
        p = *end == ',' ? end + 1 : end;
      }
    } else {
      std::fprintf(stderr, "usage: coevo_bench_service [--iterations N] [--clients 1,8,64] [--think-ms T] "
                           "[--overhead-generations G] [--overhead-repetitions R]\n");
      return 2;
    }
  }
  std::printf("Ask(1) + Tell(1) round trips on loopback, SQLite WAL synchronous=FULL; latencies exclude the "
              "think time.\n\n");
  Floors(8, std::max(1, iterations / 4));
  std::printf("| clients | think ms | round trips | Ask+Tell median ms | Ask+Tell p99 ms | Ask median ms | Ask p99 ms | "
              "Tell median ms | Tell p99 ms | round trips/s | errors |\n"
              "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int clients : client_counts) {
    Latency(clients, std::max(1, clients >= 64 ? iterations / 20 : clients >= 8 ? iterations / 4 : iterations),
            think_ms);
  }
  if (generations > 0) Overhead(generations, repetitions);
  return 0;
}
