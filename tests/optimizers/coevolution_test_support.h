// Shared by the tests of the co-evolution coordinator (coevolution_test, external_optimizer_test,
// joint_ga_test): making one, evaluating its pairs on the fake landscape, and driving it with
// tells in chosen orders and batches.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "optimizer_test_support.h"
#include "optimizers/coevolution.h"

namespace coevo::opt::testing {

inline std::unique_ptr<Coevolution> MakeCoevolution(const CoevolutionOptions& options) {
  absl::StatusOr<std::unique_ptr<Coevolution>> c = Coevolution::Create(options);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

// Each pair's result on the fake landscape (FakeDistance), none failed.
inline std::vector<PairResult> EvaluatePairs(const std::vector<PairCandidate>& pairs) {
  std::vector<PairResult> results;
  for (const PairCandidate& p : pairs) {
    PairResult r;
    r.id = p.id;
    r.evaluation.set_distance_cm(FakeDistance(p.pair));
    results.push_back(std::move(r));
  }
  return results;
}

// Asks everything available, then tells it in an order drawn from `shuffle_seed` (0: in order),
// in batches of `batch` (0: all at once); `max_rounds` bounds the number of asks.
inline void DrivePairs(Coevolution& c, std::uint64_t shuffle_seed = 0, int batch = 0, int max_rounds = 1 << 20) {
  for (int round = 0; round < max_rounds && c.running(); ++round) {
    const std::vector<PairCandidate> asked = c.AskPairs(1 << 20);
    ASSERT_FALSE(asked.empty());
    std::vector<PairResult> results = EvaluatePairs(asked);
    if (shuffle_seed != 0) {
      std::vector<PairResult> shuffled;
      for (int i : Shuffled(static_cast<int>(results.size()), shuffle_seed + round)) shuffled.push_back(results[i]);
      results = shuffled;
    }
    const std::size_t step = batch > 0 ? static_cast<std::size_t>(batch) : results.size();
    for (std::size_t i = 0; i < results.size(); i += step) {
      const std::size_t end = std::min(results.size(), i + step);
      ASSERT_TRUE(c.TellPairs(absl::MakeConstSpan(results.data() + i, end - i)).ok());
    }
  }
}

// Three runs of `options`, told in order, shuffled and one result at a time: the same history
// and the same saved state, bit for bit.
inline void ExpectTheSameRunWhateverTheOrderAndBatchingOfTells(const CoevolutionOptions& options) {
  auto in_order = MakeCoevolution(options);
  auto shuffled = MakeCoevolution(options);
  auto one_by_one = MakeCoevolution(options);
  ASSERT_TRUE(in_order && shuffled && one_by_one);
  DrivePairs(*in_order);
  DrivePairs(*shuffled, /*shuffle_seed=*/31);
  DrivePairs(*one_by_one, /*shuffle_seed=*/77, /*batch=*/1);
  ExpectSameHistory(in_order->history(), shuffled->history());
  ExpectSameHistory(in_order->history(), one_by_one->history());
  EXPECT_EQ(in_order->SaveState().SerializeAsString(), shuffled->SaveState().SerializeAsString());
  EXPECT_EQ(in_order->SaveState().SerializeAsString(), one_by_one->SaveState().SerializeAsString());
}

}  // namespace coevo::opt::testing
