#include "optimizers/controller_optimizers.h"

#include <limits>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"
#include "optimizers/controller_optimizer_table.h"  // generated: optimizers/CMakeLists.txt

namespace coevo::opt {

// Each row's function, defined in its own file (controller_ga_row.cc, ...).
#define COEVO_DECLARE_ROW(row) ControllerOptimizerInfo row();
COEVO_CONTROLLER_OPTIMIZER_ROWS(COEVO_DECLARE_ROW)
#undef COEVO_DECLARE_ROW

Budget CoordinatedBudget() {
  Budget budget;
  budget.max_generations = std::numeric_limits<int>::max();
  budget.max_evaluations = 0;
  return budget;
}

const std::vector<ControllerOptimizerInfo>& ControllerOptimizers() {
  static const auto* table = new std::vector<ControllerOptimizerInfo>{
#define COEVO_ROW(row) row(),
      COEVO_CONTROLLER_OPTIMIZER_ROWS(COEVO_ROW)
#undef COEVO_ROW
  };
  return *table;
}

absl::StatusOr<const ControllerOptimizerInfo*> FindControllerOptimizer(v1::ControllerOptimizer kind) {
  std::string known;
  for (const auto& row : ControllerOptimizers()) {
    if (row.kind == kind) return &row;
    absl::StrAppend(&known, known.empty() ? "" : ", ", row.name, " (", static_cast<int>(row.kind), ")");
  }
  return absl::InvalidArgumentError(absl::StrCat("controller_optimizer: unknown value ", static_cast<int>(kind),
                                                 "; expected one of ", known));
}

absl::Status ChooseControllerOptimizer(const std::string& name, v1::ExperimentSpec* spec) {
  for (const auto& row : ControllerOptimizers()) {
    if (!row.choose_algorithm && row.name == name) {
      spec->set_controller_optimizer(row.kind);
      return absl::OkStatus();
    }
  }
  for (const auto& row : ControllerOptimizers()) {
    if (row.choose_algorithm) {
      row.choose_algorithm(name, spec);
      return absl::OkStatus();
    }
  }
  return absl::InvalidArgumentError(absl::StrCat("algorithm: no controller optimizer is named '", name, "'"));
}

std::string ControllerOptimizerLabel(const v1::ExperimentSpec& spec) {
  auto row = FindControllerOptimizer(spec.controller_optimizer());
  if (!row.ok()) return "";
  return (*row)->label ? (*row)->label(spec) : (*row)->name;
}

}  // namespace coevo::opt
