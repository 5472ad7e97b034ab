// Admission of a new experiment (api/service/admission.h): each of the server's limits refuses with its
// flag and figures, in order, and a reservation holds its slot and cost until released.
#include "api/service/admission.h"

#include <gtest/gtest.h>

#include "absl/strings/match.h"

namespace coevo::api {
namespace {

constexpr std::uint64_t kMib = std::uint64_t{1} << 20;

ExperimentCost Cost(std::uint64_t memory, std::uint64_t stored) {
  ExperimentCost c;
  c.bytes = memory;
  c.stored_bytes = stored;
  c.fields = "controller_ga.population_size 60";
  return c;
}

TEST(Admission, AnExperimentThatFitsEveryLimitIsAdmitted) {
  Holdings held;
  held.active = 1;
  held.memory_bytes = 10 * kMib;
  EXPECT_TRUE(Admit(held, Cost(5 * kMib, kMib), {2, 16 * kMib, 0}).ok());
}

TEST(Admission, EachLimitRefusesNamingItsFlag) {
  Holdings held;
  held.experiments = 3;
  held.active = 2;
  held.memory_bytes = 10 * kMib;
  held.store_bytes = 4 * kMib;
  held.to_come_bytes = 2 * kMib;
  const auto count = Admit(held, Cost(kMib, kMib), {2, 100 * kMib, 100 * kMib});
  EXPECT_EQ(count.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(count.message(), "experiments: 2 are created or running, the limit of this server");
  const auto memory = Admit(held, Cost(7 * kMib, kMib), {16, 16 * kMib, 100 * kMib});
  EXPECT_EQ(memory.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(absl::StrContains(memory.message(), "(--max-memory-mb)")) << memory;
  EXPECT_TRUE(absl::StrContains(memory.message(), "server's 3 experiments to 17 MiB, over its budget of 16 MiB")) << memory;
  EXPECT_TRUE(absl::StrContains(memory.message(), "controller_ga.population_size 60")) << memory;
  const auto store = Admit(held, Cost(kMib, 3 * kMib), {16, 100 * kMib, 8 * kMib});
  EXPECT_EQ(store.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(absl::StrContains(store.message(), "which holds 4 MiB with 2 MiB to come")) << store;
  EXPECT_TRUE(absl::StrContains(store.message(), "(--max-db-mb)")) << store;
  EXPECT_TRUE(Admit(held, Cost(kMib, 3 * kMib), {16, 100 * kMib, 0}).ok()) << "0: the store unbounded";
}

TEST(Admission, AStoreBoundIsCheckedWithWhatTheRunningExperimentsMayStillAdd) {
  Holdings held;
  held.store_bytes = 4 * kMib;
  EXPECT_TRUE(Admit(held, Cost(0, 2 * kMib), {16, kMib, 6 * kMib}).ok()) << "exactly at the bound";
  held.to_come_bytes = 1;
  EXPECT_FALSE(Admit(held, Cost(0, 2 * kMib), {16, kMib, 6 * kMib}).ok());
}

TEST(Admission, AReservationHoldsItsSlotAndCostUntilReleased) {
  Holdings creating;
  const ExperimentCost cost = Cost(3 * kMib, 2 * kMib);
  creating.Reserve(cost);
  creating.Reserve(cost);
  EXPECT_EQ(creating.active, 2);
  EXPECT_EQ(creating.memory_bytes, 6 * kMib);
  EXPECT_EQ(creating.to_come_bytes, 4 * kMib);
  creating.Release(cost);
  creating.Release(cost);
  EXPECT_EQ(creating.active, 0);
  EXPECT_EQ(creating.memory_bytes, 0u);
  EXPECT_EQ(creating.to_come_bytes, 0u);
}

}  // namespace
}  // namespace coevo::api
