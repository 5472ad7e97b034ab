// What the `coevo` subcommands share. Each command is a `void RegisterX(CLI::App& app, int*
// exit_code)` in its own file that adds its subcommand to the app (its callback sets the process's
// exit code), and a row of the commands' table (clients/cli/CMakeLists.txt, COEVO_CLI_COMMANDS).
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include <google/protobuf/message.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "api/store/store.h"
#include "eval/evaluator.h"

namespace coevo::client {
struct ConnectionFiles;
}

namespace coevo::cli {

// Exit codes: 0 success, 1 failure at run time, 2 bad input (the message names the field).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInterrupted = 130;  // stopped by Ctrl-C, files consistent

// Prints "coevo: error: MESSAGE" and returns the exit code for the status.
int ReportError(const absl::Status& status);

// The evaluation back ends an --evaluator flag names, a row each, generated from the
// coevo_evaluator_backend calls (cmake/CoevoTables.cmake) in their order: "local" (this process)
// and "mpi" (the worker ranks of the MPI job this process is rank 0 of; docs/CLUSTER.md).
const std::vector<eval::EvaluatorBackendInfo>& EvaluatorBackends();
// The back end of that name; INVALID_ARGUMENT naming --evaluator and the names it takes.
absl::StatusOr<eval::EvaluatorFactory> EvaluatorBackend(const std::string& name);
// "Where pairs are evaluated: bullet (this process, --threads) or mpi (...)".
std::string EvaluatorFlagHelp();

// The stores `coevo serve --store` names, a row each, generated from the coevo_store_backend calls.
const std::vector<api::StoreBackendInfo>& StoreBackends();
// The store of that name; INVALID_ARGUMENT naming --store and the names it takes.
absl::StatusOr<api::StoreFactory> StoreBackend(const std::string& name);
// "Where the experiments are kept: sqlite (...)".
std::string StoreFlagHelp();

// The flags several commands share, each defined once (common_flags.cc). A command registers
// them where its --help lists them.
//
// --threads: "WHOSE threads; 0 = all cores", its default shown.
void AddThreadsFlag(CLI::App* cmd, int* threads, const std::string& whose = "Worker");
// --evaluator: a row of EvaluatorBackends(), its default shown.
void AddEvaluatorFlag(CLI::App* cmd, std::string* evaluator);
// The back end an --evaluator that is not given names: the table's first row ("local").
std::string DefaultEvaluatorBackend();
// --steps: control steps per evaluation, over the physics' default (unset: not given; a negative
// number is refused by the parser, naming the flag).
void AddStepsFlag(CLI::App* cmd, std::optional<unsigned>* steps,
                  const std::string& help = "Control steps per evaluation (default 100)");
// A client command's --tls, --tls-ca, --tls-cert, --tls-key and --token-file (or
// $COEVO_TOKEN_FILE), read with client::ReadConnection. With `client_cert_flags`, the client's
// certificate and key are --client-cert and --client-key (a command that serves with --tls-cert
// and --tls-key of its own).
void AddConnectionFlags(CLI::App* cmd, client::ConnectionFiles* files, bool client_cert_flags = false);

// io::ReadMessageFile of the file a flag names, its error prefixed by the flag ("--spec: x.json:
// cannot open file").
absl::Status ReadMessageFlag(const std::string& flag, const std::string& path, google::protobuf::Message* message);

}  // namespace coevo::cli
