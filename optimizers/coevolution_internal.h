// What the files of opt::Coevolution share (coevolution.cc: generations, pairs and credit;
// coevolution_options.cc: its options, their names and checks; coevolution_state.cc: its
// checkpoints; coevolution_run.cc: its run against an evaluator; coevolution_external.cc: the
// proposals of external populations). Not for use outside them.
#pragma once

#include "optimizers/coevolution.h"

namespace coevo::opt::coevolution_internal {

inline constexpr int kConfiguration = 0;
inline constexpr int kControllers = 1;

inline v1::Population PopulationOf(int population) {
  return population == kConfiguration ? v1::POPULATION_CONFIGURATION
                                      : v1::POPULATION_CONTROLLERS;
}

inline int PopulationIndex(v1::Population population) {
  return population == v1::POPULATION_CONFIGURATION ? kConfiguration : kControllers;
}

// The configuration population's optimizer options, with the coordinator's seed, population and
// CoordinatedBudget(); the external one's likewise.
ConfigurationGaOptions ConfigurationGaOptionsOf(const CoevolutionOptions& options);
ExternalOptions ExternalConfigurationOptions(const CoevolutionOptions& options);
// Joint mode: the joint GA's options (the two GAs', the coordinator's seed) and the options of
// the internal external population that holds `population`'s parts of its pairs.
JointGaOptions JointGaOptionsOf(const CoevolutionOptions& options);
ExternalOptions JointPartOptions(const CoevolutionOptions& options, v1::Population population);

}  // namespace coevo::opt::coevolution_internal
