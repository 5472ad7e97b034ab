// The spec limits of the spec and service targets: the defaults' shape, so that every check of
// api::PrepareExperiment still applies, but small enough that one input runs in milliseconds.
#pragma once

#include "api/experiments/experiment_spec.h"

namespace coevo::fuzz {

inline api::SpecLimits FuzzLimits() {
  api::SpecLimits limits;
  limits.max_population = 16;
  limits.max_generations = 50;
  limits.max_hidden_size = 8;
  limits.max_control_steps = 50;
  limits.max_modules = 20;
  limits.max_nlopt_population = 16;
  limits.max_nlopt_instances = 2;
  limits.max_evaluations = 2000;
  limits.max_experiment_mb = 8;
  return limits;
}

}  // namespace coevo::fuzz
