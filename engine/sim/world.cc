#include "sim/world.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "model/geometry.h"

namespace coevo::sim {

double ServoVelocityRad(double error_rad, const v1::SimulationParams& params) {
  const double max_speed = model::DegToRad(params.servo_max_speed_deg_s());
  return std::clamp(params.servo_gain_per_s() * error_rad, -max_speed, max_speed);
}

double World::ConnectionTargetDeg(int connection) const {
  const model::Connection& c = robot_.connections[connection];
  return targets_[c.module_a][c.face_a] + targets_[c.module_b][c.face_b];
}

absl::Status CheckParam(bool ok, absl::string_view field, double value, absl::string_view reason) {
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("params.", field, ": ", value, " ", reason));
}

std::string NonFiniteBody(int body, const std::vector<double>& values) {
  for (double x : values) {
    if (!std::isfinite(x)) return absl::StrCat("non-finite state of body ", body, " (module ", body / 2, ")");
  }
  return "";
}

}  // namespace coevo::sim
