// The one spec both programs run, so that their best distances must agree.
#pragma once

#include "coevo/v1/experiment.pb.h"

inline coevo::v1::ExperimentSpec SmallWorm5Spec() {
  coevo::v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(2);
  spec.set_seed(7);
  spec.mutable_configuration_ga()->set_population_size(4);
  spec.mutable_controller_ga()->set_population_size(4);
  spec.mutable_physics()->set_control_steps(20);
  return spec;
}
