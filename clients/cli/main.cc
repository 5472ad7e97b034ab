// coevo: co-evolution of the configuration and control of Molecube-like modular robots.
#include <cstdio>
#include <exception>
#include <memory>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "eval/mpi_evaluator.h"

int main(int argc, char** argv) {
  // Under mpirun or srun: the worker ranks evaluate what rank 0 sends them (--evaluator mpi), and
  // only rank 0 runs the command.
  std::unique_ptr<coevo::eval::MpiSession> mpi(coevo::eval::MpiSession::Start(&argc, &argv));
  if (mpi && mpi->rank() > 0) return mpi->RunWorker();
  CLI::App app{"coevo: co-evolve the configuration and control of modular robots", "coevo"};
  app.require_subcommand(1);
  int exit_code = coevo::cli::kExitOk;
  coevo::cli::RegisterRobots(app, &exit_code);
  coevo::cli::RegisterEvaluate(app, &exit_code);
  coevo::cli::RegisterRun(app, &exit_code);
  coevo::cli::RegisterAlgorithms(app, &exit_code);
  coevo::cli::RegisterPlot(app, &exit_code);
  coevo::cli::RegisterPaper(app, &exit_code);
  coevo::cli::RegisterCompare(app, &exit_code);
  coevo::cli::RegisterReplay(app, &exit_code);
  coevo::cli::RegisterReport(app, &exit_code);
  coevo::cli::RegisterSnapshot(app, &exit_code);
  coevo::cli::RegisterPhysicsCheck(app, &exit_code);
  coevo::cli::RegisterService(app, &exit_code);
  coevo::cli::RegisterWorker(app, &exit_code);
  coevo::cli::RegisterDashboard(app, &exit_code);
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
