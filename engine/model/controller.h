// The paper's homogeneous distributed controller: every module runs the same fully connected
// feed-forward network (3 inputs, one tanh hidden layer, 2 tanh outputs) with the same weights.
//
// Inputs (scaled into about [-1, 1]; docs/CONTROLLER.md):
//   x0 = connected faces / 6            (1..6 faces -> 0.17..1)
//   x1 = previous actuator angle / 120  (the last target this module commanded, degrees)
//   x2 = module id / max(1, n - 1)      (0..1 across the robot)
// Outputs:
//   target angle  = 120 deg * y0
//   connector     = min(6, floor((y1 + 1) / 2 * 7))   (0 internal, 1..6 faces)
//
// Genome layout (hidden size H; length 6H + 2, 32 for the paper's H = 5), row-major:
//   [ W1 (H x 3) | b1 (H) | W2 (2 x H) | b2 (2) ]
//   h = tanh(W1 x + b1),  y = tanh(W2 h + b2)
#pragma once

#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/robot.pb.h"

namespace coevo::model {

inline constexpr int kDefaultHiddenSize = 5;
inline constexpr int kMaxHiddenSize = 256;
// The largest box [-w, w] an optimizer may draw weights in: beyond it a tanh unit saturates at
// any input, and near the double's range the draw's width (2w) overflows to infinity.
inline constexpr double kMaxWeightBound = 1e6;
inline constexpr int kControllerInputs = 3;
inline constexpr int kControllerOutputs = 2;

int ControllerGenomeLength(int hidden_size);

struct ControllerDecision {
  int connector = 0;
  double target_deg = 0;
};

class Controller {
 public:
  // Refuses a hidden size outside 1..256, a genome of the wrong length or a non-finite weight.
  static absl::StatusOr<Controller> Create(const v1::ControllerGenome& genome);

  int hidden_size() const { return hidden_size_; }
  ControllerDecision Decide(int connected_faces, double previous_angle_deg, int module_id,
                            int module_count) const;
  // The raw outputs y for inputs x (already scaled), for tests and plots.
  void Forward(const double* x, double* y) const;

 private:
  Controller(int hidden_size, std::vector<double> weights)
      : hidden_size_(hidden_size), weights_(std::move(weights)) {}
  int hidden_size_;
  std::vector<double> weights_;
};

}  // namespace coevo::model
