// One evaluation in physics: build a fresh world, settle with the servos holding the pose, run
// N control steps, measure. A failed run (non-finite state, joints pulled apart) is a result
// with a flag and a reason, never a NaN.
#pragma once

#include <atomic>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/controller.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

// What a module's controller sees at one control step.
struct ModuleInput {
  int step = 0;
  int module_id = 0;
  int module_count = 1;
  int connected_faces = 0;
  double previous_target_deg = 0;  // the target this module commanded last (initially joint 0)
};

// Chooses one connector and its target per module per control step.
class ControlPolicy {
 public:
  virtual ~ControlPolicy() = default;
  virtual model::ControllerDecision Decide(const ModuleInput& input) = 0;
};

// The paper's homogeneous network, the same weights in every module.
class NeuralPolicy : public ControlPolicy {
 public:
  explicit NeuralPolicy(const model::Controller& controller) : controller_(controller) {}
  model::ControllerDecision Decide(const ModuleInput& in) override {
    return controller_.Decide(in.connected_faces, in.previous_target_deg, in.module_id,
                              in.module_count);
  }

 private:
  const model::Controller& controller_;
};

// `params` must be resolved and valid. Fills distance_cm, peak_contact_impulse, simulated_s,
// failed, failure_reason, module_count and params of the evaluation; if `trajectory` is not
// null, also a frame per control step (frame 0 is the settled start). `build` changes how the
// world computes, never its results. If `stop` is given and becomes true, the rollout ends after
// the physics step in progress, failed with reason "stopped" (a result its caller discards).
v1::Evaluation Rollout(const model::Robot& robot, const model::Pose& pose, ControlPolicy& policy,
                       const v1::SimulationParams& params, v1::Trajectory* trajectory = nullptr,
                       const BuildOptions& build = {}, const std::atomic<bool>* stop = nullptr);

}  // namespace coevo::sim
