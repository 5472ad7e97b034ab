// The contract of ExperimentStore (api/store/store.h) as tests that every store must pass, at least one
// per clause; the bodies are in store_conformance.cc. A store joins with one line in a test file
// built with store_conformance.cc (store_conformance_test.cc does it for SqliteStore):
//
//   INSTANTIATE_TEST_SUITE_P(Mine, StoreConformance, ::testing::Values(MyStoreKind()), StoreKindName);
//
// Where the storage outlives the store, the tests also close the store, open a new one on the
// same storage, and check that it sees everything that was committed.
#pragma once

#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "api/store/store.h"

namespace coevo::api::testing {

// One kind of store under test.
struct StoreKind {
  std::string name;  // the suffix of the test names: letters and digits
  // Opens a store whose storage lies in `dir`: a fresh, empty directory for each test (removed
  // after it), the same one again when the test reopens.
  std::function<absl::StatusOr<std::unique_ptr<ExperimentStore>>(const std::string& dir)> open;
  // Whether the storage outlives the store: false (":memory:") makes every reopen keep the store.
  bool durable = true;
};

std::string StoreKindName(const ::testing::TestParamInfo<StoreKind>& info);
inline void PrintTo(const StoreKind& kind, std::ostream* os) { *os << kind.name; }

class StoreConformance : public ::testing::TestWithParam<StoreKind> {
 protected:
  void SetUp() override;
  void TearDown() override;

  ExperimentStore& store() { return *store_; }
  // Closes the store and opens a new one on the same storage, then loads it (LoadAll), as a
  // restarted server does. Keeps the store when the storage is not durable.
  absl::Status Reopen();
  // Reopens, and checks that the new store holds what the old one did: every experiment, field
  // by field, and all of its tells.
  void ExpectSameAfterReopen();

 private:
  std::string dir_;
  std::unique_ptr<ExperimentStore> store_;
};

}  // namespace coevo::api::testing
