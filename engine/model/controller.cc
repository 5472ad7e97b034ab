#include "model/controller.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "model/geometry.h"

namespace coevo::model {

int ControllerGenomeLength(int hidden_size) {
  return hidden_size * kControllerInputs + hidden_size + kControllerOutputs * hidden_size +
         kControllerOutputs;
}

absl::StatusOr<Controller> Controller::Create(const v1::ControllerGenome& genome) {
  const int hidden = genome.hidden_size() == 0 ? kDefaultHiddenSize
                                               : static_cast<int>(std::min<uint32_t>(genome.hidden_size(), kMaxHiddenSize + 1));
  if (hidden > kMaxHiddenSize) {
    return absl::InvalidArgumentError(absl::StrCat("controller.hidden_size: ", genome.hidden_size(),
                                                   " is more than the limit of ", kMaxHiddenSize));
  }
  const int expected = ControllerGenomeLength(hidden);
  if (genome.weights_size() != expected) {
    return absl::InvalidArgumentError(absl::StrCat("controller.weights: expected ", expected,
                                                   " weights for hidden size ", hidden, ", got ",
                                                   genome.weights_size()));
  }
  for (int i = 0; i < genome.weights_size(); ++i) {
    if (!std::isfinite(genome.weights(i))) {
      return absl::InvalidArgumentError(
          absl::StrCat("controller.weights[", i, "]: ", genome.weights(i), " is not finite"));
    }
  }
  return Controller(hidden, std::vector<double>(genome.weights().begin(), genome.weights().end()));
}

void Controller::Forward(const double* x, double* y) const {
  const int h = hidden_size_;
  const double* w1 = weights_.data();
  const double* b1 = w1 + h * kControllerInputs;
  const double* w2 = b1 + h;
  const double* b2 = w2 + kControllerOutputs * h;
  double hidden[kMaxHiddenSize];
  for (int i = 0; i < h; ++i) {
    double s = b1[i];
    for (int j = 0; j < kControllerInputs; ++j) s += w1[i * kControllerInputs + j] * x[j];
    hidden[i] = std::tanh(s);
  }
  for (int o = 0; o < kControllerOutputs; ++o) {
    double s = b2[o];
    for (int i = 0; i < h; ++i) s += w2[o * h + i] * hidden[i];
    y[o] = std::tanh(s);
  }
}

ControllerDecision Controller::Decide(int connected_faces, double previous_angle_deg, int module_id,
                                      int module_count) const {
  const double x[kControllerInputs] = {connected_faces / 6.0, previous_angle_deg / kJointLimitDeg,
                                       module_id / static_cast<double>(std::max(1, module_count - 1))};
  double y[kControllerOutputs];
  Forward(x, y);
  ControllerDecision d;
  d.target_deg = kJointLimitDeg * y[0];
  d.connector = std::min(kConnectorCount - 1,
                         static_cast<int>(std::floor((y[1] + 1.0) / 2.0 * kConnectorCount)));
  return d;
}

}  // namespace coevo::model
