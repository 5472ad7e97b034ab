// An external controller population's row: `controller_optimizer: CONTROLLER_OPTIMIZER_EXTERNAL`.
// A row of ControllerOptimizers() (controller_optimizers.h), made a row by its line in
// optimizers/CMakeLists.txt.
#include "absl/strings/str_cat.h"
#include "optimizers/controller_optimizer_row.h"
#include "optimizers/external_optimizer.h"

namespace coevo::opt {

// An external population (ExternalOptimizer): a client proposes the weights. ExternalControllersSpec
// (spec.external_controllers) and CoevolutionOptions::external_controllers.
ControllerOptimizerInfo ExternalControllersRow() {
  ControllerOptimizerInfo row = Row<ExternalOptimizer>(
      v1::CONTROLLER_OPTIMIZER_EXTERNAL, "external",
      "a client proposes each generation's weights (Propose; on a server only, not coevo run)",
      &CoevolutionOptions::external_controllers);
  row.resolve = [](v1::ExperimentSpec* s) {
    // A generation and a box that follow the controller GA's (resolved before), like NLopt's.
    auto* e = s->mutable_external_controllers();
    if (!e->has_population_size()) e->set_population_size(s->controller_ga().population_size());
    if (!e->has_weight_bound()) e->set_weight_bound(s->controller_ga().weight_bound());
  };
  row.population_field = "external_controllers.population_size";
  row.population = [](const v1::ExperimentSpec& s) -> std::uint64_t { return s.external_controllers().population_size(); };
  row.set_population = [](std::uint32_t n, v1::ExperimentSpec* s) {
    s->mutable_external_controllers()->set_population_size(n);
  };
  row.read = [](const v1::ExperimentSpec& s, CoevolutionOptions* o) {
    ExternalOptions& c = o->external_controllers;
    c.population_size = static_cast<int>(s.external_controllers().population_size());
    c.hidden_size = static_cast<int>(s.hidden_size());
    c.weight_bound = s.external_controllers().weight_bound();
  };
  return row;
}

}  // namespace coevo::opt
