// opt::Coevolution's options: their names (mode, collaborators, credit), parsed and printed, and
// their checks. The rest of the class: coevolution.cc (and the files it names).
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

}  // namespace coevolution_internal

namespace {

using coevolution_internal::ConfigurationGaOptionsOf;
using coevolution_internal::ExternalConfigurationOptions;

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

}  // namespace

std::string ModeName(CoevolutionMode mode) {
  return mode == CoevolutionMode::kControllers ? "controllers" : "coevolution";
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
      "mode", name, {CoevolutionMode::kControllers, CoevolutionMode::kCoevolution}, &ModeName);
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
