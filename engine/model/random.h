// Seeded randomness with portable results: every draw comes from a generator seeded from an
// explicit tuple (docs/ARCHITECTURE.md, "Determinism, in one line per layer"); no global generator, no clock. Uniform variates
// are built from the raw 64-bit output, so that results do not depend on the standard
// library's distribution implementations.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <random>

#include "coevo/v1/robot.pb.h"

namespace coevo::model {

// Mixes a tuple of integers into one seed (SplitMix64 finalizer over each element).
std::uint64_t DeriveSeed(std::initializer_list<std::uint64_t> parts);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  std::uint64_t Next() { return engine_(); }
  double Uniform01();                       // [0, 1), 53 bits
  double Uniform(double lo, double hi);     // [lo, hi)
  int UniformInt(int lo, int hi);           // [lo, hi], inclusive
  double Normal();                          // standard normal (Box-Muller)
  bool Bernoulli(double p) { return Uniform01() < p; }

 private:
  std::mt19937_64 engine_;
};

struct RandomMotionOptions {
  int min_actions = 1;
  int max_actions = 10;
  // Relative weights of the action codes.
  double rotate_weight = 0.6;
  double connect_weight = 0.2;
  double disconnect_weight = 0.2;
};

v1::Action RandomAction(Rng& rng, int module_count, const RandomMotionOptions& options = {});
v1::MotionSequence RandomMotionSequence(Rng& rng, int module_count,
                                        const RandomMotionOptions& options = {});
// Weights uniform in [-scale, scale].
v1::ControllerGenome RandomController(Rng& rng, int hidden_size, double scale = 2.0);

}  // namespace coevo::model
