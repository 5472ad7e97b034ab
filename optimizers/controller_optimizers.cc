#include "optimizers/controller_optimizers.h"

#include <limits>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"

namespace coevo::opt {
namespace {

// A row for an optimizer class `Impl` whose options `Options` are the field `field` of
// CoevolutionOptions.
template <typename Impl, typename Options>
ControllerOptimizerInfo Row(v1::ControllerOptimizer kind, const char* name, const char* description,
                            Options CoevolutionOptions::*field) {
  auto own = [field](const CoevolutionOptions& o) {
    Options options = o.*field;
    options.seed = o.seed;
    options.budget = CoordinatedBudget();
    options.population = v1::POPULATION_CONTROLLERS;
    return options;
  };
  return {kind, name, description, [own](const CoevolutionOptions& o) { return own(o).Validate(); },
          [own](const CoevolutionOptions& o) -> absl::StatusOr<std::unique_ptr<Optimizer>> {
            auto made = Impl::Create(own(o));
            if (!made.ok()) return made.status();
            return std::unique_ptr<Optimizer>(*std::move(made));
          }};
}

}  // namespace

Budget CoordinatedBudget() {
  Budget budget;
  budget.max_generations = std::numeric_limits<int>::max();
  budget.max_evaluations = 0;
  return budget;
}

const std::vector<ControllerOptimizerInfo>& ControllerOptimizers() {
  static const auto* table = new std::vector<ControllerOptimizerInfo>{
      Row<ControllerGa>(v1::CONTROLLER_OPTIMIZER_GA, "ga", "the paper's controller GA (Table II, Fig. 4)",
                        &CoevolutionOptions::controller_ga),
      Row<NloptOptimizer>(v1::CONTROLLER_OPTIMIZER_NLOPT, "nlopt",
                          "a derivative-free NLopt algorithm (nlopt.algorithm), in generations",
                          &CoevolutionOptions::nlopt),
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

}  // namespace coevo::opt
