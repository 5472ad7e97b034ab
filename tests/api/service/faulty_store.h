// A store for tests that inject faults (as LevelDB's SpecialEnv does): an in-memory SQLite
// store whose next commit can be held until released, and whose n-th commit can fail.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "api/store/sqlite_store.h"

namespace coevo::api {

class FaultyStore : public ExperimentStore {
 public:
  FaultyStore() : inner_(*SqliteStore::Open(":memory:")) {}
  absl::Status Create(StoredExperiment* e) override { return inner_->Create(e); }
  absl::StatusOr<std::vector<StoredExperiment>> LoadAll() override { return inner_->LoadAll(); }
  absl::StatusOr<std::uint64_t> SizeBytes() override { return inner_->SizeBytes(); }
  absl::StatusOr<std::vector<StoredTell>> LoadTells(const std::string& id, std::int64_t after) override {
    return inner_->LoadTells(id, after);
  }
  absl::Status Commit(const std::string& id, const std::vector<StoredTell>& tells,
                      const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                      const std::string& message, bool server_driven) override {
    const int n = ++commits_;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (hold_next_) {
        hold_next_ = false;
        holding_ = true;
        cv_.notify_all();
        cv_.wait(lock, [&] { return released_; });
      }
    }
    if (n == fail_commit_.load()) return absl::UnavailableError("injected commit failure");
    auto s = inner_->Commit(id, tells, checkpoint, state, message, server_driven);
    std::lock_guard<std::mutex> lock(mu_);
    committed_ = true;
    order_.push_back(id);
    cv_.notify_all();
    return s;
  }
  absl::Status Delete(const std::string& id) override {
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (delete_waits_for_commit_) cv_.wait(lock, [&] { return committed_; });
    }
    return inner_->Delete(id);
  }

  void HoldNextCommit() {
    std::lock_guard<std::mutex> lock(mu_);
    hold_next_ = true;
    released_ = false;
    committed_ = false;
  }
  void WaitUntilHolding() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return holding_; });
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
    cv_.notify_all();
  }
  void FailCommitAfter(int from_now) { fail_commit_ = commits_.load() + from_now; }
  void DeleteWaitsForCommit() {
    std::lock_guard<std::mutex> lock(mu_);
    delete_waits_for_commit_ = true;
  }
  SqliteStore& inner() { return *inner_; }
  int commits() const { return commits_.load(); }  // Commit calls so far
  std::vector<std::string> commit_order() {  // the experiment of each successful commit
    std::lock_guard<std::mutex> lock(mu_);
    return order_;
  }

 private:
  std::unique_ptr<SqliteStore> inner_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool hold_next_ = false, holding_ = false, released_ = false, committed_ = false;
  bool delete_waits_for_commit_ = false;
  std::vector<std::string> order_;
  std::atomic<int> commits_{0};
  std::atomic<int> fail_commit_{-1};
};

}  // namespace coevo::api
