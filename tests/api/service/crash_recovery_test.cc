// A real `coevo serve` process killed with SIGKILL mid-run and started again: nothing
// acknowledged is lost, nothing is counted twice, and a run driven to its end after the crash
// ends with exactly the results it would have had without one. COEVO_BIN names the binary.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <regex>
#include <thread>

#include <gtest/gtest.h>

#include "api/experiments/local_run.h"
#include "cpp/client.h"

namespace coevo::api {
namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/coevo-crash-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

// A `coevo serve` child on a free port; its port is read from its first line on stderr.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& db) {
    const char* bin = std::getenv("COEVO_BIN");
    EXPECT_NE(bin, nullptr) << "COEVO_BIN must name the coevo binary";
    log_ = db + ".log." + std::to_string(++starts_);
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 2);
      ::execl(bin, bin, "serve", "--listen", "127.0.0.1:0", "--db", db.c_str(), "--threads", "1",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const std::regex line("listening on port ([0-9]+)");
    for (int i = 0; i < 200 && port_ == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
      FILE* f = std::fopen(log_.c_str(), "r");
      if (f == nullptr) continue;
      char buf[512] = {0};
      const size_t n = std::fread(buf, 1, sizeof buf - 1, f);
      std::fclose(f);
      std::smatch m;
      std::string text(buf, n);
      if (std::regex_search(text, m, line)) port_ = std::stoi(m[1]);
    }
    EXPECT_NE(port_, 0) << "the server did not start";
  }
  ~ServerProcess() { Kill(SIGTERM); }
  // Returns the wait status.
  int Kill(int signal) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, signal);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = 0;
    return status;
  }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  static inline int starts_ = 0;
  std::string log_;
  pid_t pid_ = 0;
  int port_ = 0;
};

v1::ExperimentSpec Spec() {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(6);
  spec.mutable_configuration_ga()->set_population_size(6);
  spec.mutable_controller_ga()->set_population_size(6);
  spec.mutable_physics()->set_control_steps(10);
  spec.set_seed(11);
  return spec;
}

TEST(CrashRecovery, AServerDrivenRunKilledMidwayEndsWithTheResultsOfAnUninterruptedOne) {
  const std::string db = TempDir() + "/coevo.db";
  std::string id;
  {
    ServerProcess server(db);
    client::Client c(server.target());
    auto e = c.CreateExperiment(Spec());
    ASSERT_TRUE(e.ok()) << e.status();
    id = e->id();
    // Start the run, follow it until a couple of generations are in, then SIGKILL.
    int rows = 0;
    ASSERT_TRUE(c.Run(id, [&](const v1::Progress& p) { return (rows += p.has_row()) < 5; }).ok());
    server.Kill(SIGKILL);
  }
  ServerProcess restarted(db);
  client::Client c(restarted.target());
  bool done = false;
  ASSERT_TRUE(c.Watch(id, [&](const v1::Progress& p) {
                done = done || p.done();
                return true;
              }).ok());
  EXPECT_TRUE(done);
  auto finished = c.GetExperiment(id, true);
  ASSERT_TRUE(finished.ok()) << finished.status();
  EXPECT_EQ(finished->state(), v1::COMPLETED);
  auto local = RunLocally(Spec(), {});
  ASSERT_TRUE(local.ok()) << local.status();
  ASSERT_EQ(finished->history_size(), static_cast<int>(local->history.size()));
  for (int i = 0; i < finished->history_size(); ++i) {
    EXPECT_EQ(finished->history(i).SerializeAsString(), opt::ToProto(local->history[i]).SerializeAsString())
        << "row " << i;
  }
  EXPECT_EQ(finished->evaluations(), static_cast<uint64_t>(local->summary.evaluations()));
}

TEST(CrashRecovery, EveryAcknowledgedTellSurvivesASigkill) {
  const std::string db = TempDir() + "/coevo.db";
  std::string id;
  std::vector<v1::PairFitness> acknowledged;
  {
    ServerProcess server(db);
    client::Client c(server.target());
    auto e = c.CreateExperiment(Spec());
    ASSERT_TRUE(e.ok());
    id = e->id();
    for (int round = 0; round < 7; ++round) {
      auto tasks = c.AskPairs(id, 3, "w");
      ASSERT_TRUE(tasks.ok());
      std::vector<v1::PairFitness> results;
      for (const auto& t : *tasks) {
        v1::PairFitness r;
        r.set_id(t.id());
        r.set_distance_cm(1.0 + 0.01 * static_cast<double>(t.id()));
        results.push_back(r);
      }
      ASSERT_TRUE(c.Tell(id, results).ok());
      acknowledged.insert(acknowledged.end(), results.begin(), results.end());
    }
    server.Kill(SIGKILL);
  }
  ServerProcess restarted(db);
  client::Client c(restarted.target());
  auto e = c.GetExperiment(id);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->evaluations(), acknowledged.size());
  // Telling them again is a duplicate every time: each was recorded once.
  auto again = c.Tell(id, acknowledged);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), acknowledged.size());
}

TEST(CrashRecovery, EveryAcknowledgedProposalSurvivesASigkill) {
  const std::string db = TempDir() + "/coevo.db";
  v1::ExperimentSpec spec = Spec();
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);  // 6 controllers from a client
  std::vector<v1::Genome> genomes(6);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 32; ++j) genomes[i].mutable_controller()->add_weights(0.01 * (i + 1) * (j % 5) - 0.02);
  }
  std::string id;
  {
    ServerProcess server(db);
    client::Client c(server.target());
    auto e = c.CreateExperiment(spec);
    ASSERT_TRUE(e.ok()) << e.status();
    id = e->id();
    // Generation 0's first half, then the rest: both acknowledged, then SIGKILL.
    ASSERT_TRUE(c.Propose(id, v1::POPULATION_CONTROLLERS, 0, {genomes[0], genomes[1], genomes[2]}).ok());
    ASSERT_TRUE(c.Propose(id, v1::POPULATION_CONTROLLERS, 0, {genomes[3], genomes[4], genomes[5]}, 3).ok());
    server.Kill(SIGKILL);
  }
  ServerProcess restarted(db);
  client::Client c(restarted.target());
  auto e = c.GetExperiment(id);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->awaiting_proposals_size(), 0);  // nothing of generation 0 is missing
  auto again = c.Propose(id, v1::POPULATION_CONTROLLERS, 0, genomes);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), 6u);
  auto tasks = c.AskPairs(id, 100, "w");  // the pairs of every individual proposed
  ASSERT_TRUE(tasks.ok());
  EXPECT_EQ(tasks->size(), 12u);
}

TEST(CrashRecovery, ASigtermWhileClientsTellLosesNoAcknowledgedTellAndExitsCleanly) {
  const std::string db = TempDir() + "/coevo.db";
  std::string id;
  std::mutex mu;
  std::vector<v1::PairFitness> acknowledged;
  {
    ServerProcess server(db);
    client::Client admin(server.target());
    v1::ExperimentSpec spec = Spec();
    spec.mutable_configuration_ga()->set_population_size(200);
    spec.mutable_controller_ga()->set_population_size(200);
    auto e = admin.CreateExperiment(spec);
    ASSERT_TRUE(e.ok());
    id = e->id();
    std::atomic<bool> stop{false};
    std::vector<std::thread> clients;
    for (int k = 0; k < 4; ++k) {
      clients.emplace_back([&, k] {
        client::Client c(server.target(), /*timeout_s=*/5);
        while (!stop) {
          auto tasks = c.AskPairs(id, 1, "client-" + std::to_string(k));
          if (!tasks.ok()) return;  // the server is going away
          if (tasks->empty()) {     // the others hold the rest of the generation
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            continue;
          }
          v1::PairFitness r;
          r.set_id((*tasks)[0].id());
          r.set_distance_cm(2.0);
          if (!c.Tell(id, {r}).ok()) return;
          std::lock_guard<std::mutex> lock(mu);
          acknowledged.push_back(r);
        }
      });
    }
    // At least 20 tells acknowledged, the clients still telling: then the SIGTERM, tells in flight.
    for (int i = 0; i < 3000; ++i) {
      {
        std::lock_guard<std::mutex> lock(mu);
        if (acknowledged.size() >= 20) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const int status = server.Kill(SIGTERM);
    stop = true;
    for (auto& t : clients) t.join();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "wait status " << status;
  }
  ASSERT_GE(acknowledged.size(), 20u) << "too few tells before the SIGTERM to test anything";
  ServerProcess restarted(db);
  client::Client c(restarted.target());
  auto e = c.GetExperiment(id);
  ASSERT_TRUE(e.ok()) << e.status();
  // Every acknowledged tell is stored; a tell cut off by the shutdown may be stored too.
  EXPECT_GE(e->evaluations(), acknowledged.size());
  auto again = c.Tell(id, acknowledged);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), acknowledged.size());
}

TEST(CrashRecovery, ASigtermWhileAnEvaluateAndARunSimulateExitsWithinTheDocumentedFiveSeconds) {
  const std::string db = TempDir() + "/coevo.db";
  ServerProcess server(db);
  client::Client admin(server.target());
  // Pairs of about a minute each on one core: a server-driven run and an Evaluate.
  v1::ExperimentSpec spec = Spec();
  spec.mutable_physics()->set_control_steps(5000);
  auto e = admin.CreateExperiment(spec);
  ASSERT_TRUE(e.ok()) << e.status();
  std::thread run([&] {
    client::Client c(server.target());
    (void)c.Run(e->id(), [](const v1::Progress&) { return true; });
  });
  std::thread evaluate([&] {
    v1::EvaluateRequest request;
    request.set_robot("worm5");
    request.mutable_physics()->set_control_steps(5000);
    auto* controller = request.add_pairs()->mutable_controller();
    controller->set_hidden_size(5);
    for (int i = 0; i < 32; ++i) controller->add_weights(0.1 * (i % 7) - 0.3);
    client::Client c(server.target(), 600);
    (void)c.Evaluate(request);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto start = std::chrono::steady_clock::now();
  const int status = server.Kill(SIGTERM);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.join();
  evaluate.join();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "wait status " << status;
  EXPECT_LT(took, 7.0) << "docs/SERVICE.md: in-flight calls get 5 s";
}

}  // namespace
}  // namespace coevo::api
