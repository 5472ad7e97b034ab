// coevo: co-evolution of the configuration and control of Molecube-like modular robots.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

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

namespace {

// Levenshtein distance, for "did you mean".
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// "--generation": the command's flag nearest to it ("--generations"), or empty when none is near.
std::string NearestFlag(const CLI::App& command, const std::string& given) {
  std::string nearest;
  std::size_t best = std::max<std::size_t>(2, given.size() / 4) + 1;
  for (const CLI::Option* option : command.get_options()) {
    for (const std::string& name : option->get_lnames()) {
      const std::size_t d = EditDistance(given, "--" + name);
      if (d < best) best = d, nearest = "--" + name;
    }
  }
  return nearest;
}

// A bad command line: "coevo: error: ..." as every other refusal, the flags it did not know in the
// order given, with the nearest flag of the command for each misspelled one.
int ReportParseError(const CLI::App& app, const CLI::ParseError& e) {
  const std::vector<CLI::App*> commands = app.get_subcommands();
  const CLI::App& command = commands.empty() ? app : *commands.back();
  const std::vector<std::string> extras = command.remaining();
  if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr && !extras.empty()) {
    std::string given;
    for (const std::string& extra : extras) given += " " + extra;
    std::fprintf(stderr, "coevo: error: not a flag or argument of coevo %s:%s\n", command.get_name().c_str(),
                 given.c_str());
  } else {
    std::fprintf(stderr, "coevo: error: %s\n", e.what());
  }
  for (const std::string& extra : extras) {
    if (extra.rfind("--", 0) != 0) continue;
    const std::string flag = extra.substr(0, extra.find('='));
    if (const std::string nearest = NearestFlag(command, flag); !nearest.empty()) {
      std::fprintf(stderr, "coevo: %s: did you mean %s?\n", flag.c_str(), nearest.c_str());
    }
  }
  std::fprintf(stderr, "Run %s --help for the flags.\n",
               commands.empty() ? "coevo" : ("coevo " + command.get_name()).c_str());
  return coevo::cli::kExitBadInput;
}

}  // namespace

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
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    return ReportParseError(app, e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coevo: error: %s\n", e.what());
    return coevo::cli::kExitFailure;
  }
  return exit_code;
}
