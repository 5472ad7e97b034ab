// SqliteStore against the store contract (store_conformance.h): in memory, and on a database file
// that each test closes and opens again.
#include <memory>
#include <string>

#include "api/sqlite_store.h"
#include "store_conformance.h"

namespace coevo::api::testing {
namespace {

StoreKind SqliteInMemory() {
  return {"Memory",
          [](const std::string&) -> absl::StatusOr<std::unique_ptr<ExperimentStore>> {
            return SqliteStore::Open(":memory:");
          },
          /*durable=*/false};
}

StoreKind SqliteOnFile() {
  return {"File",
          [](const std::string& dir) -> absl::StatusOr<std::unique_ptr<ExperimentStore>> {
            return SqliteStore::Open(dir + "/coevo.db");
          },
          /*durable=*/true};
}

INSTANTIATE_TEST_SUITE_P(Sqlite, StoreConformance, ::testing::Values(SqliteInMemory(), SqliteOnFile()),
                         StoreKindName);

}  // namespace
}  // namespace coevo::api::testing
