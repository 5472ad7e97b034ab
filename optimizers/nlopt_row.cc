// The NLopt baselines' row: `controller_optimizer: CONTROLLER_OPTIMIZER_NLOPT`.
// A row of ControllerOptimizers() (controller_optimizers.h), made a row by its line in
// optimizers/CMakeLists.txt.
#include "absl/strings/str_cat.h"
#include "optimizers/controller_optimizer_row.h"
#include "optimizers/nlopt_optimizer.h"

namespace coevo::opt {

// Any derivative-free NLopt algorithm: NloptSpec (spec.nlopt) and NloptOptions.
ControllerOptimizerInfo NloptRow() {
  ControllerOptimizerInfo row = Row<NloptOptimizer>(v1::CONTROLLER_OPTIMIZER_NLOPT, "nlopt",
                                                    "a derivative-free NLopt algorithm (nlopt.algorithm), in generations",
                                                    &CoevolutionOptions::nlopt);
  row.resolve = [](v1::ExperimentSpec* s) {
    const NloptOptions d;
    auto* n = s->mutable_nlopt();
    if (!n->has_algorithm()) n->set_algorithm(d.algorithm);
    if (!n->has_local_algorithm()) n->set_local_algorithm(d.local_algorithm);
    if (!n->has_instances()) n->set_instances(d.instances);
    // A generation and a box that follow the controller GA's (the row before, resolved), so that
    // the two compare at equal budgets by default.
    if (!n->has_generation_size()) n->set_generation_size(s->controller_ga().population_size());
    if (!n->has_nlopt_population()) n->set_nlopt_population(d.nlopt_population);
    if (!n->has_xtol_rel()) n->set_xtol_rel(d.xtol_rel);
    if (!n->has_ftol_rel()) n->set_ftol_rel(d.ftol_rel);
    if (!n->has_restart()) n->set_restart(d.restart);
    if (!n->has_weight_bound()) n->set_weight_bound(s->controller_ga().weight_bound());
  };
  row.population_field = "nlopt.generation_size";
  row.population = [](const v1::ExperimentSpec& s) -> std::uint64_t { return s.nlopt().generation_size(); };
  row.set_population = [](std::uint32_t n, v1::ExperimentSpec* s) { s->mutable_nlopt()->set_generation_size(n); };
  row.read = [](const v1::ExperimentSpec& s, CoevolutionOptions* o) {
    const auto& n = s.nlopt();
    NloptOptions& c = o->nlopt;
    c.algorithm = n.algorithm();
    c.local_algorithm = n.local_algorithm();
    c.hidden_size = static_cast<int>(s.hidden_size());
    c.weight_bound = n.weight_bound();
    c.instances = static_cast<int>(n.instances());
    c.generation_size = static_cast<int>(n.generation_size());
    c.nlopt_population = static_cast<int>(n.nlopt_population());
    c.xtol_rel = n.xtol_rel();
    c.ftol_rel = n.ftol_rel();
    c.restart = n.restart();
  };
  row.label = [](const v1::ExperimentSpec& s) { return s.nlopt().algorithm(); };
  row.choose_algorithm = [](const std::string& algorithm, v1::ExperimentSpec* s) {
    s->set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
    s->mutable_nlopt()->set_algorithm(algorithm);
  };
  return row;
}

}  // namespace coevo::opt
