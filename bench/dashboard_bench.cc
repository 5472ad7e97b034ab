// coevo dashboard against the service: (1) the service's Ask+Tell throughput with
// and without open experiment pages, alternated round by round; (2) how long after a generation
// ends a page's event stream brings it; (3) the experiments list of a server holding many
// experiments, and the history of an experiment of many generations, through the dashboard's API.
// With --hold-s the server and the dashboard stay up so that bench/dashboard_pages.mjs can time
// the pages in Chromium (bench/dashboard_bench.sh runs both).
//
// An open experiment page, as dashboard.js makes it: one event stream (/api/events) and a detail
// request (/api/experiment) every 5 s. The pages here make those requests without drawing, so that
// the figure is the service's and the dashboard's load, not the browser's rendering.
//
// The dashboard runs in a process of its own, as `coevo dashboard` does beside `coevo serve`
// (this program started again with --dashboard-child TARGET); --same-process puts it in the
// service's process instead, where gRPC's client and server share one poller: a single Watch
// stream read in the server's process costs its Ask+Tell about 11% in the closed loop, against
// 2-4% from another process (docs/VIEWING.md, "Performance").
//
// Usage: coevo_bench_dashboard [--rounds R] [--seconds S] [--clients C] [--think-ms T] [--pages P]
//                              [--list-experiments N] [--long-generations G] [--hold-s H]
//                              [--same-process]
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "api/service/server.h"
#include "bench_support.h"
#include "cpp/client.h"
#include "dashboard/server.h"
#include "dashboard/service_source.h"
#include "io/message_file.h"

// Last: it brings <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include <httplib.h>

namespace {

using Clock = std::chrono::steady_clock;
using namespace coevo;
using bench::Die;
using bench::Quantile;
using bench::TempDb;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// A fitness any client computes the same.
double Fake(const v1::EvaluationPair& pair) {
  double s = 0;
  for (double w : pair.controller().weights()) s += w * w;
  return 10.0 / (1.0 + s) + 0.1 * pair.motions().actions_size();
}

v1::ExperimentSpec Spec(int generations, int population) {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(generations);
  spec.mutable_configuration_ga()->set_population_size(population);
  spec.mutable_controller_ga()->set_population_size(population);
  spec.mutable_physics()->set_control_steps(8);
  return spec;
}

// When each generation ended, as the clients that told its last pairs saw it.
class GenerationClock {
 public:
  void Ended(std::uint32_t generation, Clock::time_point at) {
    std::lock_guard<std::mutex> lock(mu_);
    ended_.emplace(generation, at);  // the first tell that saw it
  }
  bool When(std::uint32_t generation, Clock::time_point* at) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = ended_.find(generation);
    if (it == ended_.end()) return false;
    *at = it->second;
    return true;
  }

 private:
  std::mutex mu_;
  std::map<std::uint32_t, Clock::time_point> ended_;
};

// Ask+Tell round trips of `clients` threads on `id` for `seconds`; each Tell's reply says which
// generation the experiment is at, and the first to see generation g+1 dates g's end.
// The CPU time this process has used (user and system, every thread), in seconds.
double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

// The CPU time process `pid` has used so far (utime + stime of /proc/PID/stat), in seconds.
double ProcessCpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t comm_end = stat.rfind(')');
  if (comm_end == std::string::npos) return 0;
  std::istringstream fields(stat.substr(comm_end + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; fields >> field; ++i) {  // field 3 is the state; 14 and 15 the times
    if (i == 14) utime = std::stod(field);
    if (i == 15) {
      stime = std::stod(field);
      break;
    }
  }
  return (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The dashboard over the service at `target`, in this process or in a child process (this
// program with --dashboard-child), which ends when its standard input closes.
class DashboardUnderTest {
 public:
  DashboardUnderTest(const std::string& target, bool same_process) {
    if (same_process) {
      dashboard_ = Start(target);
      port_ = dashboard_->port();
      return;
    }
    int to_child[2], from_child[2];
    if (::pipe(to_child) != 0 || ::pipe(from_child) != 0) Die("pipe", absl::InternalError(std::strerror(errno)));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, to_child[0], 0);
    posix_spawn_file_actions_adddup2(&actions, from_child[1], 1);
    posix_spawn_file_actions_addclose(&actions, to_child[1]);
    posix_spawn_file_actions_addclose(&actions, from_child[0]);
    std::string self = "/proc/self/exe", flag = "--dashboard-child", arg = target;
    char* argv[] = {self.data(), flag.data(), arg.data(), nullptr};
    if (posix_spawn(&child_, "/proc/self/exe", &actions, nullptr, argv, environ) != 0) {
      Die("posix_spawn", absl::InternalError(std::strerror(errno)));
    }
    posix_spawn_file_actions_destroy(&actions);
    ::close(to_child[0]);
    ::close(from_child[1]);
    child_stdin_ = to_child[1];
    FILE* out = ::fdopen(from_child[0], "r");
    if (out == nullptr || std::fscanf(out, "PORT %d", &port_) != 1) Die("dashboard child", absl::InternalError("no port"));
    std::fclose(out);
  }
  ~DashboardUnderTest() {
    if (dashboard_) dashboard_->Shutdown();
    if (child_ > 0) {
      ::close(child_stdin_);
      int status = 0;
      ::waitpid(child_, &status, 0);
    }
  }
  int port() const { return port_; }
  // The CPU the dashboard has used so far: none apart from this process's when it is in it.
  double CpuSeconds() const { return child_ > 0 ? ProcessCpuSeconds(child_) : 0; }

  static std::unique_ptr<dashboard::Dashboard> Start(const std::string& target) {
    std::vector<std::unique_ptr<dashboard::Source>> sources;
    dashboard::ServiceSourceOptions source;
    source.target = target;
    sources.push_back(std::make_unique<dashboard::ServiceSource>(std::make_unique<client::Client>(target), source));
    dashboard::DashboardOptions options;
    options.port = 0;
    auto d = dashboard::Dashboard::Start(std::move(sources), nullptr, options);
    if (!d.ok()) Die("dashboard", d.status());
    return *std::move(d);
  }

 private:
  std::unique_ptr<dashboard::Dashboard> dashboard_;
  pid_t child_ = -1;
  int child_stdin_ = -1;
  int port_ = 0;
};

// --dashboard-child TARGET: the dashboard alone; prints its port, serves until stdin closes.
int DashboardChild(const std::string& target) {
  auto d = DashboardUnderTest::Start(target);
  std::printf("PORT %d\n", d->port());
  std::fflush(stdout);
  char buffer[64];
  while (::read(0, buffer, sizeof buffer) > 0) {
  }
  d->Shutdown();
  return 0;
}

long AskTell(const std::string& target, const std::string& id, int clients, double seconds, double think_ms,
             GenerationClock* gens) {
  std::atomic<long> trips{0};
  const auto stop = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int k = 0; k < clients; ++k) {
    threads.emplace_back([&, k] {
      client::Client c(target);
      const std::string key = "bench-" + std::to_string(k);
      while (Clock::now() < stop) {
        auto tasks = c.AskPairs(id, 1, key);
        if (!tasks.ok()) Die("AskPairs", tasks.status());
        if (tasks->empty()) continue;  // the generation awaits the others' last tells
        if (think_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(think_ms));
        v1::PairFitness r;
        r.set_id((*tasks)[0].id());
        r.set_distance_cm(Fake((*tasks)[0].pair()));
        auto told = c.Tell(id, {r});
        if (!told.ok()) Die("Tell", told.status());
        const auto now = Clock::now();
        const std::uint32_t g = told->experiment().generation();
        if (g > 0) gens->Ended(g - 1, now);
        ++trips;
      }
    });
  }
  for (auto& t : threads) t.join();
  return trips.load();
}

// P open experiment pages: an event stream each and a detail request every 5 s. Records, per
// generation an event brought, how long after its end it arrived.
class Pages {
 public:
  Pages(int port, const std::string& id, int pages, GenerationClock* gens) : gens_(gens) {
    for (int p = 0; p < pages; ++p) {
      // The first page dates the events it gets; the others only read them, so that the bench's
      // own parsing (a browser's work) does not weigh on the phase ten times over.
      const bool timed = p == 0;
      threads_.emplace_back([this, port, id, timed] {
        httplib::Client http("127.0.0.1", port);
        http.set_read_timeout(60);
        std::string buffer;
        http.Get("/api/events?id=" + id + "&after=0", [&](const char* data, size_t n) {
          buffer.append(data, n);
          for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos; buffer.erase(0, end + 2)) {
            if (timed) Event(buffer.substr(0, end));
          }
          return !stop_.load();
        });
      });
      threads_.emplace_back([this, port, id] {
        httplib::Client http("127.0.0.1", port);
        for (int tick = 0; !stop_.load(); ++tick) {
          if (tick % 50 == 0) (void)http.Get("/api/experiment?id=" + id);
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
      });
    }
  }
  ~Pages() {
    stop_.store(true);
    for (auto& t : threads_) t.join();
  }
  std::vector<double> latencies_s() {
    std::lock_guard<std::mutex> lock(mu_);
    return latencies_;
  }

 private:
  void Event(const std::string& event) {
    const auto arrived = Clock::now();
    const std::string prefix = "event: history\ndata: ";
    if (event.rfind(prefix, 0) != 0) return;
    dashboard::HistoryPage page;
    if (!io::ParseMessage(event.substr(prefix.size()), io::FileFormat::kJson, "event", &page).ok()) return;
    for (const auto& s : page.series()) {
      for (std::uint32_t g : s.generation()) {
        Clock::time_point ended;
        if (s.population() == "controllers" && gens_->When(g, &ended)) {
          std::lock_guard<std::mutex> lock(mu_);
          latencies_.push_back(std::max(0.0, Seconds(arrived - ended)));
        }
      }
    }
  }

  GenerationClock* gens_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::vector<double> latencies_;
  std::vector<std::thread> threads_;
};

int IntFlag(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) {
      int v;
      if (!absl::SimpleAtoi(argv[i + 1], &v) || v < 0) {
        std::fprintf(stderr, "%s: %s is not a whole number >= 0\n", name, argv[i + 1]);
        std::exit(2);
      }
      return v;
    }
  }
  return fallback;
}

double TimedGet(httplib::Client& http, const std::string& path, std::size_t* bytes = nullptr) {
  const auto t0 = Clock::now();
  auto res = http.Get(path);
  const double s = Seconds(Clock::now() - t0);
  if (!res || res->status != 200) {
    std::fprintf(stderr, "GET %s failed (%d)\n", path.c_str(), res ? res->status : -1);
    std::exit(1);
  }
  if (bytes) *bytes = res->body.size();
  return s;
}

}  // namespace

bool BoolFlag(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) return true;
  }
  return false;
}

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--dashboard-child") == 0) return DashboardChild(argv[2]);
  const int rounds = IntFlag(argc, argv, "--rounds", 5);
  const int seconds = IntFlag(argc, argv, "--seconds", 6);
  const int clients = IntFlag(argc, argv, "--clients", 8);
  const int pages = IntFlag(argc, argv, "--pages", 10);
  const int list_experiments = IntFlag(argc, argv, "--list-experiments", 1000);
  const int long_generations = IntFlag(argc, argv, "--long-generations", 10000);
  const int hold_s = IntFlag(argc, argv, "--hold-s", 0);
  // A client that simulates its pair before telling it pauses this long (0: a closed loop that
  // saturates the machine, the pages' load included).
  const int think_ms = IntFlag(argc, argv, "--think-ms", 0);
  const bool same_process = BoolFlag(argc, argv, "--same-process");

  api::ServeOptions serve;
  serve.listen = "127.0.0.1:0";
  serve.db = TempDb();
  serve.server.max_experiments = list_experiments + 10;
  serve.max_stored_experiments = list_experiments + 10;  // each phase deletes its experiment
  auto server = api::Server::Start(serve);
  if (!server.ok()) Die("server", server.status());
  const std::string target = "127.0.0.1:" + std::to_string((*server)->port());
  client::Client admin(target);

  DashboardUnderTest d(target, same_process);
  const int port = d.port();

  // (1) and (2): each phase drives a fresh co-evolution of 60 + 60 (the paper's populations),
  // whose generations end every 120 tells: every phase starts from the same empty history (the
  // service's checkpoint at each generation's end grows with the history, which would slow the
  // later phases whatever the pages).
  auto fresh = [&] {
    auto e = admin.CreateExperiment(Spec(2000, 60));
    if (!e.ok()) Die("CreateExperiment", e.status());
    return e->id();
  };
  std::printf("Ask+Tell round trips/s of %d clients (think %d ms), %d s a phase, without and with %d open experiment "
              "pages, the dashboard %s\n\n",
              clients, think_ms, seconds, pages, same_process ? "in the service's process" : "in its own process");
  std::printf("| round | no page | %d pages | ratio | cores busy, no page | cores busy, pages |\n"
              "|---:|---:|---:|---:|---:|---:|\n", pages);
  std::vector<double> without, with, ratios, latencies, cpu_without, cpu_with;
  for (int r = 1; r <= rounds; ++r) {
    GenerationClock gens;
    GenerationClock unused;
    const std::string first = fresh();
    const double cpu_a0 = CpuSeconds() + d.CpuSeconds();
    const double a = AskTell(target, first, clients, seconds, think_ms, &unused) / static_cast<double>(seconds);
    const double cpu_a = (CpuSeconds() + d.CpuSeconds() - cpu_a0) / seconds;
    if (auto s = admin.DeleteExperiment(first); !s.ok()) Die("DeleteExperiment", s);
    double b, cpu_b;
    {
      const std::string id = fresh();
      Pages open(port, id, pages, &gens);
      std::this_thread::sleep_for(std::chrono::seconds(1));  // the streams connect
      const double cpu_b0 = CpuSeconds() + d.CpuSeconds();
      b = AskTell(target, id, clients, seconds, think_ms, &gens) / static_cast<double>(seconds);
      cpu_b = (CpuSeconds() + d.CpuSeconds() - cpu_b0) / seconds;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const auto l = open.latencies_s();
      latencies.insert(latencies.end(), l.begin(), l.end());
      if (auto s = admin.DeleteExperiment(id); !s.ok()) Die("DeleteExperiment", s);
    }
    without.push_back(a);
    with.push_back(b);
    ratios.push_back(b / a);
    cpu_without.push_back(cpu_a);
    cpu_with.push_back(cpu_b);
    std::printf("| %d | %.0f | %.0f | %.4f | %.2f | %.2f |\n", r, a, b, b / a, cpu_a, cpu_b);
    std::fflush(stdout);
  }
  std::printf("| median | %.0f | %.0f | %.4f | %.2f | %.2f |\n\n", Quantile(without, 0.5), Quantile(with, 0.5),
              Quantile(ratios, 0.5), Quantile(cpu_without, 0.5), Quantile(cpu_with, 0.5));
  std::printf("A generation's end to its arrival on a page's event stream, over %zu (generation, page) pairs: "
              "median %.1f ms, p99 %.1f ms, max %.1f ms\n\n",
              latencies.size(), 1000 * Quantile(latencies, 0.5), 1000 * Quantile(latencies, 0.99),
              1000 * Quantile(latencies, 1.0));

  // (3) The experiments list of a server holding many experiments.
  const auto t0 = Clock::now();
  for (int i = 1; i < list_experiments; ++i) {
    v1::ExperimentSpec spec = Spec(100, 8);
    spec.set_name("listed-" + std::to_string(i));
    spec.set_seed(i);
    if (auto e = admin.CreateExperiment(spec); !e.ok()) Die("CreateExperiment", e.status());
  }
  std::printf("%d experiments created in %.1f s\n", list_experiments, Seconds(Clock::now() - t0));
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(60);
  std::size_t bytes = 0;
  std::vector<double> warm;
  const double cold = TimedGet(http, "/api/experiments?limit=50", &bytes);
  for (int i = 0; i < 20; ++i) warm.push_back(TimedGet(http, "/api/experiments?limit=50&sort=best_distance_cm&desc=1"));
  std::printf("The experiments list (%d experiments, a page of 50, %zu bytes): first request %.0f ms (the dashboard "
              "lists the server), then median %.1f ms, max %.1f ms\n",
              list_experiments, bytes, 1000 * cold, 1000 * Quantile(warm, 0.5), 1000 * Quantile(warm, 1.0));

  // The history of an experiment of many generations: 4 + 4, told to its end.
  std::string long_id;
  if (long_generations > 0) {
    auto e = admin.CreateExperiment(Spec(long_generations, 4));
    if (!e.ok()) Die("CreateExperiment", e.status());
    long_id = e->id();
    const auto t1 = Clock::now();
    // When each thousandth generation began: a checkpoint that carried the whole history made the
    // last thousand several times slower than the first.
    std::vector<Clock::time_point> thousands = {t1};
    for (;;) {
      auto tasks = admin.AskPairs(long_id, 64, "filler");
      if (!tasks.ok()) Die("AskPairs", tasks.status());
      if (tasks->empty()) {
        auto x = admin.GetExperiment(long_id);
        if (x.ok() && x->state() == v1::COMPLETED) break;
        continue;
      }
      std::vector<v1::PairFitness> results;
      for (const auto& t : *tasks) {
        v1::PairFitness r;
        r.set_id(t.id());
        r.set_distance_cm(Fake(t.pair()));
        results.push_back(r);
      }
      auto told = admin.Tell(long_id, results);
      if (!told.ok()) Die("Tell", told.status());
      if (told->experiment().generation() >= 1000 * thousands.size()) thousands.push_back(Clock::now());
    }
    thousands.push_back(Clock::now());
    std::printf("An experiment of %d generations told in %.1f s", long_generations, Seconds(Clock::now() - t1));
    if (thousands.size() >= 3) {
      std::printf(" (the first 1000 generations %.2f s, the last %.2f s)", Seconds(thousands[1] - thousands[0]),
                  Seconds(thousands.back() - thousands[thousands.size() - 2]));
    }
    std::printf("\n");
    // The first page open follows it (one Watch stream); the history is then in the dashboard.
    (void)TimedGet(http, "/api/experiment?id=" + long_id);
    dashboard::HistoryPage page;
    const auto t2 = Clock::now();
    for (;;) {
      auto res = http.Get("/api/history?id=" + long_id + "&after=0");
      if (!res || res->status != 200) Die("history", absl::InternalError("GET /api/history failed"));
      if (!io::ParseMessage(res->body, io::FileFormat::kJson, "history", &page).ok()) Die("history", absl::InternalError("bad JSON"));
      if (page.done()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double followed = Seconds(Clock::now() - t2);
    std::vector<double> gets;
    for (int i = 0; i < 10; ++i) gets.push_back(TimedGet(http, "/api/history?id=" + long_id + "&after=0", &bytes));
    std::printf("Its history through the dashboard: %u rows, %zu bytes; followed (the Watch stream's rows all in) "
                "%.0f ms after the page first asked, then a whole-history request median %.1f ms\n",
                page.next(), bytes, 1000 * followed, 1000 * Quantile(gets, 0.5));
  }
  std::fflush(stdout);
  if (hold_s > 0) {
    std::printf("\nHOLD url=http://127.0.0.1:%d long=%s listed=%d\n", port, long_id.c_str(), list_experiments);
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::seconds(hold_s));
  }
  return 0;
}
