#include "api/experiments/experiment_spec.h"

#include <cmath>
#include <vector>

#include <google/protobuf/message.h>

#include "absl/strings/str_cat.h"
#include "api/experiments/experiment_cost.h"
#include "io/finite.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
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
  switch (mode) {
    case v1::MODE_CONTROLLERS: return "controllers";
    case v1::MODE_JOINT: return "joint";
    default: return "coevolution";
  }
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
  if (!s.has_hidden_size()) s.set_hidden_size(model::kDefaultHiddenSize);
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
  if (s.configuration_optimizer() == v1::CONFIGURATION_OPTIMIZER_UNSPECIFIED) {
    s.set_configuration_optimizer(run.configuration_optimizer);
  }
  // An external configuration population follows the GA's generation and lengths by default.
  auto* x = s.mutable_external_configurations();
  if (!x->has_population_size()) x->set_population_size(c->population_size());
  if (!x->has_min_length()) x->set_min_length(c->min_length());
  if (!x->has_max_length()) x->set_max_length(c->max_length());

  // Every controller optimizer's spec message, whichever the spec selects (its table row).
  for (const auto& row : opt::ControllerOptimizers()) row.resolve(&s);

  *s.mutable_physics() = sim::ResolveParams(s.physics());
  return s;
}

namespace {

// Sizes first, before anything is copied or echoed in a message.
absl::Status CheckSizes(const v1::ExperimentSpec& raw, const SpecLimits& limits) {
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

  return absl::OkStatus();
}

// A value no version of the schema names is refused, not run as some default (a client built
// from a newer schema, or a typo in a numeric JSON field); then each controller optimizer's own
// checks.
absl::Status CheckKnownValues(const v1::ExperimentSpec& s) {
  const auto unknown = [](const char* field, int value) {
    return absl::InvalidArgumentError(absl::StrCat("spec.", field, ": unknown value ", value));
  };
  if (!v1::ExperimentMode_IsValid(s.mode())) return unknown("mode", s.mode());
  if (!v1::Collaborators_IsValid(s.collaborators())) return unknown("collaborators", s.collaborators());
  if (!v1::Credit_IsValid(s.credit())) return unknown("credit", s.credit());
  if (!v1::ConfigurationOptimizer_IsValid(s.configuration_optimizer())) {
    return unknown("configuration_optimizer", s.configuration_optimizer());
  }
  for (const auto& row : opt::ControllerOptimizers()) {
    if (!row.check) continue;
    if (auto st = row.check(s); !st.ok()) return Prefixed(st, "spec.");
  }
  return absl::OkStatus();
}

// Every field within the server's limits, and the experiment as a whole small enough to hold.
absl::Status CheckLimits(const v1::ExperimentSpec& s, const SpecLimits& limits) {
  std::vector<absl::Status> checks = {
      Limit(s.configuration_ga().population_size() <= static_cast<uint32_t>(limits.max_population),
            "configuration_ga.population_size", s.configuration_ga().population_size(), limits.max_population),
      Limit(s.external_configurations().population_size() <= static_cast<uint32_t>(limits.max_population),
            "external_configurations.population_size", s.external_configurations().population_size(),
            limits.max_population),
  };
  for (const auto& row : opt::ControllerOptimizers()) {
    const std::uint64_t population = row.population(s);
    checks.push_back(Limit(population <= static_cast<std::uint64_t>(limits.max_population),
                           row.population_field.c_str(), population, limits.max_population));
  }
  checks.insert(checks.end(), {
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
      Limit(s.external_configurations().min_length() <= kMaxSequenceLength, "external_configurations.min_length",
            s.external_configurations().min_length(), kMaxSequenceLength),
      Limit(s.external_configurations().max_length() <= kMaxSequenceLength, "external_configurations.max_length",
            s.external_configurations().max_length(), kMaxSequenceLength),
      Limit(s.configuration_ga().initial_max_actions() <= kMaxSequenceLength,
            "configuration_ga.initial_max_actions", s.configuration_ga().initial_max_actions(), kMaxSequenceLength),
      Limit(s.nlopt().instances() <= static_cast<uint32_t>(limits.max_nlopt_instances), "nlopt.instances",
            s.nlopt().instances(), limits.max_nlopt_instances),
      Limit(s.nlopt().nlopt_population() <= static_cast<uint32_t>(limits.max_nlopt_population),
            "nlopt.nlopt_population", s.nlopt().nlopt_population(), limits.max_nlopt_population),
      Limit(s.evaluations() <= limits.max_evaluations, "evaluations", s.evaluations(), limits.max_evaluations),
  });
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

  return absl::OkStatus();
}

// The co-evolution's options from the resolved spec `s` on `robot`.
opt::CoevolutionOptions CoevolutionOptionsOf(const v1::ExperimentSpec& s, const model::Robot& robot) {
  opt::CoevolutionOptions o;
  o.mode = s.mode() == v1::MODE_CONTROLLERS ? opt::CoevolutionMode::kControllers
           : s.mode() == v1::MODE_JOINT     ? opt::CoevolutionMode::kJoint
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
  o.configuration.module_count = robot.module_count();
  o.configuration_optimizer = s.configuration_optimizer();
  const auto& x = s.external_configurations();
  o.external_configurations.population_size = static_cast<int>(x.population_size());
  o.external_configurations.min_length = static_cast<int>(x.min_length());
  o.external_configurations.max_length = static_cast<int>(x.max_length());
  o.external_configurations.module_count = robot.module_count();

  o.controller_optimizer = s.controller_optimizer();
  for (const auto& row : opt::ControllerOptimizers()) row.read(s, &o);

  return o;
}

}  // namespace

absl::StatusOr<PreparedExperiment> PrepareExperiment(const v1::ExperimentSpec& raw,
                                                     const SpecLimits& limits) {
  if (auto st = CheckSizes(raw, limits); !st.ok()) return st;
  // A section that the spec's optimizer does not read is stored with the spec all the same, so it
  // is checked too: nothing stored is ever NaN or infinite.
  if (auto st = io::CheckFinite(raw, "spec"); !st.ok()) return st;
  PreparedExperiment out;
  out.spec = ResolveSpec(raw);
  const v1::ExperimentSpec& s = out.spec;
  if (auto st = CheckKnownValues(s); !st.ok()) return st;
  auto robot = ResolveRobot(s.robot(), s.has_configuration() ? &s.configuration() : nullptr, limits, "spec.");
  if (!robot.ok()) return robot.status();
  out.robot = *std::move(robot);
  if (auto st = sim::ValidateParams(s.physics()); !st.ok()) return Prefixed(st, "spec.physics: ");
  // Every run ends by re-simulating its best pair at the check physics: refused now, not after
  // the whole run, if that would exceed the limits (twice the steps of the spec's own physics).
  if (auto st = sim::ValidateParams(sim::CheckParams(s.physics())); !st.ok()) {
    return Prefixed(st, "spec.physics: at the check physics (half the timestep, 3x the iterations): ");
  }
  if (auto st = CheckLimits(s, limits); !st.ok()) return st;
  out.options = CoevolutionOptionsOf(s, out.robot);
  // The optimizers name their fields as the spec does (configuration_ga.mutation_rate, ...).
  if (auto st = out.options.Validate(); !st.ok()) return Prefixed(st, "spec.");
  return out;
}

}  // namespace coevo::api
