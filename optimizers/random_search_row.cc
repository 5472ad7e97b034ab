// Random search's row: `controller_optimizer: CONTROLLER_OPTIMIZER_RANDOM_SEARCH`.
// A row of ControllerOptimizers() (controller_optimizers.h), made a row by its line in
// optimizers/CMakeLists.txt. Its options have no field of their own in CoevolutionOptions: they
// live in CoevolutionOptions::row_options (the two-argument Row, controller_optimizer_row.h).
#include "optimizers/controller_optimizer_row.h"
#include "optimizers/random_search.h"

namespace coevo::opt {

// RandomSearchSpec (spec.random_search) and RandomSearchOptions.
ControllerOptimizerInfo RandomSearchRow() {
  constexpr v1::ControllerOptimizer kKind = v1::CONTROLLER_OPTIMIZER_RANDOM_SEARCH;
  ControllerOptimizerInfo row = Row<RandomSearch, RandomSearchOptions>(
      kKind, "random_search", "random search: each generation drawn anew in the weight box (a floor to beat)");
  row.resolve = [](v1::ExperimentSpec* s) {
    // A generation and a box that follow the controller GA's (resolved before), so that the two
    // compare at equal budgets by default.
    auto* r = s->mutable_random_search();
    if (!r->has_population_size()) r->set_population_size(s->controller_ga().population_size());
    if (!r->has_weight_bound()) r->set_weight_bound(s->controller_ga().weight_bound());
  };
  row.population_field = "random_search.population_size";
  row.population = [](const v1::ExperimentSpec& s) -> std::uint64_t { return s.random_search().population_size(); };
  row.set_population = [](std::uint32_t n, v1::ExperimentSpec* s) { s->mutable_random_search()->set_population_size(n); };
  row.read = [](const v1::ExperimentSpec& s, CoevolutionOptions* o) {
    RandomSearchOptions options;
    options.population_size = static_cast<int>(s.random_search().population_size());
    options.hidden_size = static_cast<int>(s.hidden_size());
    options.weight_bound = s.random_search().weight_bound();
    SetRowOptions(kKind, options, o);
  };
  return row;
}

}  // namespace coevo::opt
