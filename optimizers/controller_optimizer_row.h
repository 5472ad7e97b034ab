// What a row of ControllerOptimizers() is made with (controller_optimizers.h): the row of an
// optimizer class and its options struct, with the `validate` and `create` that every row has
// alike. Included by the rows' own files (controller_ga_row.cc, nlopt_row.cc, ...), which add the
// spec side: `resolve`, `population*`, `read` and, where needed, `check`, `label`,
// `choose_algorithm`.
#pragma once

#include <any>
#include <memory>
#include <utility>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"
#include "optimizers/controller_optimizers.h"

namespace coevo::opt {

namespace row_internal {

// The row's own options with the coordinator's seed, the controller population and
// CoordinatedBudget(): the coordinator owns the budget, the row everything else.
template <typename Options>
Options Coordinated(Options options, const CoevolutionOptions& o) {
  options.seed = o.seed;
  options.budget = CoordinatedBudget();
  options.population = v1::POPULATION_CONTROLLERS;
  return options;
}

template <typename Impl, typename Options, typename Own>
ControllerOptimizerInfo MakeRow(v1::ControllerOptimizer kind, const char* name, const char* description, Own own) {
  ControllerOptimizerInfo row;
  row.kind = kind;
  row.name = name;
  row.description = description;
  row.validate = [own](const CoevolutionOptions& o) -> absl::Status {
    absl::StatusOr<Options> options = own(o);
    if (!options.ok()) return options.status();
    return options->Validate();
  };
  row.create = [own](const CoevolutionOptions& o) -> absl::StatusOr<std::unique_ptr<Optimizer>> {
    absl::StatusOr<Options> options = own(o);
    if (!options.ok()) return options.status();
    auto made = Impl::Create(*options);
    if (!made.ok()) return made.status();
    return std::unique_ptr<Optimizer>(*std::move(made));
  };
  return row;
}

}  // namespace row_internal

// The row of `Impl` (a static Create(const Options&) and an Options::Validate()), whose options
// are the field `field` of CoevolutionOptions (the built-in optimizers: controller_ga, nlopt,
// external_controllers, which callers set by name).
template <typename Impl, typename Options>
ControllerOptimizerInfo Row(v1::ControllerOptimizer kind, const char* name, const char* description,
                            Options CoevolutionOptions::*field) {
  return row_internal::MakeRow<Impl, Options>(
      kind, name, description,
      [field](const CoevolutionOptions& o) -> absl::StatusOr<Options> { return row_internal::Coordinated(o.*field, o); });
}

// The row of `Impl` whose options have no field of their own in CoevolutionOptions: they are kept
// in `CoevolutionOptions::row_options[kind]`, which its `read` sets with SetRowOptions. An
// optimizer added as its own files and a table line needs nothing else of CoevolutionOptions.
template <typename Impl, typename Options>
ControllerOptimizerInfo Row(v1::ControllerOptimizer kind, const char* name, const char* description) {
  return row_internal::MakeRow<Impl, Options>(
      kind, name, description, [kind](const CoevolutionOptions& o) -> absl::StatusOr<Options> {
        const auto found = o.row_options.find(kind);
        // Unset (options made by hand, not from a spec): the struct's defaults.
        if (found == o.row_options.end()) return row_internal::Coordinated(Options{}, o);
        const Options* options = std::any_cast<Options>(&found->second);
        if (options == nullptr) {
          return absl::InvalidArgumentError(
              absl::StrCat("controller_optimizer: the options held for value ", static_cast<int>(kind),
                           " are not of its optimizer's type"));
        }
        return row_internal::Coordinated(*options, o);
      });
}

// Sets the options of such a row (in its `read`).
template <typename Options>
void SetRowOptions(v1::ControllerOptimizer kind, Options options, CoevolutionOptions* o) {
  o->row_options[kind] = std::move(options);
}

}  // namespace coevo::opt
