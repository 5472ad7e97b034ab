// `coevo serve` and the client subcommands that talk to a server: submit, status, watch, best,
// cancel, delete.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/local_run.h"
#include "api/service/server.h"
#include "cli/commands.h"
#include "cpp/client.h"
#include "io/message_file.h"

namespace coevo::cli {
namespace {

std::atomic<int> g_signal{0};
extern "C" void OnServeSignal(int signal) { g_signal.store(signal); }

constexpr char kDefaultServer[] = "127.0.0.1:50051";

std::string StateLabel(v1::ExperimentState s) { return v1::ExperimentState_Name(s); }

// "  awaits genomes: controllers generation 3 (4 of 4, 32 weights each)" per external population
// whose generation lacks genomes (Experiment.awaiting_proposals).
std::string AwaitedText(const v1::Experiment& e) {
  std::string out;
  for (const auto& a : e.awaiting_proposals()) {
    absl::StrAppend(&out, "  awaits genomes: ",
                    a.population() == v1::POPULATION_CONFIGURATION ? "configuration" : "controllers", " generation ",
                    a.generation(), " (", a.missing(), " of ", a.count(),
                    a.genome_length() > 0 ? absl::StrCat(", ", a.genome_length(), " weights each") : "", ")");
  }
  return out;
}

// "gen 3/20": the generations done (client::GenerationsDone, as the dashboard counts them) of the
// spec's; "gen 3" under an evaluation budget.
std::string GenerationsText(const v1::Experiment& e) {
  const std::uint32_t done = client::GenerationsDone(e);
  return e.spec().generations() > 0 ? absl::StrCat(done, "/", e.spec().generations()) : absl::StrCat(done);
}

void PrintExperiment(const v1::Experiment& e) {
  const std::string owner = e.owner().empty() ? "" : absl::StrCat("owner ", e.owner(), "  ");
  // No evaluation told yet: no best to show (0 would read as a measured distance).
  const std::string best = e.evaluations() == 0 ? "-" : absl::StrFormat("%.3f", e.best_distance_cm());
  std::printf("%-10s %-10s %-12s %-11s gen %7s  evals %7llu  best %8s cm  %s%s%s\n", e.id().c_str(),
              StateLabel(e.state()).c_str(), e.spec().robot().empty() ? e.spec().configuration().name().c_str()
                                                                      : e.spec().robot().c_str(),
              api::ModeName(e.spec().mode()).c_str(), GenerationsText(e).c_str(),
              static_cast<unsigned long long>(e.evaluations()), best.c_str(), owner.c_str(),
              e.status_message().c_str(), AwaitedText(e).c_str());
}

bool PrintProgress(const v1::Progress& p) {
  if (p.has_row()) {
    const auto& r = p.row();
    std::printf("generation %u %s: evaluations %llu best %.3f mean %.3f sd %.3f best_so_far %.3f\n", r.generation(),
                r.population() == v1::POPULATION_CONFIGURATION ? "configuration" : "controllers",
                static_cast<unsigned long long>(r.evaluations()), r.best(), r.mean(), r.stddev(), r.best_so_far());
  } else if (p.done()) {
    std::printf("done: ");
    PrintExperiment(p.experiment());
  }
  std::fflush(stdout);
  return true;
}

struct ServeFlags {
  api::ServeOptions options;
  std::string evaluator = DefaultEvaluatorBackend();
  std::string store = "sqlite";
  // ServerOptions keeps bytes; the flags take MiB.
  int max_memory_mb = static_cast<int>(api::ServerOptions{}.max_memory_bytes >> 20);
  int max_db_mb = static_cast<int>(api::ServerOptions{}.max_store_bytes >> 20);
};

// The longest --lease-s taken: a week. A longer one is more likely a slip than a plan, and the
// registry keeps a lease as nanoseconds of a steady clock, which overflow past 292 years.
constexpr double kMaxLeaseS = 7 * 24 * 3600;

// Every flag of `coevo serve`, checked before the store is opened or a port bound. The server
// takes its options as given: a negative spec limit is compared as unsigned (no limit at all),
// --max-experiments 0 refuses every experiment. A negative --threads is refused where it is parsed
// (AddThreadsFlag), as in every command.
absl::Status ValidateServe(const ServeFlags& flags) {
  const api::ServeOptions& o = flags.options;
  auto at_least_1 = [](const char* flag, int value) {
    return value >= 1 ? absl::OkStatus() : absl::InvalidArgumentError(absl::StrCat(flag, ": ", value, " must be >= 1"));
  };
  if (o.listen.empty()) return absl::InvalidArgumentError("--listen: must not be empty");
  // The TLS files, the tokens and a plaintext --listen that is not loopback: api::Server::Start,
  // before it opens the store.
  if (o.db.empty()) return absl::InvalidArgumentError("--db: must not be empty");
  if (!std::isfinite(o.server.lease_s)) {
    return absl::InvalidArgumentError(absl::StrCat("--lease-s: ", o.server.lease_s, " is not finite"));
  }
  if (o.server.lease_s <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("--lease-s: ", o.server.lease_s, " must be > 0"));
  }
  if (o.server.lease_s > kMaxLeaseS) {
    return absl::InvalidArgumentError(
        absl::StrCat("--lease-s: ", o.server.lease_s, " must be at most ", kMaxLeaseS, " (a week)"));
  }
  for (auto s : {at_least_1("--max-experiments", o.server.max_experiments),
                 at_least_1("--max-population", o.server.limits.max_population),
                 at_least_1("--max-control-steps", o.server.limits.max_control_steps),
                 at_least_1("--max-hidden", o.server.limits.max_hidden_size),
                 at_least_1("--max-experiment-mb", o.server.limits.max_experiment_mb),
                 at_least_1("--max-stored-experiments", o.max_stored_experiments),
                 at_least_1("--max-memory-mb", flags.max_memory_mb), at_least_1("--max-db-mb", flags.max_db_mb),
                 at_least_1("--max-message-bytes", o.max_message_bytes)}) {
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

int RunServe(const ServeFlags& given) {
  ServeFlags flags = given;
  if (auto s = ValidateServe(flags); !s.ok()) return ReportError(s);
  if (flags.options.server.limits.max_experiment_mb > flags.max_memory_mb) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--max-experiment-mb: ", flags.options.server.limits.max_experiment_mb,
                     " is more than --max-memory-mb ", flags.max_memory_mb, ", so no experiment could be that large")));
  }
  flags.options.server.max_memory_bytes = static_cast<std::uint64_t>(flags.max_memory_mb) << 20;
  flags.options.server.max_store_bytes = static_cast<std::uint64_t>(flags.max_db_mb) << 20;
  auto backend = EvaluatorBackend(flags.evaluator);
  if (!backend.ok()) return ReportError(backend.status());
  flags.options.server.evaluators = *std::move(backend);
  auto stores = StoreBackend(flags.store);
  if (!stores.ok()) return ReportError(stores.status());
  flags.options.stores = *std::move(stores);
  auto server = api::Server::Start(flags.options);
  if (!server.ok()) return ReportError(server.status());
  std::fprintf(stderr, "coevo serve: listening on port %d (%s), store %s, %s, %s\n", (*server)->port(),
               flags.options.listen.c_str(), flags.options.db.c_str(),
               flags.options.tls.enabled() ? (flags.options.tls.client_ca_file.empty() ? "TLS" : "TLS with client certificates")
                                           : "plaintext (loopback)",
               flags.options.tokens_file.empty() ? "no tokens (anyone may do anything)" : "tokens required");
  std::fflush(stderr);
  g_signal.store(0);
  std::signal(SIGTERM, OnServeSignal);
  std::signal(SIGINT, OnServeSignal);
  while (g_signal.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fprintf(stderr, "coevo serve: shutting down (signal %d)\n", g_signal.load());
  (*server)->Shutdown();
  return kExitOk;
}

struct ClientFlags {
  std::string server = kDefaultServer;
  client::ConnectionFiles connection;
  std::string id;
  std::string spec_file;
  bool watch = false;
  bool no_run = false;
  bool history = false;
  bool check = false;  // best: re-simulate the pair here, at the run's physics and at the check physics
};

absl::StatusOr<std::unique_ptr<client::Client>> Connect(const ClientFlags& flags) {
  auto connection = client::ReadConnection(flags.connection);
  if (!connection.ok()) return connection.status();
  return std::make_unique<client::Client>(flags.server, *connection);
}

int RunSubmit(const ClientFlags& flags) {
  v1::ExperimentSpec spec;
  if (auto s = ReadMessageFlag("spec", flags.spec_file, &spec); !s.ok()) return ReportError(s);
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  client::Client& c = **connected;
  auto created = c.CreateExperiment(spec);
  if (!created.ok()) return ReportError(created.status());
  if (flags.no_run) {  // clients (coevo worker) drive it
    std::printf("%s\n", created->id().c_str());
    return kExitOk;
  }
  // The server drives it; the first progress message says the run has started.
  auto status = c.Run(created->id(), [&](const v1::Progress& p) { return flags.watch ? PrintProgress(p) : false; });
  if (!status.ok()) return ReportError(status);
  std::printf("%s\n", created->id().c_str());
  return kExitOk;
}

int RunStatus(const ClientFlags& flags) {
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  client::Client& c = **connected;
  if (flags.id.empty()) {
    auto all = c.ListExperiments();
    if (!all.ok()) return ReportError(all.status());
    for (const auto& e : *all) PrintExperiment(e);
    return kExitOk;
  }
  auto e = c.GetExperiment(flags.id, flags.history);
  if (!e.ok()) return ReportError(e.status());
  if (flags.history) {
    std::printf("%s\n", io::ToJson(*e, true).c_str());
  } else {
    PrintExperiment(*e);
  }
  return kExitOk;
}

int RunWatch(const ClientFlags& flags) {
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  client::Client& c = **connected;
  auto s = c.Watch(flags.id, PrintProgress);
  return s.ok() ? kExitOk : ReportError(s);
}

int RunBest(const ClientFlags& flags) {
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  client::Client& c = **connected;
  auto best = c.GetBest(flags.id);
  if (!best.ok()) return ReportError(best.status());
  if (!flags.check) {
    std::printf("%s\n", io::ToJson(best->best(), true).c_str());
    return kExitOk;
  }
  if (!best->has_best()) {
    return ReportError(absl::FailedPreconditionError(absl::StrCat(flags.id, ": no pair has succeeded yet")));
  }
  auto experiment = c.GetExperiment(flags.id);
  if (!experiment.ok()) return ReportError(experiment.status());
  // Re-simulated on this machine: its whole evaluation at the experiment's physics (a pair its
  // workers told carries only a distance), the check physics' and the share kept there.
  auto checked = api::CheckRunBest(experiment->spec(), best->best(), /*simulate_again=*/true);
  if (!checked.ok()) return ReportError(checked.status());
  const double told = best->best().evaluation().distance_cm();
  if (std::abs(checked->evaluation().distance_cm() - told) > 1e-6) {
    std::fprintf(stderr, "coevo: warning: the best pair re-simulated here goes %.6f cm; %.6f cm was told\n",
                 checked->evaluation().distance_cm(), told);
  }
  std::printf("%s\n", io::ToJson(*checked, true).c_str());
  return kExitOk;
}

int RunDelete(const ClientFlags& flags) {
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  if (auto s = (*connected)->DeleteExperiment(flags.id); !s.ok()) return ReportError(s);
  std::printf("deleted %s\n", flags.id.c_str());
  return kExitOk;
}

int RunCancel(const ClientFlags& flags) {
  auto connected = Connect(flags);
  if (!connected.ok()) return ReportError(connected.status());
  client::Client& c = **connected;
  auto e = c.CancelExperiment(flags.id);
  if (!e.ok()) return ReportError(e.status());
  PrintExperiment(*e);
  return kExitOk;
}

CLI::App* ClientCommand(CLI::App& app, const char* name, const char* help, std::shared_ptr<ClientFlags> flags) {
  auto* cmd = app.add_subcommand(name, help);
  cmd->add_option("--server", flags->server, "The coevo server")->capture_default_str();
  AddConnectionFlags(cmd, &flags->connection);
  return cmd;
}

}  // namespace

void RegisterService(CLI::App& app, int* exit_code) {
  auto serve = std::make_shared<ServeFlags>();
  auto* cmd = app.add_subcommand("serve", "Serve the ask/tell gRPC API (durable experiments in SQLite)");
  auto& o = serve->options;
  cmd->add_option("--listen", o.listen, "Address to listen on (port 0: any free port)")->capture_default_str();
  cmd->add_option("--store", serve->store, StoreFlagHelp())->capture_default_str();
  cmd->add_option("--db", o.db, "Where the store keeps the experiments (sqlite: its database file)")->capture_default_str();
  AddThreadsFlag(cmd, &o.server.threads, "Evaluation");
  cmd->add_option("--lease-s", o.server.lease_s, "Seconds before an unanswered candidate is offered again")
      ->capture_default_str();
  cmd->add_option("--max-experiments", o.server.max_experiments, "Experiments created or running at once")
      ->capture_default_str();
  cmd->add_option("--max-population", o.server.limits.max_population, "Largest population of a spec")
      ->capture_default_str();
  cmd->add_option("--max-control-steps", o.server.limits.max_control_steps, "Most control steps of a spec")
      ->capture_default_str();
  cmd->add_option("--max-hidden", o.server.limits.max_hidden_size, "Largest controller hidden layer (genome length)")
      ->capture_default_str();
  cmd->add_option("--max-experiment-mb", o.server.limits.max_experiment_mb,
                  "Largest estimated memory of one experiment (MiB)")
      ->capture_default_str();
  cmd->add_option("--max-stored-experiments", o.max_stored_experiments, "Experiments stored, in any state")
      ->capture_default_str();
  cmd->add_option("--max-memory-mb", serve->max_memory_mb,
                  "Estimated memory of all the experiments held, together (MiB); a Create beyond it is refused")
      ->capture_default_str();
  cmd->add_option("--max-db-mb", serve->max_db_mb,
                  "Bound on the database with what its running experiments may still add (MiB); a Create beyond it is refused")
      ->capture_default_str();
  cmd->add_option("--max-message-bytes", o.max_message_bytes, "Largest request or reply")->capture_default_str();
  AddEvaluatorFlag(cmd, &serve->evaluator);
  cmd->add_option("--tls-cert", o.tls.cert_file, "Serve over TLS with this certificate chain (PEM)");
  cmd->add_option("--tls-key", o.tls.key_file, "The certificate's private key (PEM; others may not read the file)");
  cmd->add_option("--tls-client-ca", o.tls.client_ca_file,
                  "Ask every client for a certificate signed by this CA (PEM): mutual TLS");
  cmd->add_option("--tokens", o.tokens_file,
                  "Require a token on every call: a file of NAME TOKEN lines (others may not read it); an experiment "
                  "is owned by the token that created it");
  cmd->callback([serve, exit_code] { *exit_code = RunServe(*serve); });

  auto submit = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "submit", "Submit an experiment spec to a server, which runs it; prints its id", submit);
  cmd->add_option("spec", submit->spec_file, "ExperimentSpec file (.json or text format)")->required();
  cmd->add_flag("--watch", submit->watch, "Stay and print its progress until it ends");
  cmd->add_flag("--no-run", submit->no_run,
                "Only create it: clients drive it (coevo worker, or your own Ask and Tell calls)")
      ->excludes(cmd->get_option("--watch"));
  cmd->callback([submit, exit_code] { *exit_code = RunSubmit(*submit); });

  auto status = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "status", "Show one experiment, or list them all", status);
  cmd->add_option("id", status->id, "Experiment id (default: all)");
  cmd->add_flag("--history", status->history, "The whole experiment as JSON, with its history");
  cmd->callback([status, exit_code] { *exit_code = RunStatus(*status); });

  auto watch = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "watch", "Print an experiment's progress per generation until it ends", watch);
  cmd->add_option("id", watch->id, "Experiment id")->required();
  cmd->callback([watch, exit_code] { *exit_code = RunWatch(*watch); });

  auto best = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "best", "Print the best pair of an experiment and its evaluation", best);
  cmd->add_option("id", best->id, "Experiment id")->required();
  cmd->add_flag("--check", best->check,
                "Re-simulate the pair here: its whole evaluation at the experiment's physics (workers tell only a "
                "distance), at the check physics (half the timestep) and the share of its distance kept there");
  cmd->callback([best, exit_code] { *exit_code = RunBest(*best); });

  auto cancel = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "cancel", "Cancel an experiment", cancel);
  cmd->add_option("id", cancel->id, "Experiment id")->required();
  cmd->callback([cancel, exit_code] { *exit_code = RunCancel(*cancel); });

  auto del = std::make_shared<ClientFlags>();
  cmd = ClientCommand(app, "delete", "Delete an experiment and its record from the server", del);
  cmd->add_option("id", del->id, "Experiment id")->required();
  cmd->callback([del, exit_code] { *exit_code = RunDelete(*del); });
}

}  // namespace coevo::cli
