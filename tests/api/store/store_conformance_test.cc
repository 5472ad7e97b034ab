// SqliteStore against the store contract (store_conformance.h): in memory, and on a database file
// that each test closes and opens again; and a database of an earlier version opened by this one.
#include <sqlite3.h>
#include <stdlib.h>  // mkdtemp

#include <filesystem>
#include <memory>
#include <string>

#include "api/store/experiment_id.h"
#include "api/store/sqlite_store.h"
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

std::string TempDbPath() {
  std::string dir = (std::filesystem::path(::testing::TempDir()) / "coevo-history-XXXXXX").string();
  EXPECT_NE(mkdtemp(dir.data()), nullptr);
  return dir + "/coevo.db";
}

// One value of the database at `path`, as a blob (an empty string for NULL or no row).
std::string Query(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  std::string out;
  if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL) {
    const void* p = sqlite3_column_blob(st, 0);
    out.assign(static_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st, 0)));
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

v1::GenerationStats HistoryRow(int i) {
  v1::GenerationStats r;
  r.set_generation(static_cast<std::uint32_t>(i));
  r.set_best(0.5 * i);
  return r;
}

TEST(SqliteStore, StoresACheckpointWithoutItsHistoryAndWritesEachRowOnce) {
  const std::string path = TempDbPath();
  auto store = SqliteStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status();
  StoredExperiment e;
  ASSERT_TRUE((*store)->Create(&e).ok());
  Checkpoint c;
  for (int rows = 1; rows <= 30; ++rows) {
    *c.state.add_history() = HistoryRow(rows - 1);
    c.after_seq = rows;
    ASSERT_TRUE((*store)->Commit(e.id, {}, c, v1::RUNNING, "", false).ok());
  }
  v1::CoevolutionState blob;
  ASSERT_TRUE(blob.ParseFromString(Query(path, "SELECT checkpoint FROM experiments")));
  EXPECT_EQ(blob.history_size(), 0);
  EXPECT_EQ(Query(path, "SELECT CAST(COUNT(*) AS TEXT) FROM history"), "30");
  store->reset();
  auto reopened = SqliteStore::Open(path);
  ASSERT_TRUE(reopened.ok());
  auto all = (*reopened)->LoadAll();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_TRUE(all->at(0).checkpoint.has_value());
  EXPECT_EQ(all->at(0).checkpoint->state.SerializeAsString(), c.state.SerializeAsString());
}

TEST(SqliteStore, ACheckpointOfAnEarlierVersionKeepsItsHistoryAndMovesItOutAtItsNextCommit) {
  const std::string path = TempDbPath();
  std::string id;
  Checkpoint old;
  for (int i = 0; i < 4; ++i) *old.state.add_history() = HistoryRow(i);
  old.state.set_generation(2);
  {
    auto store = SqliteStore::Open(path);
    ASSERT_TRUE(store.ok());
    StoredExperiment e;
    ASSERT_TRUE((*store)->Create(&e).ok());
    id = e.id;
  }
  {  // as an earlier version wrote it: the history inside the blob, no rows apart
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE experiments SET checkpoint = ?, checkpoint_seq = 4", -1, &st, nullptr),
              SQLITE_OK);
    const std::string blob = old.state.SerializeAsString();
    sqlite3_bind_blob(st, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
    sqlite3_finalize(st);
    sqlite3_close(db);
  }
  auto store = SqliteStore::Open(path);
  ASSERT_TRUE(store.ok());
  auto all = (*store)->LoadAll();
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(all->at(0).checkpoint->state.SerializeAsString(), old.state.SerializeAsString());
  Checkpoint next = old;
  *next.state.add_history() = HistoryRow(4);
  next.after_seq = 5;
  ASSERT_TRUE((*store)->Commit(id, {}, next, v1::RUNNING, "", false).ok());
  EXPECT_EQ(Query(path, "SELECT CAST(COUNT(*) AS TEXT) FROM history"), "5");
  all = (*store)->LoadAll();
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(all->at(0).checkpoint->state.SerializeAsString(), next.state.SerializeAsString());
}

}  // namespace
}  // namespace coevo::api::testing
