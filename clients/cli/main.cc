// coevo: co-evolution of the configuration and control of Molecube-like modular robots.
#include <cstdio>
#include <exception>
#include <memory>

#include <CLI/CLI.hpp>

#include "cli/command_table.h"  // generated: COEVO_CLI_COMMANDS (clients/cli/CMakeLists.txt)
#include "cli/commands.h"
#include "eval/mpi_evaluator.h"

namespace coevo::cli {
// Each command's function, defined in its own file.
#define COEVO_CLI_COMMAND_DECLARATION(row) void row(CLI::App& app, int* exit_code);
COEVO_CLI_COMMANDS(COEVO_CLI_COMMAND_DECLARATION)
#undef COEVO_CLI_COMMAND_DECLARATION
}  // namespace coevo::cli

int main(int argc, char** argv) {
  // Under mpirun or srun: the worker ranks evaluate what rank 0 sends them (--evaluator mpi), and
  // only rank 0 runs the command.
  std::unique_ptr<coevo::eval::MpiSession> mpi(coevo::eval::MpiSession::Start(&argc, &argv));
  if (mpi && mpi->rank() > 0) return mpi->RunWorker();
  CLI::App app{"coevo: co-evolve the configuration and control of modular robots", "coevo"};
  app.require_subcommand(1);
  int exit_code = coevo::cli::kExitOk;
#define COEVO_CLI_COMMAND_REGISTRATION(row) coevo::cli::row(app, &exit_code);
  COEVO_CLI_COMMANDS(COEVO_CLI_COMMAND_REGISTRATION)
#undef COEVO_CLI_COMMAND_REGISTRATION
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : coevo::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coevo: error: %s\n", e.what());
    return coevo::cli::kExitFailure;
  }
  return exit_code;
}
