// The `coevo` subcommands. Each Register* adds its subcommand to the app; the callback runs
// it and returns the process's exit code through CommandResult.
#pragma once

#include <CLI/CLI.hpp>

namespace coevo::cli {

// Exit codes: 0 success, 1 failure at run time, 2 bad input (the message names the field).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

void RegisterRobots(CLI::App& app, int* exit_code);
void RegisterEvaluate(CLI::App& app, int* exit_code);

}  // namespace coevo::cli
