// Durable storage of experiments behind one interface (DESIGN.md, "Service"): the spec, the state,
// the co-evolution's checkpoint at generation boundaries and every acknowledged tell since.
// SqliteStore is the embedded default: WAL, synchronous=FULL, so a call that returned OK is on
// disk.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/service.pb.h"
#include "coevo/v1/sim.pb.h"

struct sqlite3;
struct sqlite3_stmt;

namespace coevo::api {

struct StoredTell {
  std::int64_t seq = 0;  // order of acknowledgement within the experiment, from 1
  std::uint64_t pair_id = 0;
  v1::Evaluation evaluation;
};

struct Checkpoint {
  std::int64_t after_seq = 0;  // the state includes every tell up to this one
  v1::CoevolutionState state;
};

struct StoredExperiment {
  std::string id;
  std::int64_t created = 0;  // creation order
  v1::ExperimentSpec spec;   // resolved
  v1::ExperimentState state = v1::CREATED;
  std::string status_message;
  bool server_driven = false;  // a Run drives it: resumed by the server after a restart
  std::optional<Checkpoint> checkpoint;
};

class ExperimentStore {
 public:
  virtual ~ExperimentStore() = default;
  // Stores a new experiment and gives it its id ("exp-N", N never reused) and creation number.
  virtual absl::Status Create(StoredExperiment* experiment) = 0;
  // Every experiment, in creation order, with its latest checkpoint.
  virtual absl::StatusOr<std::vector<StoredExperiment>> LoadAll() = 0;
  // The tells of `id` after `after_seq`, in order.
  virtual absl::StatusOr<std::vector<StoredTell>> LoadTells(const std::string& id, std::int64_t after_seq) = 0;
  // One transaction: the tells, a new checkpoint if any, the state. OK means committed.
  virtual absl::Status Commit(const std::string& id, const std::vector<StoredTell>& tells,
                              const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                              const std::string& status_message, bool server_driven) = 0;
  virtual absl::Status Delete(const std::string& id) = 0;
};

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

 private:
  // The experiment row's mutable columns as last committed: a commit that changes none of them
  // and brings no checkpoint leaves the row alone (rewriting it would put its spec and checkpoint
  // blobs in the WAL again at every tell).
  struct Row {
    v1::ExperimentState state;
    std::string status_message;
    bool server_driven;
    bool operator==(const Row& o) const {
      return state == o.state && status_message == o.status_message && server_driven == o.server_driven;
    }
  };

  explicit SqliteStore(sqlite3* db) : db_(db) {}
  absl::Status Exec(const char* sql);
  // A statement prepared once and kept for the life of the connection (reset before each use).
  absl::StatusOr<sqlite3_stmt*> Cached(sqlite3_stmt** slot, const char* sql);
  std::mutex mutex_;  // one connection, used by one thread at a time
  sqlite3* db_;
  std::map<std::string, Row> rows_;  // guarded by mutex_
  sqlite3_stmt* insert_tell_ = nullptr;
  sqlite3_stmt* update_row_ = nullptr;
  sqlite3_stmt* update_row_checkpoint_ = nullptr;
};

}  // namespace coevo::api
