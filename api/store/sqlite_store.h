// The embedded ExperimentStore (store.h, whose contract it keeps): one SQLite database in WAL
// mode with synchronous=FULL, so a call that returned OK is on disk. An AUTOINCREMENT creation
// number keeps `created` growing past deleted experiments; ids are random (experiment_id.h) and
// unique; tells go with their experiment (ON DELETE CASCADE). A database of an earlier version
// gains the owner column when opened. One connection, serialized by a mutex.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "api/store/store.h"

struct sqlite3;
struct sqlite3_stmt;

namespace coevo::api {

class SqliteStore : public ExperimentStore {
 public:
  // Opens (creating if needed) the database at `path`; ":memory:" for tests.
  static absl::StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& path);
  ~SqliteStore() override;

  absl::Status Create(StoredExperiment* experiment) override;
  absl::StatusOr<std::vector<StoredExperiment>> LoadAll() override;
  absl::StatusOr<std::vector<StoredTell>> LoadTells(const std::string& id, std::int64_t after_seq) override;
  absl::Status Commit(const std::string& id, const std::vector<StoredTell>& tells,
                      const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                      const std::string& status_message, bool server_driven) override;
  absl::Status Delete(const std::string& id) override;
  // The database's pages less its free ones (a deleted experiment's pages are reused).
  absl::StatusOr<std::uint64_t> SizeBytes() override;

 private:
  // The experiment row's mutable columns as last committed: a commit that changes none of them
  // and brings no checkpoint leaves the row alone (rewriting it would put its spec and checkpoint
  // blobs in the WAL again at every tell). Its keys are the experiments this store knows.
  struct Row {
    v1::ExperimentState state;
    std::string status_message;
    bool server_driven;
    bool operator==(const Row& o) const {
      return state == o.state && status_message == o.status_message && server_driven == o.server_driven;
    }
  };

  explicit SqliteStore(sqlite3* db) : db_(db) {}
  absl::Status Exec(const char* sql) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  // Adds the owner column to a database made before experiments had owners.
  // Adds a column that a database of an earlier version lacks.
  absl::Status AddColumnIfMissing(const std::string& column, const std::string& definition)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  // The connection's error in `what`, once the open transaction is rolled back.
  absl::Status Fail(const std::string& what) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  // A statement prepared once and kept for the life of the connection (reset before each use).
  absl::StatusOr<sqlite3_stmt*> Cached(sqlite3_stmt** slot, const char* sql) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  // The parts of a Commit, inside its transaction (each rolls it back when it fails): the tells,
  // the experiment's row (with the checkpoint's head when there is one), and the history rows
  // [first, end) of the checkpoint.
  absl::Status InsertTells(const std::string& id, const std::vector<StoredTell>& tells)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  absl::Status UpdateRow(const std::string& id, const Row& row, const std::optional<Checkpoint>& checkpoint)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  absl::Status InsertHistory(const std::string& id, const Checkpoint& checkpoint, std::int64_t first, std::int64_t end)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  // The history rows stored apart for `id`, in order.
  absl::StatusOr<google::protobuf::RepeatedPtrField<v1::GenerationStats>> LoadHistory(const std::string& id)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_);
  absl::Mutex mutex_;  // one connection, used by one thread at a time
  sqlite3* const db_ ABSL_GUARDED_BY(mutex_);
  std::map<std::string, Row> rows_ ABSL_GUARDED_BY(mutex_);
  // Per known experiment, the history rows of its checkpoint in the history table: a checkpoint
  // is stored without its history, whose rows are written once each (store.h, "History"). A
  // checkpoint of an earlier version holds its history in its blob and none here until its next
  // commit, which writes them all.
  std::map<std::string, std::int64_t> history_rows_ ABSL_GUARDED_BY(mutex_);
  sqlite3_stmt* insert_history_ ABSL_GUARDED_BY(mutex_) = nullptr;
  sqlite3_stmt* insert_tell_ ABSL_GUARDED_BY(mutex_) = nullptr;
  sqlite3_stmt* update_row_ ABSL_GUARDED_BY(mutex_) = nullptr;
  sqlite3_stmt* update_row_checkpoint_ ABSL_GUARDED_BY(mutex_) = nullptr;
};

// SqliteStore as a StoreFactory: `location` is the database file, ":memory:" for none. The
// default of ServeOptions::stores.
StoreFactory DefaultStoreFactory();
// `--store sqlite`: DefaultStoreFactory().
StoreBackendInfo SqliteBackend();

}  // namespace coevo::api
