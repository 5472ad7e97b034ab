#include "optimizers/controller_optimizers.h"

#include <limits>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"

namespace coevo::opt {
namespace {

// A row for an optimizer class `Impl` whose options `Options` are the field `field` of
// CoevolutionOptions: its validate and create. The spec side is the row's own (below).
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
  ControllerOptimizerInfo row;
  row.kind = kind;
  row.name = name;
  row.description = description;
  row.validate = [own](const CoevolutionOptions& o) { return own(o).Validate(); };
  row.create = [own](const CoevolutionOptions& o) -> absl::StatusOr<std::unique_ptr<Optimizer>> {
    auto made = Impl::Create(own(o));
    if (!made.ok()) return made.status();
    return std::unique_ptr<Optimizer>(*std::move(made));
  };
  return row;
}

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

// An external population (ExternalOptimizer): a client proposes the weights. ExternalControllersSpec
// (spec.external_controllers) and CoevolutionOptions::external_controllers.
ControllerOptimizerInfo ExternalRow() {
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

}  // namespace

Budget CoordinatedBudget() {
  Budget budget;
  budget.max_generations = std::numeric_limits<int>::max();
  budget.max_evaluations = 0;
  return budget;
}

const std::vector<ControllerOptimizerInfo>& ControllerOptimizers() {
  static const auto* table = new std::vector<ControllerOptimizerInfo>{
      ControllerGaRow(),
      NloptRow(),
      ExternalRow(),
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
