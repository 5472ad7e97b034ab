// The paper's controller GA's row: `controller_optimizer: CONTROLLER_OPTIMIZER_GA`.
// A row of ControllerOptimizers() (controller_optimizers.h), made a row by its line in
// optimizers/CMakeLists.txt.
#include "absl/strings/str_cat.h"
#include "optimizers/controller_optimizer_row.h"
#include "optimizers/controller_ga.h"

namespace coevo::opt {

// The paper's controller GA: ControllerGaSpec (spec.controller_ga) and ControllerGaOptions.
ControllerOptimizerInfo ControllerGaRow() {
  ControllerOptimizerInfo row = Row<ControllerGa>(v1::CONTROLLER_OPTIMIZER_GA, "ga",
                                                  "the paper's controller GA (Table II, Fig. 4)",
                                                  &CoevolutionOptions::controller_ga);
  row.resolve = [](v1::ExperimentSpec* s) {
    const ControllerGaOptions d;
    auto* g = s->mutable_controller_ga();
    if (!g->has_population_size()) g->set_population_size(d.population_size);
    if (!g->has_mutation_rate()) g->set_mutation_rate(d.mutation_rate);
    if (!g->has_weight_bound()) g->set_weight_bound(d.weight_bound);
    if (g->centre() == v1::ControllerGaSpec::CENTRE_UNSPECIFIED) {
      g->set_centre(d.centre == SamplingCentre::kMean ? v1::ControllerGaSpec::CENTRE_MEAN
                                                      : v1::ControllerGaSpec::CENTRE_BEST);
    }
    if (!g->has_min_stddev()) g->set_min_stddev(d.min_stddev);
    if (!g->has_elite_count()) g->set_elite_count(d.elite_count);
  };
  row.check = [](const v1::ExperimentSpec& s) {
    if (!v1::ControllerGaSpec::Centre_IsValid(s.controller_ga().centre())) {
      return absl::InvalidArgumentError(absl::StrCat("controller_ga.centre: unknown value ", s.controller_ga().centre()));
    }
    return absl::OkStatus();
  };
  row.population_field = "controller_ga.population_size";
  row.population = [](const v1::ExperimentSpec& s) -> std::uint64_t { return s.controller_ga().population_size(); };
  row.set_population = [](std::uint32_t n, v1::ExperimentSpec* s) { s->mutable_controller_ga()->set_population_size(n); };
  row.read = [](const v1::ExperimentSpec& s, CoevolutionOptions* o) {
    const auto& g = s.controller_ga();
    ControllerGaOptions& c = o->controller_ga;
    c.population_size = static_cast<int>(g.population_size());
    c.hidden_size = static_cast<int>(s.hidden_size());
    c.mutation_rate = g.mutation_rate();
    c.weight_bound = g.weight_bound();
    c.centre = g.centre() == v1::ControllerGaSpec::CENTRE_MEAN ? SamplingCentre::kMean : SamplingCentre::kBest;
    c.min_stddev = g.min_stddev();
    c.elite_count = static_cast<int>(g.elite_count());
  };
  return row;
}

}  // namespace coevo::opt
