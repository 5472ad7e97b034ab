#include "api/experiment_spec.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "api/experiment_cost.h"
#include "model/builtin_robots.h"
#include "sim/params.h"

namespace coevo::api {
namespace {

constexpr std::uint32_t kMaxSequenceLength = 256;  // the configuration GA's own bound

absl::Status Prefixed(const absl::Status& s, const std::string& prefix) {
  return absl::Status(s.code(), absl::StrCat(prefix, s.message()));
}

absl::Status Limit(bool ok, const char* field, std::uint64_t value, std::uint64_t limit) {
  if (ok) return absl::OkStatus();
  return absl::ResourceExhaustedError(
      absl::StrCat("spec.", field, ": ", value, " is more than the limit of ", limit));
}

// A field's size in bytes against its limit (`field` in full: "spec.name"); the value itself is
// not echoed.
absl::Status SizeLimit(const char* field, std::size_t bytes, int limit) {
  if (bytes <= static_cast<std::size_t>(limit)) return absl::OkStatus();
  return absl::ResourceExhaustedError(
      absl::StrCat(field, ": ", bytes, " bytes is more than the limit of ", limit, " bytes"));
}

}  // namespace

std::string ModeName(v1::ExperimentMode mode) {
  return mode == v1::MODE_CONTROLLERS ? "controllers" : "coevolution";
}

absl::StatusOr<model::Robot> ResolveRobot(const std::string& robot, const v1::Configuration* configuration,
                                          const SpecLimits& limits, const std::string& prefix) {
  if (!robot.empty() && configuration != nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "robot: give a built-in robot or a configuration, not both"));
  }
  if (configuration != nullptr) {
    model::ValidationOptions validation;
    validation.max_modules = limits.max_modules;
    auto resolved = model::RobotFromProto(*configuration, validation);
    if (!resolved.ok()) return absl::InvalidArgumentError(absl::StrCat(prefix, "configuration.", resolved.status().message()));
    return resolved;
  }
  auto resolved = model::BuiltinRobot(robot.empty() ? kDefaultRobot : robot);
  if (!resolved.ok()) return absl::InvalidArgumentError(absl::StrCat(prefix, resolved.status().message()));
  return resolved;
}

v1::ExperimentSpec ResolveSpec(const v1::ExperimentSpec& in) {
  v1::ExperimentSpec s = in;
  if (s.robot().empty() && !s.has_configuration()) s.set_robot(kDefaultRobot);
  if (s.mode() == v1::MODE_UNSPECIFIED) s.set_mode(v1::MODE_COEVOLUTION);
  if (s.collaborators() == v1::COLLABORATORS_UNSPECIFIED) s.set_collaborators(v1::COLLABORATORS_RANDOM);
  if (s.credit() == v1::CREDIT_UNSPECIFIED) s.set_credit(v1::CREDIT_MAX);
  if (s.controller_optimizer() == v1::CONTROLLER_OPTIMIZER_UNSPECIFIED) {
    s.set_controller_optimizer(opt::CoevolutionOptions().controller_optimizer);
  }
  // Every default is the optimizers' own (their option structs); the spec only echoes them.
  const opt::CoevolutionOptions run;
  const opt::ConfigurationGaOptions& cd = run.configuration;
  const opt::ControllerGaOptions& gd = run.controller_ga;
  const opt::NloptOptions& nd = run.nlopt;
  if (!s.has_hidden_size()) s.set_hidden_size(gd.hidden_size);
  if (!s.has_generations()) s.set_generations(run.budget.max_generations);
  if (!s.has_evaluations()) s.set_evaluations(run.budget.max_evaluations);
  if (!s.has_seed()) s.set_seed(kDefaultSeed);

  auto* c = s.mutable_configuration_ga();
  if (!c->has_population_size()) c->set_population_size(cd.population_size);
  if (!c->has_mutation_rate()) c->set_mutation_rate(cd.mutation_rate);
  if (!c->has_elite_fraction()) c->set_elite_fraction(cd.elite_fraction);
  if (!c->has_tournament_size()) c->set_tournament_size(cd.tournament_size);
  if (!c->has_crossover_rate()) c->set_crossover_rate(cd.crossover_rate);
  if (!c->has_min_length()) c->set_min_length(cd.min_length);
  if (!c->has_max_length()) c->set_max_length(cd.max_length);
  if (!c->has_initial_max_actions()) c->set_initial_max_actions(cd.initial.max_actions);

  auto* g = s.mutable_controller_ga();
  if (!g->has_population_size()) g->set_population_size(gd.population_size);
  if (!g->has_mutation_rate()) g->set_mutation_rate(gd.mutation_rate);
  if (!g->has_weight_bound()) g->set_weight_bound(gd.weight_bound);
  if (g->centre() == v1::ControllerGaSpec::CENTRE_UNSPECIFIED) {
    g->set_centre(gd.centre == opt::SamplingCentre::kMean ? v1::ControllerGaSpec::CENTRE_MEAN
                                                          : v1::ControllerGaSpec::CENTRE_BEST);
  }
  if (!g->has_min_stddev()) g->set_min_stddev(gd.min_stddev);
  if (!g->has_elite_count()) g->set_elite_count(gd.elite_count);

  // NLopt's generation and box follow the controller GA's, so that the two compare at equal
  // budgets by default.
  auto* n = s.mutable_nlopt();
  if (!n->has_algorithm()) n->set_algorithm(nd.algorithm);
  if (!n->has_local_algorithm()) n->set_local_algorithm(nd.local_algorithm);
  if (!n->has_instances()) n->set_instances(nd.instances);
  if (!n->has_generation_size()) n->set_generation_size(g->population_size());
  if (!n->has_nlopt_population()) n->set_nlopt_population(nd.nlopt_population);
  if (!n->has_xtol_rel()) n->set_xtol_rel(nd.xtol_rel);
  if (!n->has_ftol_rel()) n->set_ftol_rel(nd.ftol_rel);
  if (!n->has_restart()) n->set_restart(nd.restart);
  if (!n->has_weight_bound()) n->set_weight_bound(g->weight_bound());

  *s.mutable_physics() = sim::ResolveParams(s.physics());
  return s;
}

absl::StatusOr<PreparedExperiment> PrepareExperiment(const v1::ExperimentSpec& raw,
                                                     const SpecLimits& limits) {
  // Sizes first, before anything is copied or echoed in a message.
  const auto sizes = {
      SizeLimit("spec", raw.ByteSizeLong(), limits.max_spec_bytes),
      SizeLimit("spec.name", raw.name().size(), limits.max_name_bytes),
      SizeLimit("spec.robot", raw.robot().size(), limits.max_identifier_bytes),
      SizeLimit("spec.configuration.name", raw.configuration().name().size(), limits.max_name_bytes),
      SizeLimit("spec.nlopt.algorithm", raw.nlopt().algorithm().size(), limits.max_identifier_bytes),
      SizeLimit("spec.nlopt.local_algorithm", raw.nlopt().local_algorithm().size(), limits.max_identifier_bytes),
  };
  for (const auto& st : sizes) {
    if (!st.ok()) return st;
  }

  PreparedExperiment out;
  out.spec = ResolveSpec(raw);
  const v1::ExperimentSpec& s = out.spec;

  // A value no version of the schema names is refused, not run as some default (a client built
  // from a newer schema, or a typo in a numeric JSON field).
  const auto unknown = [](const char* field, int value) {
    return absl::InvalidArgumentError(absl::StrCat("spec.", field, ": unknown value ", value));
  };
  if (!v1::ExperimentMode_IsValid(s.mode())) return unknown("mode", s.mode());
  if (!v1::Collaborators_IsValid(s.collaborators())) return unknown("collaborators", s.collaborators());
  if (!v1::Credit_IsValid(s.credit())) return unknown("credit", s.credit());
  if (!v1::ControllerGaSpec::Centre_IsValid(s.controller_ga().centre())) {
    return unknown("controller_ga.centre", s.controller_ga().centre());
  }
  auto robot = ResolveRobot(s.robot(), s.has_configuration() ? &s.configuration() : nullptr, limits, "spec.");
  if (!robot.ok()) return robot.status();
  out.robot = *std::move(robot);
  if (auto st = sim::ValidateParams(s.physics()); !st.ok()) return Prefixed(st, "spec.physics: ");
  // Every run ends by re-simulating its best pair at the check physics: refused now, not after
  // the whole run, if that would exceed the limits (twice the steps of the spec's own physics).
  if (auto st = sim::ValidateParams(sim::CheckParams(s.physics())); !st.ok()) {
    return Prefixed(st, "spec.physics: at the check physics (half the timestep, 3x the iterations): ");
  }

  const auto checks = {
      Limit(s.configuration_ga().population_size() <= static_cast<uint32_t>(limits.max_population),
            "configuration_ga.population_size", s.configuration_ga().population_size(), limits.max_population),
      Limit(s.controller_ga().population_size() <= static_cast<uint32_t>(limits.max_population),
            "controller_ga.population_size", s.controller_ga().population_size(), limits.max_population),
      Limit(s.nlopt().generation_size() <= static_cast<uint32_t>(limits.max_population),
            "nlopt.generation_size", s.nlopt().generation_size(), limits.max_population),
      Limit(s.generations() <= static_cast<uint32_t>(limits.max_generations), "generations", s.generations(),
            limits.max_generations),
      Limit(s.hidden_size() <= static_cast<uint32_t>(limits.max_hidden_size), "hidden_size", s.hidden_size(),
            limits.max_hidden_size),
      Limit(s.physics().control_steps() <= static_cast<uint32_t>(limits.max_control_steps),
            "physics.control_steps", s.physics().control_steps(), limits.max_control_steps),
      // Sizes that the optimizers bound relative to others (a tournament at most the population,
      // an elite smaller than it): bounded here first so that the value sent is the one named.
      Limit(s.configuration_ga().tournament_size() <= static_cast<uint32_t>(limits.max_population),
            "configuration_ga.tournament_size", s.configuration_ga().tournament_size(), limits.max_population),
      Limit(s.controller_ga().elite_count() <= static_cast<uint32_t>(limits.max_population),
            "controller_ga.elite_count", s.controller_ga().elite_count(), limits.max_population),
      Limit(s.configuration_ga().min_length() <= kMaxSequenceLength, "configuration_ga.min_length",
            s.configuration_ga().min_length(), kMaxSequenceLength),
      Limit(s.configuration_ga().max_length() <= kMaxSequenceLength, "configuration_ga.max_length",
            s.configuration_ga().max_length(), kMaxSequenceLength),
      Limit(s.configuration_ga().initial_max_actions() <= kMaxSequenceLength,
            "configuration_ga.initial_max_actions", s.configuration_ga().initial_max_actions(), kMaxSequenceLength),
      Limit(s.nlopt().instances() <= static_cast<uint32_t>(limits.max_nlopt_instances), "nlopt.instances",
            s.nlopt().instances(), limits.max_nlopt_instances),
      Limit(s.nlopt().nlopt_population() <= static_cast<uint32_t>(limits.max_nlopt_population),
            "nlopt.nlopt_population", s.nlopt().nlopt_population(), limits.max_nlopt_population),
      Limit(s.evaluations() <= limits.max_evaluations, "evaluations", s.evaluations(), limits.max_evaluations),
  };
  for (const auto& st : checks) {
    if (!st.ok()) return st;
  }
  if (s.generations() == 0 && s.evaluations() == 0) {
    return absl::InvalidArgumentError("spec.generations: 0 with no evaluation budget would never stop");
  }
  if (s.hidden_size() == 0) return absl::InvalidArgumentError("spec.hidden_size: must be at least 1");
  // Every field within its limit, the experiment as a whole may still be too large to hold.
  if (const ExperimentCost cost = EstimateExperimentCost(s);
      cost.bytes > static_cast<std::uint64_t>(limits.max_experiment_mb) << 20) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "spec: an estimated ", (cost.bytes + (1 << 20) - 1) >> 20, " MiB in memory (", cost.pairs_per_generation,
        " pairs per generation of ", cost.genome_length, " weights, ", cost.evaluations, " evaluations",
        cost.nlopt_points > 0 ? absl::StrCat(", ", cost.nlopt_points, " NLopt points") : "", "; from ", cost.fields,
        ") is more than the limit of ", limits.max_experiment_mb, " MiB"));
  }

  opt::CoevolutionOptions& o = out.options;
  o.mode = s.mode() == v1::MODE_CONTROLLERS ? opt::CoevolutionMode::kControllers
                                            : opt::CoevolutionMode::kCoevolution;
  switch (s.collaborators()) {
    case v1::COLLABORATORS_BEST: o.collaborators = opt::CollaboratorPolicy::kBest; break;
    case v1::COLLABORATORS_BEST_AND_RANDOM: o.collaborators = opt::CollaboratorPolicy::kBestAndRandom; break;
    default: o.collaborators = opt::CollaboratorPolicy::kRandom; break;
  }
  o.credit = s.credit() == v1::CREDIT_MEAN ? opt::CreditPolicy::kMean : opt::CreditPolicy::kMax;
  o.budget.max_generations = static_cast<int>(s.generations());
  o.budget.max_evaluations = static_cast<std::int64_t>(s.evaluations());
  o.seed = s.seed();

  const auto& c = s.configuration_ga();
  o.configuration.population_size = static_cast<int>(c.population_size());
  o.configuration.mutation_rate = c.mutation_rate();
  o.configuration.elite_fraction = c.elite_fraction();
  o.configuration.tournament_size = static_cast<int>(c.tournament_size());
  o.configuration.crossover_rate = c.crossover_rate();
  o.configuration.min_length = static_cast<int>(c.min_length());
  o.configuration.max_length = static_cast<int>(c.max_length());
  o.configuration.initial.min_actions = 1;
  o.configuration.initial.max_actions = static_cast<int>(c.initial_max_actions());
  o.configuration.module_count = out.robot.module_count();

  o.controller_optimizer = s.controller_optimizer();
  const auto& g = s.controller_ga();
  o.controller_ga.population_size = static_cast<int>(g.population_size());
  o.controller_ga.hidden_size = static_cast<int>(s.hidden_size());
  o.controller_ga.mutation_rate = g.mutation_rate();
  o.controller_ga.weight_bound = g.weight_bound();
  o.controller_ga.centre = g.centre() == v1::ControllerGaSpec::CENTRE_MEAN ? opt::SamplingCentre::kMean
                                                                           : opt::SamplingCentre::kBest;
  o.controller_ga.min_stddev = g.min_stddev();
  o.controller_ga.elite_count = static_cast<int>(g.elite_count());

  const auto& n = s.nlopt();
  o.nlopt.algorithm = n.algorithm();
  o.nlopt.local_algorithm = n.local_algorithm();
  o.nlopt.hidden_size = static_cast<int>(s.hidden_size());
  o.nlopt.weight_bound = n.weight_bound();
  o.nlopt.instances = static_cast<int>(n.instances());
  o.nlopt.generation_size = static_cast<int>(n.generation_size());
  o.nlopt.nlopt_population = static_cast<int>(n.nlopt_population());
  o.nlopt.xtol_rel = n.xtol_rel();
  o.nlopt.ftol_rel = n.ftol_rel();
  o.nlopt.restart = n.restart();

  // The optimizers name their fields as the spec does (configuration_ga.mutation_rate, ...).
  if (auto st = o.Validate(); !st.ok()) return Prefixed(st, "spec.");
  return out;
}

}  // namespace coevo::api
