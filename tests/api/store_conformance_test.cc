// SqliteStore against the store contract (store_conformance.h): in memory, and on a database file
// that each test closes and opens again; and a database of an earlier version opened by this one.
#include <sqlite3.h>
#include <stdlib.h>  // mkdtemp

#include <filesystem>
#include <memory>
#include <string>

#include "api/experiment_id.h"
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

// The schema and a row as the version before owners and random ids wrote them.
constexpr char kDatabaseBeforeOwners[] =
    "CREATE TABLE experiments ("
    "  created INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL, spec BLOB NOT NULL, state INTEGER NOT NULL,"
    "  status_message TEXT NOT NULL, server_driven INTEGER NOT NULL,"
    "  checkpoint BLOB, checkpoint_seq INTEGER);"
    "CREATE TABLE tells ("
    "  experiment_id TEXT NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,"
    "  seq INTEGER NOT NULL, pair_id INTEGER NOT NULL, evaluation BLOB NOT NULL,"
    "  PRIMARY KEY (experiment_id, seq), UNIQUE (experiment_id, pair_id)) WITHOUT ROWID;"
    "INSERT INTO experiments (id, spec, state, status_message, server_driven) VALUES ('exp-1', x'', 2, 'old', 0);";

TEST(SqliteStore, ADatabaseFromBeforeOwnersGainsTheColumnAndKeepsItsExperiments) {
  std::string dir = (std::filesystem::path(::testing::TempDir()) / "coevo-old-XXXXXX").string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const std::string path = dir + "/old.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, kDatabaseBeforeOwners, nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  for (int session = 0; session < 2; ++session) {  // migrated once, then opened as it is
    SCOPED_TRACE(session);
    auto store = SqliteStore::Open(path);
    ASSERT_TRUE(store.ok()) << store.status();
    auto all = (*store)->LoadAll();
    ASSERT_TRUE(all.ok()) << all.status();
    ASSERT_EQ(all->size(), static_cast<std::size_t>(1 + session));
    const StoredExperiment& old = all->front();
    EXPECT_EQ(old.id, "exp-1");  // its id stays: clients hold it
    EXPECT_EQ(old.created, 1);
    EXPECT_EQ(old.owner, "");  // nobody's
    EXPECT_EQ(old.state, session == 0 ? v1::RUNNING : v1::CANCELLED);
    EXPECT_EQ(old.status_message, "old");
    EXPECT_TRUE((*store)->Commit(old.id, {}, std::nullopt, v1::CANCELLED, "old", false).ok());
    if (session == 0) {
      StoredExperiment fresh;
      fresh.owner = "alice";
      ASSERT_TRUE((*store)->Create(&fresh).ok());
      EXPECT_TRUE(IsRandomExperimentId(fresh.id)) << fresh.id;
      EXPECT_EQ(fresh.created, 2);
    } else {
      EXPECT_EQ((*all)[1].owner, "alice");
      EXPECT_EQ((*all)[1].created, 2);
    }
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace
}  // namespace coevo::api::testing
