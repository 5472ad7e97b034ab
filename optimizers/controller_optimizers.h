// The controller population's optimizers, from one table. A row names the v1 enum value that
// selects the optimizer (in specs, CoevolutionOptions and saved states alike), its name (saved
// states, summaries, the CLI), a description, and how its options in CoevolutionOptions are
// checked and made into an instance with the coordinator's seed, population and budget. Adding
// an optimizer: its own files, its options field in CoevolutionOptions, a row here.
#pragma once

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
  std::string name;
  std::string description;
  // Its own options in `options`, with the coordinator's seed, the controller population and
  // CoordinatedBudget(): checked (INVALID_ARGUMENT names the field), or made.
  std::function<absl::Status(const CoevolutionOptions& options)> validate;
  std::function<absl::StatusOr<std::unique_ptr<Optimizer>>(const CoevolutionOptions& options)> create;
};

// Every row, in enum order.
const std::vector<ControllerOptimizerInfo>& ControllerOptimizers();
// The row of `kind`; INVALID_ARGUMENT "controller_optimizer: ..." for a value no row has.
absl::StatusOr<const ControllerOptimizerInfo*> FindControllerOptimizer(v1::ControllerOptimizer kind);

}  // namespace coevo::opt
