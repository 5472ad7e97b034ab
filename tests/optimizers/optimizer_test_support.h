// Shared by the optimizer tests: a FakeEvaluator (eval::Evaluator without Bullet), drivers that
// tell results in chosen orders, comparisons, and the tolerances of the statistical checks.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "absl/status/statusor.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/sim.pb.h"
#include "eval/evaluator.h"
#include "model/random.h"
#include "optimizers/optimizer.h"

namespace coevo::opt::testing {

// Tolerances of the statistical checks, in one place.
inline constexpr double kRateTolerance = 0.02;     // observed vs expected rate, absolute
inline constexpr double kMeanTolerance = 0.05;     // sample mean vs centre, in units of sigma
inline constexpr double kStddevTolerance = 0.05;   // sample sigma vs sigma, relative

// Tells `asked` with `fitness` of each (none failed) and asks for the next generation.
inline std::vector<Candidate> TellAndAsk(Optimizer& optimizer, const std::vector<Candidate>& asked,
                                         double (*fitness)(const Candidate&)) {
  std::vector<Result> results;
  for (const Candidate& c : asked) results.push_back({c.id, fitness(c), false});
  EXPECT_TRUE(optimizer.Tell(results).ok());
  return optimizer.Ask(1000);
}

// The optimum of the fake's controller landscape: every weight at kTargetWeight.
inline constexpr double kTargetWeight = 0.7;

// The fake fitness: a smooth bowl over the controller weights (80 at the target, at least 7 in
// the box [-2, 2]) plus a bonus for the motion sequence (2 per ROTATE of the internal connector
// by at least 60 degrees, at most 20), so that both populations matter.
inline double FakeDistance(const v1::EvaluationPair& pair) {
  const auto& w = pair.controller().weights();
  double squares = 0;
  for (double x : w) squares += (x - kTargetWeight) * (x - kTargetWeight);
  double distance = 80.0 - 10.0 * (w.empty() ? 0.0 : squares / w.size());
  double bonus = 0;
  for (const v1::Action& a : pair.motions().actions()) {
    if (a.code() == v1::Action::ROTATE && a.connector() == 0 && std::abs(a.angle_deg()) >= 60) {
      bonus += 2;
    }
  }
  return distance + std::min(bonus, 20.0);
}

inline std::uint64_t PairHash(const v1::EvaluationPair& pair) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : pair.SerializeAsString()) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

// Faults are a function of the pair, never of the call order, so that runs stay comparable.
class FakeEvaluator : public eval::Evaluator {
 public:
  int fail_one_in = 0;       // a pair fails when its hash % fail_one_in == 0
  int nan_one_in = 0;        // ... returns a NaN distance, not marked failed
  int huge_one_in = 0;       // ... returns 1e308 cm, not marked failed
  int throw_on_call = -1;    // this call (0-based) throws std::runtime_error
  int error_on_call = -1;    // this call returns INTERNAL
  bool fail_everything = false;
  int calls = 0;
  int evaluated = 0;

  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(
      const std::vector<v1::EvaluationPair>& pairs) override {
    const int call = calls++;
    if (call == throw_on_call) throw std::runtime_error("fake evaluator exploded");
    if (call == error_on_call) return absl::InternalError("fake evaluator is down");
    std::vector<v1::Evaluation> out(pairs.size());
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const std::uint64_t h = PairHash(pairs[i]);
      if (fail_everything || (fail_one_in > 0 && h % fail_one_in == 0)) {
        out[i].set_failed(true);
        out[i].set_failure_reason("fake_failure");
      } else if (nan_one_in > 0 && (h / 7) % nan_one_in == 0) {
        out[i].set_distance_cm(std::numeric_limits<double>::quiet_NaN());
      } else if (huge_one_in > 0 && (h / 11) % huge_one_in == 0) {
        out[i].set_distance_cm(1e308);
      } else {
        out[i].set_distance_cm(FakeDistance(pairs[i]));
      }
      ++evaluated;
    }
    return out;
  }
};

// The fake's controller landscape for a single-population optimizer: maximum 0 at the target.
inline double Bowl(const v1::Genome& genome) {
  double s = 0;
  for (double x : genome.controller().weights()) s -= (x - kTargetWeight) * (x - kTargetWeight);
  return s;
}

// A permutation of 0..n-1 drawn from `seed`.
inline std::vector<int> Shuffled(int n, std::uint64_t seed) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  model::Rng rng(seed);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.UniformInt(0, i)]);
  return order;
}

// Asks everything available, evaluates with `fitness`, tells in the order given by `shuffle_seed`
// (0: in order) and in batches of `batch` (0: all at once), until stopped or `max_rounds`.
inline void Drive(Optimizer& optimizer, const std::function<double(const v1::Genome&)>& fitness,
                  std::uint64_t shuffle_seed = 0, int batch = 0, int max_rounds = 1 << 20) {
  for (int round = 0; round < max_rounds && optimizer.running(); ++round) {
    std::vector<Candidate> asked = optimizer.Ask(1 << 20);
    ASSERT_FALSE(asked.empty()) << "running, yet nothing to ask";
    std::vector<Result> results;
    for (const Candidate& c : asked) results.push_back({c.id, fitness(c.genome), false});
    if (shuffle_seed != 0) {
      const std::vector<int> order =
          Shuffled(static_cast<int>(results.size()), shuffle_seed + round);
      std::vector<Result> shuffled;
      for (int i : order) shuffled.push_back(results[i]);
      results = shuffled;
    }
    const std::size_t step = batch > 0 ? static_cast<std::size_t>(batch) : results.size();
    for (std::size_t i = 0; i < results.size(); i += step) {
      const std::size_t end = std::min(results.size(), i + step);
      ASSERT_TRUE(optimizer.Tell(absl::MakeConstSpan(results.data() + i, end - i)).ok());
    }
  }
}

inline void ExpectSameHistory(const std::vector<GenerationStats>& a,
                              const std::vector<GenerationStats>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    // Bit-identical, not merely close.
    EXPECT_EQ(ToProto(a[i]).SerializeAsString(), ToProto(b[i]).SerializeAsString())
        << "row " << i << ": " << ToProto(a[i]).ShortDebugString() << " vs "
        << ToProto(b[i]).ShortDebugString();
  }
}

}  // namespace coevo::opt::testing
