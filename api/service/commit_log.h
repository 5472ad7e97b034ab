// Group commit (docs/SERVICE.md, "Durability"): an experiment's changes wait in its Journal, each with a
// ticket; one committer thread commits everything a journal holds in one store transaction, while
// the callers wait for their ticket (or are answered later). Journals are served in turn, one
// batch per turn, so that a busy experiment cannot hold the others' commits up. A failed commit
// loses every ticket queued until then: nothing of it is acknowledged.
//
// Knows only the store: the experiment that owns a journal learns of each outcome through
// Journal::OnCommitted (to reload itself after a failure and to answer its waiting tells).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "api/service/threads.h"
#include "api/store/store.h"

namespace coevo::api {

// What one change commits: its tells, maybe a checkpoint, and the experiment's row as it was
// when the change was made (the last change of a batch decides the row).
struct Change {
  std::vector<StoredTell> records;
  std::optional<Checkpoint> checkpoint;
  v1::ExperimentState state = v1::CREATED;
  std::string message;
  bool server_driven = false;
};

// One experiment's queue of changes. `mu` guards it, and whatever the owner derives from it
// adds (annotated, so that clang checks it); every method below needs `mu` held.
class Journal : public std::enable_shared_from_this<Journal> {
 public:
  explicit Journal(std::string id) : id_(std::move(id)) {}
  virtual ~Journal() = default;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  absl::Mutex mu;
  absl::CondVar committed;  // a batch of this journal was committed or lost

  // Queues a change; its ticket (1, 2, ...) is durable once a commit holding it returned OK.
  std::uint64_t Enqueue(Change change) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  bool Lost(std::uint64_t ticket) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) { return lost_.count(ticket) > 0; }
  // Durable or lost: the fate of `ticket` is known.
  bool Settled(std::uint64_t ticket) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) {
    return Lost(ticket) || ticket <= durable_;
  }
  // Why the lost tickets were lost (the store's error).
  const absl::Status& failure() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) { return failure_; }
  const std::string& id() const { return id_; }  // fixed for its life

 protected:
  // Called by the committer, with `mu` held, after each batch with its outcome; returns what to
  // run once `mu` is released (answers to callers, which must not run under the lock).
  virtual std::vector<std::function<void()>> OnCommitted(const absl::Status& status)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) {
    (void)status;
    return {};
  }

 private:
  friend class CommitLog;
  const std::string id_;
  std::vector<std::pair<std::uint64_t, Change>> queue_ ABSL_GUARDED_BY(mu);
  std::uint64_t issued_ ABSL_GUARDED_BY(mu) = 0;   // last ticket handed out
  std::uint64_t durable_ ABSL_GUARDED_BY(mu) = 0;  // every ticket up to this one is committed, but those in lost_
  std::set<std::uint64_t> lost_ ABSL_GUARDED_BY(mu);
  absl::Status failure_ ABSL_GUARDED_BY(mu);
  bool requested_ ABSL_GUARDED_BY(mu) = false;  // in the committer's queue
};

class CommitLog {
 public:
  // Starts the committer, a thread of `threads` (api/service/threads.h).
  explicit CommitLog(ExperimentStore* store, const ThreadSource* threads = StdThreads());
  ~CommitLog();  // commits what is still queued, then stops
  CommitLog(const CommitLog&) = delete;
  CommitLog& operator=(const CommitLog&) = delete;

  // Hands `journal` to the committer (once until it has been served).
  void Request(Journal& journal) ABSL_EXCLUSIVE_LOCKS_REQUIRED(journal.mu) ABSL_LOCKS_EXCLUDED(mu_);
  // Requests a commit and waits (releasing `journal.mu` meanwhile) until `ticket` is durable
  // (OK) or lost (the store's error). Several callers may wait on one ticket.
  absl::Status Await(Journal& journal, std::uint64_t ticket) ABSL_EXCLUSIVE_LOCKS_REQUIRED(journal.mu)
      ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Loop() ABSL_LOCKS_EXCLUDED(mu_);
  // Commits everything queued in `journal` in one transaction, without holding its lock: changes
  // go on meanwhile and queue up for its next turn.
  void Serve(Journal& journal) ABSL_LOCKS_EXCLUDED(journal.mu, mu_);

  ExperimentStore* store_;
  // Lock order: a journal's mu, then mu_.
  absl::Mutex mu_;
  absl::CondVar cv_;
  std::deque<std::shared_ptr<Journal>> requests_ ABSL_GUARDED_BY(mu_);
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::unique_ptr<ThreadSource::Thread> thread_;  // last member: started once the rest is constructed
};

}  // namespace coevo::api
