#include "api/store/sqlite_store.h"

#include <algorithm>

#include <sqlite3.h>

#include "absl/strings/str_cat.h"
#include "api/store/experiment_id.h"

namespace coevo::api {
namespace {

// A prepared statement that finalizes itself.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() { return stmt_; }
  void Text(int i, const std::string& s) { sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  void Blob(int i, const std::string& s) { sqlite3_bind_blob(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  void Int(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void Double(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  int Step() { return sqlite3_step(stmt_); }
  std::string ColumnBytes(int i) {
    const void* p = sqlite3_column_blob(stmt_, i);
    return p ? std::string(static_cast<const char*>(p), sqlite3_column_bytes(stmt_, i)) : std::string();
  }
  std::int64_t ColumnInt(int i) { return sqlite3_column_int64(stmt_, i); }
  double ColumnDouble(int i) { return sqlite3_column_double(stmt_, i); }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

absl::Status Error(sqlite3* db, const std::string& what) {
  return absl::UnavailableError(absl::StrCat("store: ", what, ": ", sqlite3_errmsg(db)));
}

}  // namespace

absl::StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    std::string message = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return absl::UnavailableError(absl::StrCat("--db ", path, ": cannot open: ", message));
  }
  std::unique_ptr<SqliteStore> store(new SqliteStore(db));
  sqlite3_busy_timeout(db, 5000);
  const char* schema[] = {
      "PRAGMA journal_mode=WAL",
      "PRAGMA synchronous=FULL",
      "PRAGMA foreign_keys=ON",
      "CREATE TABLE IF NOT EXISTS experiments ("
      "  created INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL, spec BLOB NOT NULL, state INTEGER NOT NULL,"
      "  status_message TEXT NOT NULL, server_driven INTEGER NOT NULL,"
      "  checkpoint BLOB, checkpoint_seq INTEGER, owner TEXT NOT NULL DEFAULT '',"
      "  created_unix_s REAL NOT NULL DEFAULT 0)",
      "CREATE TABLE IF NOT EXISTS tells ("
      "  experiment_id TEXT NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,"
      "  seq INTEGER NOT NULL, pair_id INTEGER NOT NULL, evaluation BLOB NOT NULL,"
      "  PRIMARY KEY (experiment_id, seq), UNIQUE (experiment_id, pair_id)) WITHOUT ROWID",
      // The rows of the checkpoint's history (store.h, "History"), numbered from 0.
      "CREATE TABLE IF NOT EXISTS history ("
      "  experiment_id TEXT NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,"
      "  row_index INTEGER NOT NULL, row BLOB NOT NULL, PRIMARY KEY (experiment_id, row_index)) WITHOUT ROWID",
  };
  {
    absl::MutexLock lock(&store->mutex_);  // no other thread has the store yet, but Exec needs it
    for (const char* sql : schema) {
      if (auto s = store->Exec(sql); !s.ok()) {
        return absl::UnavailableError(absl::StrCat("--db ", path, ": ", s.message()));
      }
    }
    // A database of an earlier version: its experiments are owned by nobody (""), and their
    // creation time is unknown (0).
    for (auto [column, definition] : {std::pair<const char*, const char*>{"owner", "TEXT NOT NULL DEFAULT ''"},
                                      {"created_unix_s", "REAL NOT NULL DEFAULT 0"}}) {
      if (auto s = store->AddColumnIfMissing(column, definition); !s.ok()) {
        return absl::UnavailableError(absl::StrCat("--db ", path, ": ", s.message()));
      }
    }
  }
  return store;
}

absl::Status SqliteStore::AddColumnIfMissing(const std::string& column, const std::string& definition) {
  Statement columns(db_, "SELECT 1 FROM pragma_table_info('experiments') WHERE name = ?");
  if (!columns.ok()) return Error(db_, "read the schema");
  columns.Text(1, column);
  const int rc = columns.Step();
  if (rc == SQLITE_ROW) return absl::OkStatus();
  if (rc != SQLITE_DONE) return Error(db_, "read the schema");
  return Exec(absl::StrCat("ALTER TABLE experiments ADD COLUMN ", column, " ", definition).c_str());
}

SqliteStore::~SqliteStore() {
  for (sqlite3_stmt* st : {insert_tell_, update_row_, update_row_checkpoint_, insert_history_}) sqlite3_finalize(st);
  sqlite3_close(db_);
}

absl::StatusOr<sqlite3_stmt*> SqliteStore::Cached(sqlite3_stmt** slot, const char* sql) {
  if (*slot == nullptr &&
      sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, slot, nullptr) != SQLITE_OK) {
    *slot = nullptr;
    return Error(db_, "prepare");
  }
  sqlite3_reset(*slot);
  sqlite3_clear_bindings(*slot);
  return *slot;
}

absl::Status SqliteStore::Exec(const char* sql) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    std::string text = message ? message : "unknown error";
    sqlite3_free(message);
    return absl::UnavailableError(absl::StrCat("store: ", text));
  }
  return absl::OkStatus();
}

absl::Status SqliteStore::Fail(const std::string& what) {
  absl::Status s = Error(db_, what);
  (void)Exec("ROLLBACK");
  return s;
}

absl::Status SqliteStore::Create(StoredExperiment* e) {
  absl::MutexLock lock(&mutex_);
  // A fresh random id (experiment_id.h); one equal to a stored id, which 96 random bits make
  // unlikely beyond concern, is drawn again.
  for (int attempt = 0;; ++attempt) {
    auto id = NewExperimentId();
    if (!id.ok()) return id.status();
    if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
    Statement st(db_,
                 "INSERT INTO experiments (id, spec, state, status_message, server_driven, owner, created_unix_s) "
                 "VALUES (?, ?, ?, ?, ?, ?, ?)");
    if (!st.ok()) return Fail("prepare");
    st.Text(1, *id);
    st.Blob(2, e->spec.SerializeAsString());
    st.Int(3, e->state);
    st.Text(4, e->status_message);
    st.Int(5, e->server_driven);
    st.Text(6, e->owner);
    st.Double(7, e->created_unix_s);
    const int rc = st.Step();
    if (rc == SQLITE_CONSTRAINT && attempt < 3) {
      (void)Exec("ROLLBACK");
      continue;
    }
    if (rc != SQLITE_DONE) return Fail("create experiment");
    const std::int64_t created = sqlite3_last_insert_rowid(db_);
    if (auto s = Exec("COMMIT"); !s.ok()) {
      (void)Exec("ROLLBACK");
      return s;
    }
    e->id = *std::move(id);
    e->created = created;
    break;
  }
  rows_[e->id] = Row{e->state, e->status_message, e->server_driven};
  history_rows_[e->id] = 0;
  return absl::OkStatus();
}

absl::StatusOr<std::vector<StoredExperiment>> SqliteStore::LoadAll() {
  absl::MutexLock lock(&mutex_);
  Statement st(db_,
               "SELECT id, created, spec, state, status_message, server_driven, checkpoint, checkpoint_seq, owner, "
               "created_unix_s FROM experiments ORDER BY created");
  if (!st.ok()) return Error(db_, "prepare");
  std::vector<StoredExperiment> out;
  int rc;
  while ((rc = st.Step()) == SQLITE_ROW) {
    StoredExperiment e;
    e.id = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 0));
    e.created = st.ColumnInt(1);
    if (!e.spec.ParseFromString(st.ColumnBytes(2))) return absl::DataLossError(absl::StrCat("store: experiment ", e.id, ": bad spec"));
    e.state = static_cast<v1::ExperimentState>(st.ColumnInt(3));
    e.status_message = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 4));
    e.server_driven = st.ColumnInt(5) != 0;
    e.owner = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), 8));
    e.created_unix_s = st.ColumnDouble(9);
    if (sqlite3_column_type(st.get(), 6) != SQLITE_NULL) {
      Checkpoint c;
      if (!c.state.ParseFromString(st.ColumnBytes(6))) {
        return absl::DataLossError(absl::StrCat("store: experiment ", e.id, ": bad checkpoint"));
      }
      c.after_seq = st.ColumnInt(7);
      e.checkpoint = std::move(c);
    }
    out.push_back(std::move(e));
  }
  if (rc != SQLITE_DONE) return Error(db_, "load experiments");
  std::map<std::string, std::int64_t> history_rows;
  for (auto& e : out) {
    auto rows = LoadHistory(e.id);
    if (!rows.ok()) return rows.status();
    history_rows[e.id] = static_cast<std::int64_t>(rows->size());
    // Rows stored apart replace the blob's (empty); none: a checkpoint of an earlier version.
    if (e.checkpoint && !rows->empty()) *e.checkpoint->state.mutable_history() = std::move(*rows);
  }
  rows_.clear();
  for (const auto& e : out) rows_[e.id] = Row{e.state, e.status_message, e.server_driven};
  history_rows_ = std::move(history_rows);
  return out;
}

absl::StatusOr<google::protobuf::RepeatedPtrField<v1::GenerationStats>> SqliteStore::LoadHistory(const std::string& id) {
  Statement st(db_, "SELECT row FROM history WHERE experiment_id = ? ORDER BY row_index");
  if (!st.ok()) return Error(db_, "prepare");
  st.Text(1, id);
  google::protobuf::RepeatedPtrField<v1::GenerationStats> rows;
  int rc;
  while ((rc = st.Step()) == SQLITE_ROW) {
    if (!rows.Add()->ParseFromString(st.ColumnBytes(0))) {
      return absl::DataLossError(absl::StrCat("store: experiment ", id, ": bad history row ", rows.size() - 1));
    }
  }
  if (rc != SQLITE_DONE) return Error(db_, "load history");
  return rows;
}

absl::StatusOr<std::vector<StoredTell>> SqliteStore::LoadTells(const std::string& id, std::int64_t after_seq) {
  absl::MutexLock lock(&mutex_);
  Statement st(db_, "SELECT seq, pair_id, evaluation FROM tells WHERE experiment_id = ? AND seq > ? ORDER BY seq");
  if (!st.ok()) return Error(db_, "prepare");
  st.Text(1, id);
  st.Int(2, after_seq);
  std::vector<StoredTell> out;
  int rc;
  while ((rc = st.Step()) == SQLITE_ROW) {
    StoredTell t;
    t.seq = st.ColumnInt(0);
    t.pair_id = static_cast<std::uint64_t>(st.ColumnInt(1));
    if (!t.evaluation.ParseFromString(st.ColumnBytes(2))) return absl::DataLossError("store: bad tell");
    out.push_back(std::move(t));
  }
  if (rc != SQLITE_DONE) return Error(db_, "load tells");
  return out;
}

absl::Status SqliteStore::InsertTells(const std::string& id, const std::vector<StoredTell>& tells) {
  auto st = Cached(&insert_tell_, "INSERT INTO tells (experiment_id, seq, pair_id, evaluation) VALUES (?, ?, ?, ?)");
  if (!st.ok()) return Fail("prepare");
  std::string blob;
  for (const auto& t : tells) {
    sqlite3_reset(*st);
    sqlite3_bind_text(*st, 1, id.data(), static_cast<int>(id.size()), SQLITE_STATIC);
    sqlite3_bind_int64(*st, 2, t.seq);
    sqlite3_bind_int64(*st, 3, static_cast<std::int64_t>(t.pair_id));
    t.evaluation.SerializeToString(&blob);
    sqlite3_bind_blob(*st, 4, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
    if (sqlite3_step(*st) != SQLITE_DONE) return Fail("record tell");
  }
  return absl::OkStatus();
}

absl::Status SqliteStore::UpdateRow(const std::string& id, const Row& row, const std::optional<Checkpoint>& checkpoint) {
  auto st = checkpoint ? Cached(&update_row_checkpoint_,
                                "UPDATE experiments SET state = ?, status_message = ?, server_driven = ?, "
                                "checkpoint = ?, checkpoint_seq = ? WHERE id = ?")
                       : Cached(&update_row_,
                                "UPDATE experiments SET state = ?, status_message = ?, server_driven = ? WHERE id = ?");
  if (!st.ok()) return Fail("prepare");
  sqlite3_bind_int64(*st, 1, row.state);
  sqlite3_bind_text(*st, 2, row.status_message.data(), static_cast<int>(row.status_message.size()), SQLITE_STATIC);
  sqlite3_bind_int64(*st, 3, row.server_driven);
  std::string blob;
  if (checkpoint) {
    // The checkpoint without its history, whose new rows go to their own table (the copy holds
    // the rows of this commit only: the registry leaves out those stored).
    v1::CoevolutionState head = checkpoint->state;
    head.clear_history();
    head.SerializeToString(&blob);
    sqlite3_bind_blob(*st, 4, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
    sqlite3_bind_int64(*st, 5, checkpoint->after_seq);
    sqlite3_bind_text(*st, 6, id.data(), static_cast<int>(id.size()), SQLITE_STATIC);
  } else {
    sqlite3_bind_text(*st, 4, id.data(), static_cast<int>(id.size()), SQLITE_STATIC);
  }
  if (sqlite3_step(*st) != SQLITE_DONE) return Fail("update experiment");
  if (sqlite3_changes(db_) != 1) {
    (void)Exec("ROLLBACK");
    return absl::NotFoundError(absl::StrCat("experiment ", id, " is not stored"));
  }
  return absl::OkStatus();
}

absl::Status SqliteStore::InsertHistory(const std::string& id, const Checkpoint& checkpoint, std::int64_t first,
                                        std::int64_t end) {
  auto st = Cached(&insert_history_, "INSERT INTO history (experiment_id, row_index, row) VALUES (?, ?, ?)");
  if (!st.ok()) return Fail("prepare");
  std::string blob;
  for (std::int64_t i = first; i < end; ++i) {
    sqlite3_reset(*st);
    sqlite3_bind_text(*st, 1, id.data(), static_cast<int>(id.size()), SQLITE_STATIC);
    sqlite3_bind_int64(*st, 2, i);
    checkpoint.state.history(static_cast<int>(i - checkpoint.history_from)).SerializeToString(&blob);
    sqlite3_bind_blob(*st, 3, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
    if (sqlite3_step(*st) != SQLITE_DONE) return Fail("record history");
  }
  return absl::OkStatus();
}

absl::Status SqliteStore::Commit(const std::string& id, const std::vector<StoredTell>& tells,
                                 const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                                 const std::string& status_message, bool server_driven) {
  absl::MutexLock lock(&mutex_);
  auto known = rows_.find(id);
  if (known == rows_.end()) return absl::NotFoundError(absl::StrCat("experiment ", id, " is not stored"));
  const Row row{state, status_message, server_driven};
  const bool update_row = checkpoint.has_value() || !(known->second == row);
  if (tells.empty() && !update_row) return absl::OkStatus();  // nothing changes
  std::int64_t& history_stored = history_rows_[id];
  const std::int64_t history_from = checkpoint ? checkpoint->history_from : 0;
  const std::int64_t history_size = checkpoint ? history_from + checkpoint->state.history_size() : history_stored;
  if (history_from < 0 || history_from > history_stored) {
    return absl::FailedPreconditionError(absl::StrCat("experiment ", id, ": the checkpoint's history starts at row ",
                                                      history_from, ", past the ", history_stored, " stored"));
  }
  if (history_size < history_stored) {
    return absl::FailedPreconditionError(absl::StrCat("experiment ", id, ": the checkpoint has ", history_size,
                                                      " history rows, fewer than the ", history_stored, " stored"));
  }
  if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  if (!tells.empty()) {
    if (auto s = InsertTells(id, tells); !s.ok()) return s;
  }
  if (update_row) {
    if (auto s = UpdateRow(id, row, checkpoint); !s.ok()) return s;
  }
  if (checkpoint && history_size > history_stored) {
    if (auto s = InsertHistory(id, *checkpoint, history_stored, history_size); !s.ok()) return s;
  }
  if (auto s = Exec("COMMIT"); !s.ok()) {
    (void)Exec("ROLLBACK");
    return s;
  }
  known->second = row;
  history_stored = history_size;
  return absl::OkStatus();
}

absl::Status SqliteStore::Delete(const std::string& id) {
  absl::MutexLock lock(&mutex_);
  Statement st(db_, "DELETE FROM experiments WHERE id = ?");
  if (!st.ok()) return Error(db_, "prepare");
  st.Text(1, id);
  if (st.Step() != SQLITE_DONE) return Error(db_, "delete experiment");
  rows_.erase(id);
  history_rows_.erase(id);
  return absl::OkStatus();
}

absl::StatusOr<std::uint64_t> SqliteStore::SizeBytes() {
  absl::MutexLock lock(&mutex_);
  std::int64_t values[3] = {0, 0, 0};
  const char* pragmas[3] = {"PRAGMA page_count", "PRAGMA freelist_count", "PRAGMA page_size"};
  for (int i = 0; i < 3; ++i) {
    Statement st(db_, pragmas[i]);
    if (!st.ok() || st.Step() != SQLITE_ROW) return Error(db_, "size");
    values[i] = st.ColumnInt(0);
  }
  return static_cast<std::uint64_t>(std::max<std::int64_t>(values[0] - values[1], 0) * values[2]);
}

StoreFactory DefaultStoreFactory() {
  return [](const std::string& location) -> absl::StatusOr<std::unique_ptr<ExperimentStore>> {
    auto store = SqliteStore::Open(location);
    if (!store.ok()) return store.status();
    return std::unique_ptr<ExperimentStore>(*std::move(store));
  };
}

StoreBackendInfo SqliteBackend() {
  return {"sqlite", "SQLite, in the database file --db names; :memory: keeps nothing", &DefaultStoreFactory};
}

}  // namespace coevo::api
