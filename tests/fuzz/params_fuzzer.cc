// Physics parameters as specs, Evaluate requests and `coevo evaluate --params` give them: a
// SimulationParams (fuzz_support.h's encoding) resolved and validated (sim::ResolveParams,
// sim::ValidateParams), and parameters that pass simulated on worm5 under them and under a
// robust sample of them, shortened to at most two control steps of four physics steps so that
// an input stays fast (the length of a run is ValidateParams' to bound, checked here too).
//
// Checks: no crash, leak or undefined behaviour; an error has a documented code and a message;
// resolving twice changes nothing; a control step has at least one physics step; an evaluation
// is finite whatever the physics, and a failed one carries its reason and no distance.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "eval/local_evaluator.h"
#include "fuzz_support.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "sim/params.h"

namespace coevo::fuzz {
namespace {

void Simulate(const model::Robot& robot, v1::SimulationParams params) {
  const int substeps = std::min(4, sim::SubstepsPerControlStep(params));
  params.set_settle_time_s(0);
  params.set_control_steps(std::min<std::uint32_t>(params.control_steps(), 2));
  params.set_control_period_s(params.timestep_s() * substeps);
  params.set_robust_samples(1);
  v1::EvaluationPair pair;
  pair.mutable_controller()->set_hidden_size(model::kDefaultHiddenSize);
  for (int i = 0; i < model::ControllerGenomeLength(model::kDefaultHiddenSize); ++i) {
    pair.mutable_controller()->add_weights(0.25 * ((i * 7) % 9 - 4));  // some of each sign
  }
  auto evaluation = eval::EvaluatePair(robot, pair, params);
  Check(evaluation.ok(), "EvaluatePair under valid physics: " + evaluation.status().ToString());
  CheckFinite(*evaluation, "evaluation");
  if (evaluation->failed()) {
    Check(!evaluation->failure_reason().empty(), "a failed evaluation without its reason");
    Check(evaluation->distance_cm() == 0, "a failed evaluation with a distance");
  }
}

}  // namespace
}  // namespace coevo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  v1::SimulationParams given;
  if (!fuzz::ParseInput(data, size, &given)) return 0;
  const v1::SimulationParams params = sim::ResolveParams(given);
  fuzz::Check(fuzz::SameMessage(sim::ResolveParams(params), params),
              "ResolveParams of resolved parameters changes them");
  const absl::Status valid = sim::ValidateParams(params);
  fuzz::CheckError(valid, "ValidateParams");
  if (!valid.ok()) return 0;
  fuzz::CheckFinite(params, "params");
  fuzz::Check(sim::SubstepsPerControlStep(params) >= 1, "a control step of no physics step");
  fuzz::CheckError(sim::ValidateParams(sim::CheckParams(params)), "ValidateParams(CheckParams)");
  static const model::Robot robot = *model::BuiltinRobot("worm5");
  fuzz::Simulate(robot, params);
  if (params.robust_samples() > 1) fuzz::Simulate(robot, sim::RobustSampleParams(params, 1));
  return 0;
}
