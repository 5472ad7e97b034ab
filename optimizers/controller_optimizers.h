// The controller population's optimizers, from one table. A row names the v1 enum value that
// selects the optimizer (in specs, CoevolutionOptions and saved states alike), its name (saved
// states, summaries, the CLI), a description, and everything the rest of the system does with
// it: its spec message resolved to the defaults of its options struct, read into its options in
// CoevolutionOptions, and its instance made with the coordinator's seed, population and budget.
// Nothing outside this table (specs, local runs, the service, the CLI) names one optimizer.
// Each row is a function in its own file (controller_ga_row.cc, nlopt_row.cc, ..., made with
// controller_optimizer_row.h), and the table lists them in the order of their
// coevo_controller_optimizer lines in optimizers/CMakeLists.txt (cmake/CoevoTables.cmake).
// Adding an optimizer: docs/ARCHITECTURE.md, "Adding things".
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "optimizers/optimizer.h"

namespace coevo::opt {

struct CoevolutionOptions;

// The coordinator owns the budget: its sub-optimizers never stop on their own account.
Budget CoordinatedBudget();

struct ControllerOptimizerInfo {
  v1::ControllerOptimizer kind;
  std::string name;         // saved states (controller_optimizer_kind), `coevo run --algorithm`
  std::string description;  // `coevo algorithms`

  // Its spec message (experiment.proto). Every row's is resolved, checked and read, in table
  // order, whichever optimizer a spec selects: a resolved spec shows every optimizer's values.
  //
  // Sets the unset fields of its spec message to the defaults of its options struct (a row may
  // read a field of an earlier row, already resolved).
  std::function<void(v1::ExperimentSpec* spec)> resolve;
  // What the schema cannot check in a resolved spec (an enum value no version names), before
  // anything else of the spec; INVALID_ARGUMENT names the field ("controller_ga.centre: ...").
  // Null: nothing to check.
  std::function<absl::Status(const v1::ExperimentSpec& spec)> check;
  // Its population: the field that holds it (the server's limit applies) and its value in a
  // resolved spec, and how `--population` sets it.
  std::string population_field;
  std::function<std::uint64_t(const v1::ExperimentSpec& spec)> population;
  std::function<void(std::uint32_t size, v1::ExperimentSpec* spec)> set_population;
  // Its options in `options`, from a resolved spec (whose other checks are the options' own
  // Validate(), through `validate` below).
  std::function<void(const v1::ExperimentSpec& spec, CoevolutionOptions* options)> read;
  // How summary.json names a run of it ("ga", or the NLopt algorithm). Null: `name`.
  std::function<std::string(const v1::ExperimentSpec& spec)> label;
  // A family of algorithms taken by name (NLopt's): makes `spec` run `algorithm`. Null: the row
  // is taken by its `name` alone.
  std::function<void(const std::string& algorithm, v1::ExperimentSpec* spec)> choose_algorithm;

  // Its own options in `options`, with the coordinator's seed, the controller population and
  // CoordinatedBudget(): checked (INVALID_ARGUMENT names the field), or made.
  std::function<absl::Status(const CoevolutionOptions& options)> validate;
  std::function<absl::StatusOr<std::unique_ptr<Optimizer>>(const CoevolutionOptions& options)> create;
};

// Every row, in enum order.
const std::vector<ControllerOptimizerInfo>& ControllerOptimizers();
// The row of `kind`; INVALID_ARGUMENT "controller_optimizer: ..." for a value no row has.
absl::StatusOr<const ControllerOptimizerInfo*> FindControllerOptimizer(v1::ControllerOptimizer kind);
// `coevo run --algorithm NAME`: makes `spec` run the row named NAME (one that is not a family),
// else the algorithm NAME of the family row (NLopt's, whose validation refuses a name it does not
// know, naming nlopt.algorithm).
absl::Status ChooseControllerOptimizer(const std::string& name, v1::ExperimentSpec* spec);
// summary.json's controller_optimizer of a resolved, valid spec.
std::string ControllerOptimizerLabel(const v1::ExperimentSpec& spec);

}  // namespace coevo::opt
