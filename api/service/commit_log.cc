#include "api/service/commit_log.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace coevo::api {
namespace {

// `later` as it replaces `earlier` in one transaction: with the history rows of `earlier` it left
// out as queued already (store.h, "History"), so that none is lost to the batch.
Checkpoint Supersede(Checkpoint earlier, Checkpoint later) {
  const std::int64_t missing = later.history_from - earlier.history_from;
  if (missing <= 0) return later;
  google::protobuf::RepeatedPtrField<v1::GenerationStats> rows;
  auto* from_earlier = earlier.state.mutable_history();
  const int kept = static_cast<int>(std::min<std::int64_t>(missing, from_earlier->size()));
  for (int i = 0; i < kept; ++i) rows.Add(std::move(*from_earlier->Mutable(i)));
  for (auto& row : *later.state.mutable_history()) rows.Add(std::move(row));
  later.state.mutable_history()->Swap(&rows);
  later.history_from = earlier.history_from;
  return later;
}

}  // namespace

std::uint64_t Journal::Enqueue(Change change) {
  const std::uint64_t ticket = ++issued_;
  queue_.emplace_back(ticket, std::move(change));
  return ticket;
}

CommitLog::CommitLog(ExperimentStore* store, const ThreadSource* threads)
    : store_(store), thread_(threads->Start("coevo-commit", [this] { Loop(); })) {}

CommitLog::~CommitLog() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  cv_.SignalAll();
  thread_->Join();
}

void CommitLog::Request(Journal& journal) {
  if (journal.requested_) return;
  {
    absl::MutexLock lock(&mu_);
    requests_.push_back(journal.shared_from_this());
  }
  journal.requested_ = true;  // only once queued: if the push threw, the next request pushes again
  cv_.Signal();
}

absl::Status CommitLog::Await(Journal& journal, std::uint64_t ticket) {
  Request(journal);
  // A lost ticket stays lost for every caller waiting on it.
  while (!journal.Settled(ticket)) journal.committed.Wait(&journal.mu);
  if (journal.Lost(ticket)) return journal.failure_;
  return absl::OkStatus();
}

void CommitLog::Loop() {
  for (;;) {
    std::shared_ptr<Journal> journal;
    {
      absl::MutexLock lock(&mu_);
      while (!stop_ && requests_.empty()) cv_.Wait(&mu_);
      if (requests_.empty()) return;  // stopping, and nothing is left to commit
      journal = std::move(requests_.front());
      requests_.pop_front();
    }
    Serve(*journal);  // an exception here (out of memory) ends the process: the store is intact
  }
}

void CommitLog::Serve(Journal& j) {
  std::vector<std::pair<std::uint64_t, Change>> batch;
  {
    absl::MutexLock lock(&j.mu);
    j.requested_ = false;
    if (j.queue_.empty()) return;
    batch.swap(j.queue_);
  }
  absl::Status status;
  try {
    std::vector<StoredTell> records;
    std::optional<Checkpoint> checkpoint;
    for (auto& [ticket, change] : batch) {
      for (auto& r : change.records) records.push_back(std::move(r));
      if (change.checkpoint) {
        checkpoint = checkpoint ? Supersede(*std::move(checkpoint), *std::move(change.checkpoint))
                                : *std::move(change.checkpoint);
      }
    }
    const Change& last = batch.back().second;
    status = store_->Commit(j.id_, records, checkpoint, last.state, last.message, last.server_driven);
  } catch (const std::exception& ex) {  // out of memory: a failed commit like any other
    status = absl::InternalError(absl::StrCat("commit: ", ex.what()));
  }
  std::vector<std::function<void()>> after;
  {
    absl::MutexLock lock(&j.mu);
    if (status.ok()) {
      j.durable_ = batch.back().first;
    } else {
      // Nothing of this batch, nor of what was queued after it, is acknowledged.
      j.failure_ = status;
      for (const auto& entry : batch) j.lost_.insert(entry.first);
      for (const auto& entry : j.queue_) j.lost_.insert(entry.first);
      j.queue_.clear();
    }
    after = j.OnCommitted(status);
    j.committed.SignalAll();
    // One batch per turn: the other journals' commits come before this one's next.
    if (!j.queue_.empty()) Request(j);
  }
  for (auto& f : after) f();
}

}  // namespace coevo::api
