// coevo dashboard: a web dashboard of a service's experiments and of run directories
// (docs/VIEWING.md). The dashboard library (clients/dashboard) serves the pages; this command
// parses the flags, checks the addresses and the TLS files, and gives it the physics it has not
// got: the best pair's replay in 3D and its check at the finer physics.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/local_run.h"
#include "api/service/auth.h"
#include "api/service/tls.h"
#include "cli/commands.h"
#include "cli/replay_page.h"
#include "cpp/client.h"
#include "dashboard/runs_source.h"
#include "dashboard/server.h"
#include "dashboard/service_source.h"
#include "eval/local_evaluator.h"

namespace coevo::cli {
namespace {

std::atomic<int> g_dashboard_signal{0};
extern "C" void OnDashboardSignal(int signal) { g_dashboard_signal.store(signal); }

struct DashboardFlags {
  std::string server;
  client::ConnectionFiles connection;
  std::string runs;
  std::string listen = "127.0.0.1:8080";
  std::string tls_cert;
  std::string tls_key;
  bool allow_control = false;
};

// "HOST:PORT" or "[V6]:PORT" -> host and port; INVALID_ARGUMENT names --listen.
absl::Status SplitListen(const std::string& listen, std::string* host, int* port) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return absl::InvalidArgumentError(absl::StrCat("--listen ", listen, ": not HOST:PORT (e.g. 127.0.0.1:8080)"));
  }
  *host = listen.substr(0, colon);
  if (host->size() > 2 && host->front() == '[' && host->back() == ']') *host = host->substr(1, host->size() - 2);
  if (!absl::SimpleAtoi(listen.substr(colon + 1), port) || *port < 0 || *port > 65535) {
    return absl::InvalidArgumentError(absl::StrCat("--listen ", listen, ": the port must be a number in 0..65535"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReplayOf(const dashboard::BestPairToReplay& best) {
  if (auto s = ViewerAvailable(); !s.ok()) return s;
  auto prepared = api::PrepareExperiment(best.spec);
  if (!prepared.ok()) return prepared.status();
  v1::Trajectory trajectory;
  auto evaluation = eval::EvaluatePair(prepared->robot, best.best.pair(), prepared->spec.physics(), {}, &trajectory);
  if (!evaluation.ok()) return evaluation.status();
  return ReplayPage(trajectory, best.title);
}

absl::StatusOr<v1::RunBest> CheckOf(const v1::ExperimentSpec& spec, const v1::RunBest& best) {
  return api::CheckRunBest(spec, best, /*simulate_again=*/false);
}

int RunDashboard(const DashboardFlags& flags) {
  if (flags.server.empty() && flags.runs.empty()) {
    return ReportError(absl::InvalidArgumentError("--server or --runs: give one or both (what the dashboard shows)"));
  }
  dashboard::DashboardOptions options;
  if (auto s = SplitListen(flags.listen, &options.host, &options.port); !s.ok()) return ReportError(s);
  api::TlsOptions tls;
  tls.cert_file = flags.tls_cert;
  tls.key_file = flags.tls_key;
  if (tls.enabled()) {
    if (auto checked = api::ReadServerTls(tls); !checked.ok()) return ReportError(checked.status());
  } else if (!api::IsLoopbackListen(flags.listen)) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat(
        "--listen ", flags.listen,
        ": plain HTTP is served on a loopback address only (127.0.0.0/8, ::1, localhost): give --tls-cert and "
        "--tls-key to serve on a network")));
  }
  options.tls_cert_file = flags.tls_cert;
  options.tls_key_file = flags.tls_key;
  options.allow_control = flags.allow_control;
  options.replay_page = &ReplayOf;

  std::vector<std::unique_ptr<dashboard::Source>> sources;
  dashboard::RunsSource* runs = nullptr;
  if (!flags.server.empty()) {
    auto connection = client::ReadConnection(flags.connection);
    if (!connection.ok()) return ReportError(connection.status());
    dashboard::ServiceSourceOptions service;
    service.target = flags.server;
    service.check_best = &CheckOf;
    sources.push_back(std::make_unique<dashboard::ServiceSource>(
        std::make_unique<client::Client>(flags.server, *connection), service));
  }
  if (!flags.runs.empty()) {
    dashboard::RunsSourceOptions run_options;
    run_options.resolve_spec = [](const v1::ExperimentSpec& spec) -> absl::StatusOr<v1::ExperimentSpec> {
      auto prepared = api::PrepareExperiment(spec);
      if (!prepared.ok()) return prepared.status();
      return prepared->spec;
    };
    auto opened = dashboard::RunsSource::Open(flags.runs, run_options);
    if (!opened.ok()) return ReportError(opened.status());
    runs = opened->get();
    sources.push_back(*std::move(opened));
  }
  auto started = dashboard::Dashboard::Start(std::move(sources), runs, options);
  if (!started.ok()) return ReportError(started.status());
  std::unique_ptr<dashboard::Dashboard> d = *std::move(started);
  std::fprintf(stderr, "coevo dashboard: %s://%s:%d/ (%s%s%s), %s\n", options.tls_cert_file.empty() ? "http" : "https",
               options.host.find(':') != std::string::npos ? ("[" + options.host + "]").c_str() : options.host.c_str(),
               d->port(), flags.server.empty() ? "" : ("service " + flags.server).c_str(),
               !flags.server.empty() && !flags.runs.empty() ? ", " : "",
               flags.runs.empty() ? "" : ("runs under " + flags.runs).c_str(),
               flags.allow_control ? "cancel and delete allowed" : "read-only");
  std::fflush(stderr);
  g_dashboard_signal.store(0);
  std::signal(SIGTERM, OnDashboardSignal);
  std::signal(SIGINT, OnDashboardSignal);
  while (g_dashboard_signal.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  d->Shutdown();
  return kExitOk;
}

}  // namespace

void RegisterDashboard(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<DashboardFlags>();
  auto* cmd = app.add_subcommand("dashboard", "A web dashboard of a service's experiments and of run directories, live");
  cmd->add_option("--server", flags->server, "The coevo service to show (HOST:PORT, as gRPC takes it)");
  AddConnectionFlags(cmd, &flags->connection, /*client_cert_flags=*/true);
  cmd->add_option("--runs", flags->runs,
                  "A folder of run directories to show (every directory below it with a spec.json, finished or "
                  "still being written, and every study directory of coevo paper or compare)");
  cmd->add_option("--listen", flags->listen, "Address of the web server (port 0: any free port)")->capture_default_str();
  cmd->add_option("--tls-cert", flags->tls_cert, "Serve HTTPS with this certificate chain (PEM); needed off loopback");
  cmd->add_option("--tls-key", flags->tls_key, "Its private key (PEM)");
  cmd->add_flag("--allow-control", flags->allow_control,
                "Offer cancel and delete on the experiment pages (done with this dashboard's token)");
  cmd->callback([flags, exit_code] { *exit_code = RunDashboard(*flags); });
}

}  // namespace coevo::cli
