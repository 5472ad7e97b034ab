// The group commit against a store alone: batching, the fate of every ticket, the owner told of
// each outcome, and nothing left uncommitted at the end.
#include "api/service/commit_log.h"

#include <thread>

#include <gtest/gtest.h>

#include "api/service/faulty_store.h"

namespace coevo::api {
namespace {

// Records each outcome it is told of, and checks that its answers run without its lock.
class RecordingJournal : public Journal {
 public:
  using Journal::Journal;
  std::vector<absl::Status> outcomes ABSL_GUARDED_BY(mu);
  std::atomic<int> answered_unlocked{0};

 protected:
  std::vector<std::function<void()>> OnCommitted(const absl::Status& status) override
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) {
    outcomes.push_back(status);
    return {[this] {
      // The test's own thread may hold mu for a moment: retry, a bounded number of times (a
      // committer that ran this under the lock would fail every try).
      for (int attempt = 0; attempt < 1000; ++attempt) {
        if (mu.TryLock()) {
          ++answered_unlocked;
          mu.Unlock();
          return;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }};
  }
};

std::shared_ptr<RecordingJournal> NewExperiment(FaultyStore& store) {
  StoredExperiment e;
  e.spec.set_robot("worm5");
  EXPECT_TRUE(store.Create(&e).ok());
  return std::make_shared<RecordingJournal>(e.id);
}

Change Tells(std::int64_t first_seq, int count) {
  Change change;
  change.state = v1::RUNNING;
  for (int i = 0; i < count; ++i) {
    StoredTell t;
    t.seq = first_seq + i;
    t.pair_id = static_cast<std::uint64_t>(first_seq + i);
    t.evaluation.set_distance_cm(static_cast<double>(first_seq + i));
    change.records.push_back(t);
  }
  return change;
}

TEST(CommitLog, ChangesQueuedWhileACommitIsInFlightGoTogetherInTheNextTransaction) {
  FaultyStore store;
  CommitLog log(&store);
  auto j = NewExperiment(store);
  store.HoldNextCommit();
  std::uint64_t first = 0;
  {
    absl::MutexLock lock(&j->mu);
    first = j->Enqueue(Tells(1, 1));
    log.Request(*j);
  }
  store.WaitUntilHolding();
  const int before = store.commits();
  std::uint64_t last = 0;
  {
    absl::MutexLock lock(&j->mu);
    EXPECT_FALSE(j->Settled(first));
    j->Enqueue(Tells(2, 2));
    last = j->Enqueue(Tells(4, 3));
  }
  store.Release();
  {
    absl::MutexLock lock(&j->mu);
    EXPECT_TRUE(log.Await(*j, last).ok());
    EXPECT_TRUE(j->Settled(first) && !j->Lost(first) && !j->Lost(last));
  }
  EXPECT_EQ(store.commits(), before + 1) << "the two changes queued meanwhile are one transaction";
  const auto tells = *store.LoadTells(j->id(), 0);
  ASSERT_EQ(tells.size(), 6u);
  for (size_t i = 0; i < tells.size(); ++i) EXPECT_EQ(tells[i].seq, static_cast<std::int64_t>(i + 1));
}

// A change with a checkpoint whose history holds `rows` rows from row `from` on.
Change WithCheckpoint(Change change, std::int64_t from, int rows) {
  Checkpoint c;
  c.after_seq = change.records.empty() ? 0 : change.records.back().seq;
  c.history_from = from;
  for (int i = 0; i < rows; ++i) c.state.add_history()->set_generation(static_cast<std::uint32_t>(from + i));
  change.checkpoint = std::move(c);
  return change;
}

TEST(CommitLog, CheckpointsQueuedTogetherKeepEveryHistoryRowEachBroughtOnce) {
  FaultyStore store;
  CommitLog log(&store);
  auto j = NewExperiment(store);
  {
    absl::MutexLock lock(&j->mu);
    ASSERT_TRUE(log.Await(*j, j->Enqueue(WithCheckpoint(Tells(1, 1), 0, 2))).ok());
  }
  store.HoldNextCommit();
  std::uint64_t last = 0;
  {
    absl::MutexLock lock(&j->mu);
    j->Enqueue(Tells(2, 1));
    log.Request(*j);
  }
  store.WaitUntilHolding();
  const int before = store.commits();
  {
    absl::MutexLock lock(&j->mu);
    j->Enqueue(WithCheckpoint(Tells(3, 1), 2, 2));  // rows 2 and 3
    j->Enqueue(WithCheckpoint(Tells(4, 1), 4, 1));  // row 4
    last = j->Enqueue(WithCheckpoint(Tells(5, 1), 5, 2));  // rows 5 and 6
  }
  store.Release();
  {
    absl::MutexLock lock(&j->mu);
    EXPECT_TRUE(log.Await(*j, last).ok()) << j->failure();
  }
  EXPECT_EQ(store.commits(), before + 1) << "the three changes queued meanwhile are one transaction";
  auto all = store.LoadAll();
  ASSERT_TRUE(all.ok()) << all.status();
  const auto& history = all->at(0).checkpoint->state.history();
  ASSERT_EQ(history.size(), 7);
  for (int i = 0; i < history.size(); ++i) EXPECT_EQ(history[i].generation(), static_cast<std::uint32_t>(i));
}

TEST(CommitLog, AFailedCommitLosesEveryTicketQueuedUntilThenAndTheNextOneCommits) {
  FaultyStore store;
  CommitLog log(&store);
  auto j = NewExperiment(store);
  store.FailCommitAfter(1);
  absl::ReleasableMutexLock lock(&j->mu);
  const std::uint64_t lost = j->Enqueue(Tells(1, 2));
  const absl::Status status = log.Await(*j, lost);
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(j->Lost(lost));
  EXPECT_EQ(j->failure().code(), absl::StatusCode::kUnavailable);
  // A second waiter on the lost ticket is told the same.
  EXPECT_EQ(log.Await(*j, lost).code(), absl::StatusCode::kUnavailable);
  const std::uint64_t next = j->Enqueue(Tells(1, 1));
  EXPECT_TRUE(log.Await(*j, next).ok());
  EXPECT_FALSE(j->Lost(next));
  lock.Release();
  EXPECT_EQ(store.LoadTells(j->id(), 0)->size(), 1u) << "nothing of the lost change is stored";
}

TEST(CommitLog, TheOwnerIsToldEachOutcomeAndItsAnswersRunWithoutTheLock) {
  FaultyStore store;
  CommitLog log(&store);
  auto j = NewExperiment(store);
  store.FailCommitAfter(2);
  absl::ReleasableMutexLock lock(&j->mu);
  EXPECT_TRUE(log.Await(*j, j->Enqueue(Tells(1, 1))).ok());
  EXPECT_FALSE(log.Await(*j, j->Enqueue(Tells(2, 1))).ok());
  ASSERT_EQ(j->outcomes.size(), 2u);
  EXPECT_TRUE(j->outcomes[0].ok());
  EXPECT_EQ(j->outcomes[1].code(), absl::StatusCode::kUnavailable);
  lock.Release();
  // The answers run after the committer released the lock, maybe just after Await returned.
  for (int i = 0; i < 200 && j->answered_unlocked.load() < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(j->answered_unlocked.load(), 2);
}

TEST(CommitLog, ABusyJournalDoesNotHoldAnotherJournalsCommitUp) {
  FaultyStore store;
  CommitLog log(&store);
  auto busy = NewExperiment(store);
  auto other = NewExperiment(store);
  store.HoldNextCommit();
  {
    absl::MutexLock lock(&busy->mu);
    busy->Enqueue(Tells(1, 1));
    log.Request(*busy);
  }
  store.WaitUntilHolding();
  std::uint64_t busy_next = 0;
  {
    absl::MutexLock lock(&busy->mu);
    busy_next = busy->Enqueue(Tells(2, 1));  // queued behind the held commit
  }
  // The other journal asks for its commit while the busy one's is held (on this thread, so that
  // it surely asked before the release).
  std::uint64_t other_ticket = 0;
  {
    absl::MutexLock lock(&other->mu);
    other_ticket = other->Enqueue(Tells(1, 1));
    log.Request(*other);
  }
  store.Release();
  {
    absl::MutexLock lock(&other->mu);
    EXPECT_TRUE(log.Await(*other, other_ticket).ok());
  }
  {
    absl::MutexLock lock(&busy->mu);
    EXPECT_TRUE(log.Await(*busy, busy_next).ok());
  }
  // One batch per turn: the other journal's commit comes before the busy one's second batch.
  EXPECT_EQ(store.commit_order(), (std::vector<std::string>{busy->id(), other->id(), busy->id()}));
}

TEST(CommitLog, WhatIsStillQueuedWhenTheLogStopsIsCommitted) {
  FaultyStore store;
  auto j = NewExperiment(store);
  {
    CommitLog log(&store);
    absl::MutexLock lock(&j->mu);
    j->Enqueue(Tells(1, 3));
    log.Request(*j);
  }  // ~CommitLog
  EXPECT_EQ(store.LoadTells(j->id(), 0)->size(), 3u);
  absl::MutexLock lock(&j->mu);
  EXPECT_TRUE(j->Settled(1) && !j->Lost(1));
}

}  // namespace
}  // namespace coevo::api
