// `coevo worker`: an elastic worker of a coevo server (clients/cpp/worker.h).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "cli/commands.h"
#include "cpp/worker.h"

namespace coevo::cli {
namespace {

std::atomic<int> g_worker_signal{0};
extern "C" void OnWorkerSignal(int signal) { g_worker_signal.store(signal); }

struct WorkerFlags {
  client::WorkerOptions options;
  client::ConnectionFiles connection;
  std::string evaluator = DefaultEvaluatorBackend();
  bool quiet = false;
};

int RunWorkerCommand(const WorkerFlags& flags) {
  client::WorkerOptions options = flags.options;
  auto connection = client::ReadConnection(flags.connection);
  if (!connection.ok()) return ReportError(connection.status());
  options.connection = *std::move(connection);
  auto backend = EvaluatorBackend(flags.evaluator);
  if (!backend.ok()) return ReportError(backend.status());
  options.evaluators = *std::move(backend);
  options.stop = [] { return g_worker_signal.load() != 0; };
  if (!flags.quiet) {
    options.log = [](const std::string& line) {
      std::fprintf(stderr, "coevo worker: %s\n", line.c_str());
      std::fflush(stderr);
    };
  }
  g_worker_signal.store(0);
  auto previous_term = std::signal(SIGTERM, OnWorkerSignal);
  auto previous_int = std::signal(SIGINT, OnWorkerSignal);
  auto stats = client::RunWorker(options);
  std::signal(SIGTERM, previous_term);
  std::signal(SIGINT, previous_int);
  if (!stats.ok()) {
    // A bad option is bad input (exit 2), naming its flag as the user typed it.
    if (stats.status().code() == absl::StatusCode::kInvalidArgument) {
      std::string message(stats.status().message());
      for (char& c : message.replace(0, 0, "--")) {
        if (c == ':') break;
        if (c == '_') c = '-';
      }
      return ReportError(absl::InvalidArgumentError(message));
    }
    return ReportError(stats.status());
  }
  const auto& s = *stats;
  std::fprintf(stderr,
               "coevo worker: %llu evaluations (%llu recorded, %llu told too late) in %llu batches, %.1f s simulating, "
               "%llu retries%s\n",
               static_cast<unsigned long long>(s.evaluations), static_cast<unsigned long long>(s.accepted),
               static_cast<unsigned long long>(s.dropped), static_cast<unsigned long long>(s.batches), s.evaluate_s,
               static_cast<unsigned long long>(s.retries),
               g_worker_signal.load() != 0 ? absl::StrFormat("; stopped by signal %d", g_worker_signal.load()).c_str()
                                           : "");
  return kExitOk;
}

}  // namespace

void RegisterWorker(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<WorkerFlags>();
  auto& o = flags->options;
  auto* cmd = app.add_subcommand(
      "worker", "Evaluate pairs for a coevo server: ask, simulate here, tell (start and stop any number of them)");
  cmd->add_option("--server", o.server, "The coevo server")->capture_default_str();
  AddConnectionFlags(cmd, &flags->connection);
  cmd->add_option("--experiment", o.experiments,
                  "An experiment to work on (repeatable; stops once all have ended). Default: every created or running "
                  "one, until stopped");
  cmd->add_option("--key", o.client_key, "Client key its pairs are leased to (default worker-HOST-PID)");
  AddThreadsFlag(cmd, &o.threads, "Evaluation");
  cmd->add_option("--batch", o.batch, "Pairs per ask; 0 = 2 x threads")->capture_default_str();
  cmd->add_option("--timeout-s", o.timeout_s, "Deadline of each call")->capture_default_str();
  cmd->add_option("--max-backoff-s", o.max_backoff_s, "Longest wait between retries while the server is unreachable")
      ->capture_default_str();
  cmd->add_option("--give-up-s", o.give_up_s, "Stop (exit 1) after the server was unreachable this long; 0 = never")
      ->capture_default_str();
  AddEvaluatorFlag(cmd, &flags->evaluator);
  cmd->add_flag("--quiet", flags->quiet, "No line per batch");
  cmd->callback([flags, exit_code] { *exit_code = RunWorkerCommand(*flags); });
}

}  // namespace coevo::cli
