// The small experiment the api tests and the fuzz corpus share: worm5, 3 generations of 4, 8
// control steps, so that a whole run takes a fraction of a second.
#pragma once

#include "coevo/v1/experiment.pb.h"

namespace coevo::api {

inline v1::ExperimentSpec SmallSpec(int generations = 3, int population = 4) {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(generations);
  spec.mutable_configuration_ga()->set_population_size(population);
  spec.mutable_controller_ga()->set_population_size(population);
  spec.mutable_physics()->set_control_steps(8);
  spec.set_seed(3);
  return spec;
}

}  // namespace coevo::api
