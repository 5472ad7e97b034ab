// The lease pool: free pairs in id order, a holder's own pairs first, expiry frees a pair with
// its id and genome unchanged.
#include "api/service/lease_pool.h"

#include <gtest/gtest.h>

namespace coevo::api {
namespace {

using Clock = LeasePool::Clock;
constexpr auto kLease = std::chrono::seconds(10);

opt::PairCandidate Pair(std::uint64_t id, v1::Population population = v1::POPULATION_CONTROLLERS) {
  opt::PairCandidate c;
  c.id = id;
  c.population = population;
  c.pair.mutable_controller()->add_weights(static_cast<double>(id));
  return c;
}

const auto kAny = [](const opt::PairCandidate&) { return true; };

std::vector<std::uint64_t> Ids(const std::vector<opt::PairCandidate>& v) {
  std::vector<std::uint64_t> out;
  for (const auto& c : v) out.push_back(c.id);
  return out;
}

TEST(LeasePool, HandsOutFreePairsInIdOrder) {
  LeasePool pool;
  for (std::uint64_t id : {5, 3, 4}) pool.Add(Pair(id));
  const auto now = Clock::now();
  EXPECT_EQ(Ids(pool.Lease("a", 2, now, kLease, kAny)), (std::vector<std::uint64_t>{3, 4}));
  EXPECT_EQ(Ids(pool.Lease("b", 5, now, kLease, kAny)), (std::vector<std::uint64_t>{5}));
  EXPECT_TRUE(pool.Lease("c", 5, now, kLease, kAny).empty());
}

TEST(LeasePool, GivesAHolderItsOwnPairsFirst) {
  LeasePool pool;
  for (std::uint64_t id = 1; id <= 4; ++id) pool.Add(Pair(id));
  const auto now = Clock::now();
  ASSERT_EQ(Ids(pool.Lease("a", 1, now, kLease, kAny)), (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(Ids(pool.Lease("a", 2, now, kLease, kAny)), (std::vector<std::uint64_t>{1, 2}));
}

TEST(LeasePool, NamesEachHolderWithThePairsItHoldsUntilTheyAreToldOrReclaimed) {
  using Holders = std::vector<std::pair<std::string, std::size_t>>;
  LeasePool pool;
  for (std::uint64_t id = 1; id <= 5; ++id) pool.Add(Pair(id));
  EXPECT_EQ(pool.Holders(), Holders{});
  const auto now = Clock::now();
  pool.Lease("worker-b", 2, now, kLease, kAny);
  pool.Lease("worker-a", 1, now, kLease, kAny);
  EXPECT_EQ(pool.Holders(), (Holders{{"worker-a", 1}, {"worker-b", 2}}));
  pool.Remove(2);  // told
  EXPECT_EQ(pool.Holders(), (Holders{{"worker-a", 1}, {"worker-b", 1}}));
  pool.ReclaimExpired(now + kLease + std::chrono::milliseconds(1));
  EXPECT_EQ(pool.Holders(), Holders{});
}

TEST(LeasePool, AnExpiredLeaseFreesThePairUnchanged) {
  LeasePool pool;
  pool.Add(Pair(7));
  const auto now = Clock::now();
  const auto first = pool.Lease("a", 1, now, kLease, kAny);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_TRUE(pool.Lease("b", 1, now + kLease / 2, kLease, kAny).empty());
  const auto later = pool.Lease("b", 1, now + kLease + std::chrono::milliseconds(1), kLease, kAny);
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(later[0].id, 7u);
  EXPECT_EQ(later[0].pair.SerializeAsString(), first[0].pair.SerializeAsString());
}

TEST(LeasePool, ARenewedLeaseDoesNotExpireAtTheOldDeadline) {
  LeasePool pool;
  pool.Add(Pair(1));
  const auto now = Clock::now();
  ASSERT_EQ(pool.Lease("a", 1, now, kLease, kAny).size(), 1u);
  ASSERT_EQ(pool.Lease("a", 1, now + kLease / 2, kLease, kAny).size(), 1u);  // renewed
  EXPECT_TRUE(pool.Lease("b", 1, now + kLease + std::chrono::milliseconds(1), kLease, kAny).empty());
}

TEST(LeasePool, FiltersByPopulationAndForgetsRemovedPairs) {
  LeasePool pool;
  pool.Add(Pair(1, v1::POPULATION_CONTROLLERS));
  pool.Add(Pair(2, v1::POPULATION_CONFIGURATION));
  pool.Add(Pair(3, v1::POPULATION_CONFIGURATION));
  pool.Remove(2);
  EXPECT_FALSE(pool.Contains(2));
  const auto configurations = pool.Lease("a", 5, Clock::now(), kLease, [](const opt::PairCandidate& c) {
    return c.population == v1::POPULATION_CONFIGURATION;
  });
  EXPECT_EQ(Ids(configurations), (std::vector<std::uint64_t>{3}));
  EXPECT_EQ(pool.size(), 2u);
}

}  // namespace
TEST(LeasePool, APairCountsAsHandedOutOnceLeasedOrWhenAddedAsSuch) {
  LeasePool pool;
  pool.Add(Pair(1));
  pool.Add(Pair(2));
  pool.Add(Pair(3), /*handed_out=*/true);
  EXPECT_FALSE(pool.HandedOut(1));
  EXPECT_TRUE(pool.HandedOut(3));
  const auto now = Clock::now();
  ASSERT_EQ(Ids(pool.Lease("a", 1, now, kLease, kAny)), (std::vector<std::uint64_t>{1}));
  EXPECT_TRUE(pool.HandedOut(1));
  EXPECT_FALSE(pool.HandedOut(2));
  // An expired lease frees the pair, but it was handed out: a late tell still counts.
  pool.ReclaimExpired(now + kLease + std::chrono::milliseconds(1));
  EXPECT_TRUE(pool.HandedOut(1));
  EXPECT_FALSE(pool.HandedOut(99));
}

TEST(LeasePool, LeasingStopsAtTheFirstPairThatDoesNotFitAndLeavesTheRestFree) {
  LeasePool pool;
  for (std::uint64_t id = 1; id <= 5; ++id) pool.Add(Pair(id));
  const auto now = Clock::now();
  int room = 2;
  const auto fits = [&](const opt::PairCandidate&) { return room-- > 0; };
  EXPECT_EQ(Ids(pool.Lease("a", 5, now, kLease, kAny, fits)), (std::vector<std::uint64_t>{1, 2}));
  EXPECT_FALSE(pool.HandedOut(3));
  EXPECT_EQ(Ids(pool.Lease("b", 5, now, kLease, kAny)), (std::vector<std::uint64_t>{3, 4, 5}));
}

}  // namespace coevo::api
