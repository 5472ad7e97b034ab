#include "model/random.h"

#include <cmath>

#include "model/controller.h"
#include "model/geometry.h"

namespace coevo::model {

std::uint64_t DeriveSeed(std::initializer_list<std::uint64_t> parts) {
  std::uint64_t h = 0x9E3779B97F4A7C15ull;
  for (std::uint64_t p : parts) {
    std::uint64_t z = h ^ (p + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2));
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    h = z ^ (z >> 31);
  }
  return h;
}

double Rng::Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Rng::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }

int Rng::UniformInt(int lo, int hi) {
  const std::uint64_t span = static_cast<std::uint64_t>(hi - lo) + 1;
  return lo + static_cast<int>(engine_() % span);  // span is tiny: the bias is negligible
}

double Rng::Normal() {
  constexpr double kTwoPi = 6.283185307179586;
  const double u1 = 1.0 - Uniform01();  // (0, 1]
  const double u2 = Uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

v1::Action RandomAction(Rng& rng, int module_count, const RandomMotionOptions& options) {
  v1::Action a;
  const double total = options.rotate_weight + options.connect_weight + options.disconnect_weight;
  const double pick = rng.Uniform(0, total);
  a.set_code(pick < options.rotate_weight ? v1::Action::ROTATE
             : pick < options.rotate_weight + options.connect_weight ? v1::Action::CONNECT
                                                                    : v1::Action::DISCONNECT);
  a.set_module(rng.UniformInt(0, module_count - 1));
  a.set_connector(rng.UniformInt(0, kConnectorCount - 1));
  // Angles are whole degrees, so that genomes print and compare exactly.
  a.set_angle_deg(a.code() == v1::Action::ROTATE
                      ? static_cast<double>(rng.UniformInt(-static_cast<int>(kJointLimitDeg),
                                                           static_cast<int>(kJointLimitDeg)))
                      : 0.0);
  return a;
}

v1::MotionSequence RandomMotionSequence(Rng& rng, int module_count, const RandomMotionOptions& options) {
  v1::MotionSequence s;
  const int length = rng.UniformInt(options.min_actions, options.max_actions);
  for (int i = 0; i < length; ++i) *s.add_actions() = RandomAction(rng, module_count, options);
  return s;
}

v1::ControllerGenome RandomController(Rng& rng, int hidden_size, double scale) {
  v1::ControllerGenome g;
  g.set_hidden_size(hidden_size);
  const int length = ControllerGenomeLength(hidden_size);
  for (int i = 0; i < length; ++i) g.add_weights(rng.Uniform(-scale, scale));
  return g;
}

}  // namespace coevo::model
