// opt::Coevolution's options: their names (mode, collaborators, credit), parsed and printed, and
// their checks. The rest of the class: coevolution.cc (and the files it names).
#include <algorithm>
#include <string>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"
#include "optimizers/coevolution_internal.h"

namespace coevo::opt {

namespace coevolution_internal {

ConfigurationGaOptions ConfigurationGaOptionsOf(const CoevolutionOptions& options) {
  ConfigurationGaOptions o = options.configuration;
  o.seed = options.seed;
  o.budget = CoordinatedBudget();
  o.population = v1::POPULATION_CONFIGURATION;
  o.draw_anew = options.configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_RANDOM;
  return o;
}
ExternalOptions ExternalConfigurationOptions(const CoevolutionOptions& options) {
  ExternalOptions o = options.external_configurations;
  o.seed = options.seed;
  o.budget = CoordinatedBudget();
  o.population = v1::POPULATION_CONFIGURATION;
  return o;
}
JointGaOptions JointGaOptionsOf(const CoevolutionOptions& options) {
  JointGaOptions o;
  o.configuration = ConfigurationGaOptionsOf(options);
  o.controllers = options.controller_ga;
  o.controllers.seed = options.seed;
  o.controllers.budget = CoordinatedBudget();
  o.controllers.population = v1::POPULATION_CONTROLLERS;
  return o;
}
ExternalOptions JointPartOptions(const CoevolutionOptions& options, v1::Population population) {
  const JointGaOptions joint = JointGaOptionsOf(options);
  ExternalOptions o;
  o.seed = options.seed;
  o.budget = CoordinatedBudget();
  o.population = population;
  o.population_size = joint.configuration.population_size;
  o.hidden_size = joint.controllers.hidden_size;
  o.weight_bound = joint.controllers.weight_bound;
  o.module_count = joint.configuration.module_count;
  // The part checks what the joint GA proposes, which no client can: generation 0 is drawn with
  // initial.min_actions..initial.max_actions actions, as the configuration GA's is, and only
  // children are cut and padded to min_length..max_length.
  o.min_length = std::min(joint.configuration.min_length, joint.configuration.initial.min_actions);
  o.max_length = std::max(joint.configuration.max_length, joint.configuration.initial.max_actions);
  return o;
}

}  // namespace coevolution_internal

namespace {

using coevolution_internal::ConfigurationGaOptionsOf;
using coevolution_internal::ExternalConfigurationOptions;
using coevolution_internal::JointGaOptionsOf;

template <typename Enum>
absl::StatusOr<Enum> ParseName(const std::string& field, const std::string& name,
                               std::initializer_list<Enum> values,
                               std::string (*to_name)(Enum)) {
  std::string known;
  for (Enum value : values) {
    if (to_name(value) == name) return value;
    absl::StrAppend(&known, known.empty() ? "" : ", ", to_name(value));
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": unknown value \"", name, "\"; expected one of ", known));
}

absl::Status ValidateConfigurationOptimizer(const CoevolutionOptions& options) {
  switch (options.configuration_optimizer) {
    case v1::CONFIGURATION_OPTIMIZER_GA:
    case v1::CONFIGURATION_OPTIMIZER_RANDOM: return ConfigurationGaOptionsOf(options).Validate();
    case v1::CONFIGURATION_OPTIMIZER_EXTERNAL: return ExternalConfigurationOptions(options).Validate();
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("configuration_optimizer: unknown value ", static_cast<int>(options.configuration_optimizer)));
  }
}

// The joint GA breeds both parts itself: the two GAs' options are its operators', and nothing that
// only a co-evolution has (another optimizer, collaborators) may be asked of it.
absl::Status ValidateJoint(const CoevolutionOptions& options) {
  if (options.configuration_optimizer != v1::CONFIGURATION_OPTIMIZER_GA) {
    return absl::InvalidArgumentError(absl::StrCat(
        "configuration_optimizer: ", v1::ConfigurationOptimizer_Name(options.configuration_optimizer),
        " is not for MODE_JOINT (one GA breeds both parts; its motion operators are configuration_ga's)"));
  }
  if (options.controller_optimizer != v1::CONTROLLER_OPTIMIZER_GA) {
    return absl::InvalidArgumentError(absl::StrCat(
        "controller_optimizer: ", v1::ControllerOptimizer_Name(options.controller_optimizer),
        " is not for MODE_JOINT (one GA breeds both parts; its weight operators are controller_ga's)"));
  }
  if (options.collaborators != CollaboratorPolicy::kRandom) {
    return absl::InvalidArgumentError(absl::StrCat(
        "collaborators: ", CollaboratorPolicyName(options.collaborators),
        " is not for MODE_JOINT (pair i is motion sequence i with controller i; leave it unset)"));
  }
  return JointGaOptionsOf(options).Validate();
}

}  // namespace

std::string ModeName(CoevolutionMode mode) {
  switch (mode) {
    case CoevolutionMode::kControllers: return "controllers";
    case CoevolutionMode::kCoevolution: return "coevolution";
    case CoevolutionMode::kJoint: return "joint";
  }
  return "?";
}
std::string CollaboratorPolicyName(CollaboratorPolicy policy) {
  switch (policy) {
    case CollaboratorPolicy::kRandom: return "random";
    case CollaboratorPolicy::kBest: return "best";
    case CollaboratorPolicy::kBestAndRandom: return "best_and_random";
  }
  return "?";
}
std::string CreditPolicyName(CreditPolicy credit) {
  return credit == CreditPolicy::kMax ? "max" : "mean";
}
absl::StatusOr<CoevolutionMode> ParseMode(const std::string& name) {
  return ParseName<CoevolutionMode>(
      "mode", name, {CoevolutionMode::kControllers, CoevolutionMode::kCoevolution, CoevolutionMode::kJoint},
      &ModeName);
}
absl::StatusOr<CollaboratorPolicy> ParseCollaboratorPolicy(const std::string& name) {
  return ParseName<CollaboratorPolicy>(
      "collaborators", name,
      {CollaboratorPolicy::kRandom, CollaboratorPolicy::kBest, CollaboratorPolicy::kBestAndRandom},
      &CollaboratorPolicyName);
}
absl::StatusOr<CreditPolicy> ParseCreditPolicy(const std::string& name) {
  return ParseName<CreditPolicy>("credit", name, {CreditPolicy::kMax, CreditPolicy::kMean},
                                 &CreditPolicyName);
}

absl::Status CoevolutionOptions::Validate() const {
  if (!seed.has_value()) return absl::InvalidArgumentError("seed: required");
  if (absl::Status status = budget.Validate(); !status.ok()) return status;
  if (mode == CoevolutionMode::kJoint) return ValidateJoint(*this);
  if (mode == CoevolutionMode::kCoevolution) {
    if (absl::Status status = ValidateConfigurationOptimizer(*this); !status.ok()) return status;
  } else if (configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_EXTERNAL ||
             configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_RANDOM) {
    return absl::InvalidArgumentError(absl::StrCat(
        "configuration_optimizer: ", v1::ConfigurationOptimizer_Name(configuration_optimizer),
        " needs MODE_COEVOLUTION (a controllers-mode experiment has no configuration population)"));
  }
  auto controllers = FindControllerOptimizer(controller_optimizer);
  if (!controllers.ok()) return controllers.status();
  return (*controllers)->validate(*this);
}

}  // namespace coevo::opt
