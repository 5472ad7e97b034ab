// The tell ledger: every applied tell found again, whether its generation is current or ended, a
// settled failed tell still failed, an untold pair below the floor still unknown.
#include "api/service/tell_ledger.h"

#include <gtest/gtest.h>

namespace coevo::api {
namespace {

TEST(TellLedger, FindsATellOfTheCurrentGenerationWithItsTicket) {
  TellLedger ledger;
  ledger.Record(3, {12.5, false, 7});
  const auto told = ledger.Find(3);
  ASSERT_TRUE(told.has_value());
  EXPECT_EQ(told->distance_cm, 12.5);
  EXPECT_FALSE(told->failed);
  EXPECT_EQ(told->ticket, 7u);
  EXPECT_FALSE(ledger.Find(4).has_value());
  EXPECT_FALSE(ledger.Find(0).has_value());
}

TEST(TellLedger, SettledTellsKeepTheirValuesAndAnswerAfterTheNewestSettledTicket) {
  TellLedger ledger;
  ledger.Record(1, {1.0, false, 4});
  ledger.Record(2, {0.0, true, 9});
  ledger.Record(5, {5.0, false, 11});  // of the generation that starts at 5
  ledger.Settle(5);
  EXPECT_EQ(ledger.recent(), 1u);
  EXPECT_EQ(ledger.settled(), 4u);
  const auto one = ledger.Find(1), two = ledger.Find(2), five = ledger.Find(5);
  ASSERT_TRUE(one && two && five);
  EXPECT_EQ(one->distance_cm, 1.0);
  EXPECT_EQ(one->ticket, 9u) << "a settled tell waits for the newest settled commit, at least its own";
  EXPECT_TRUE(two->failed);
  EXPECT_EQ(two->distance_cm, 0.0);
  EXPECT_EQ(five->ticket, 11u);
  // Pairs 3 and 4 were never told: still unknown, so a tell of them is checked as a new one.
  EXPECT_FALSE(ledger.Find(3).has_value());
  EXPECT_FALSE(ledger.Find(4).has_value());
}

TEST(TellLedger, AFloorAtOrBelowTheLastChangesNothing) {
  TellLedger ledger;
  ledger.Record(1, {1.0, false, 1});
  ledger.Settle(2);
  ledger.Record(2, {2.0, false, 2});
  ledger.Settle(2);
  ledger.Settle(1);
  EXPECT_EQ(ledger.recent(), 1u);
  EXPECT_EQ(ledger.settled(), 1u);
  EXPECT_EQ(ledger.Find(2)->ticket, 2u);
}

TEST(TellLedger, ClearForgetsEverything) {
  TellLedger ledger;
  ledger.Record(1, {1.0, false, 1});
  ledger.Record(2, {2.0, false, 1});
  ledger.Settle(2);
  ledger.Clear();
  EXPECT_FALSE(ledger.Find(1).has_value());
  EXPECT_FALSE(ledger.Find(2).has_value());
  EXPECT_EQ(ledger.recent() + ledger.settled(), 0u);
}

}  // namespace
}  // namespace coevo::api
