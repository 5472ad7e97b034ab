// Medians and Spearman's rank correlation, against values worked out by hand.
#include "api/statistics.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace coevo::api {
namespace {

TEST(Median, OfAnOddCountIsTheMiddleValue) { EXPECT_DOUBLE_EQ(Median({5, 1, 3}), 3); }

TEST(Median, OfAnEvenCountIsTheMeanOfTheTwoMiddleValues) { EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5); }

TEST(Ranks, TiesTakeTheMeanOfTheRanksTheySpan) {
  EXPECT_THAT(Ranks({10, 20, 20, 5}), ::testing::ElementsAre(2, 3.5, 3.5, 1));
}

TEST(SpearmanRho, IsOneForAnyIncreasingRelation) {
  EXPECT_DOUBLE_EQ(SpearmanRho({1, 2, 3, 4, 5}, {1, 8, 27, 64, 125}), 1.0);
}

TEST(SpearmanRho, IsMinusOneForADecreasingRelation) {
  EXPECT_DOUBLE_EQ(SpearmanRho({1, 2, 3, 4}, {9, 7, 2, 0}), -1.0);
}

TEST(SpearmanRho, MatchesTheTextbookFormulaWithoutTies) {
  // One swap of neighbours among 5: rho = 1 - 6 * 2 / (5 * 24) = 0.9.
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4, 5}, {1, 2, 4, 3, 5}), 0.9, 1e-12);
}

TEST(SpearmanRho, AveragesTies) {
  // Ranks a = (1, 2.5, 2.5, 4), b = (1, 2, 3, 4): Pearson of the ranks = 4.5 / sqrt(4.5 * 5).
  EXPECT_NEAR(SpearmanRho({1, 2, 2, 3}, {1, 2, 3, 4}), 4.5 / std::sqrt(4.5 * 5.0), 1e-12);
}

TEST(SpearmanRho, IsUndefinedForAConstantSideOrTooFewValues) {
  EXPECT_TRUE(std::isnan(SpearmanRho({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(SpearmanRho({1}, {1})));
  EXPECT_TRUE(std::isnan(SpearmanRho({1, 2}, {1, 2, 3})));
}

}  // namespace
}  // namespace coevo::api
