// Experiment specs: defaults (the paper's values), validation, and the translation into the
// co-evolution's options. Shared by `coevo run`, the paper and compare commands, and the service.
#pragma once

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "model/robot.h"
#include "optimizers/coevolution.h"

namespace coevo::api {

// Limits that protect a server (and a laptop) from a spec that would never finish.
// Each bounds the work or the memory one field can ask for (docs/SERVICE.md, "Limits").
struct SpecLimits {
  int max_population = 10000;       // configuration_ga/controller_ga.population_size, nlopt.generation_size
  int max_generations = 100000;
  int max_hidden_size = 256;
  int max_control_steps = 100000;
  int max_modules = 64;
  int max_nlopt_population = 10000;  // nlopt.nlopt_population (0, NLopt's own, is allowed)
  int max_nlopt_instances = 64;      // nlopt.instances: a thread and an NLopt run each
  std::uint64_t max_evaluations = 1000000000;  // the evaluation budget `evaluations`
  // The estimated memory of one experiment (api/experiments/experiment_cost.h), all fields together.
  int max_experiment_mb = 512;
  // Sizes: the spec as a message (its unknown fields too), its name, and the names it gives
  // (robot, nlopt.algorithm, nlopt.local_algorithm, configuration.name).
  int max_spec_bytes = 64 << 10;
  int max_name_bytes = 256;
  int max_identifier_bytes = 64;
};

inline constexpr char kDefaultRobot[] = "worm5";
inline constexpr std::uint64_t kDefaultSeed = 1;

// The base robot of a spec or a request, resolved in one place: the built-in `robot`, or
// `configuration` (not both; neither: kDefaultRobot), validated against the limits.
// INVALID_ARGUMENT names the field after `prefix` ("spec.robot: ...", "configuration.connections[0]...").
absl::StatusOr<model::Robot> ResolveRobot(const std::string& robot, const v1::Configuration* configuration,
                                          const SpecLimits& limits, const std::string& prefix);

// Returns `spec` with every unset field set to its default, physics included.
v1::ExperimentSpec ResolveSpec(const v1::ExperimentSpec& spec);

struct PreparedExperiment {
  v1::ExperimentSpec spec;  // resolved
  model::Robot robot;       // the base configuration
  opt::CoevolutionOptions options;
};

// Resolves and validates `spec`; INVALID_ARGUMENT names the field ("spec.controller_ga.
// mutation_rate: ..."), RESOURCE_EXHAUSTED a limit.
absl::StatusOr<PreparedExperiment> PrepareExperiment(const v1::ExperimentSpec& spec,
                                                     const SpecLimits& limits = {});

std::string ModeName(v1::ExperimentMode mode);  // "controllers", "coevolution", "joint"

}  // namespace coevo::api
