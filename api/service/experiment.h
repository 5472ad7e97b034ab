// One experiment a server holds: its co-evolution, the pairs handed out under leases (its
// LeasePool), every tell applied (for idempotency), the tells waiting to be durable, its watchers
// and its server-driven run. The Registry (registry.h) keeps the table of experiments and routes
// each call here by id; everything an experiment does once found is in this class.
//
// Concurrency: one mutex, its journal's (Journal::mu, commit_log.h), guards all of it and
// serializes its asks, tells and state changes; the annotations below let clang check that
// (-Wthread-safety, the api_thread_safety test). A change is acknowledged only once committed,
// in the order it was applied, so that a restart (restore the last checkpoint, replay the tells
// after it) rebuilds exactly the acknowledged state; after a failed commit the experiment goes
// back to what the store holds. Waiting on the store releases the mutex (CommitLog::Await).
// Simulations run without it, on the driver's thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "api/experiments/experiment_cost.h"
#include "api/experiments/experiment_spec.h"
#include "api/service/clock.h"
#include "api/service/commit_log.h"
#include "api/service/lease_pool.h"
#include "api/service/tell_ledger.h"
#include "api/service/threads.h"
#include "api/store/store.h"
#include "coevo/v1/service.pb.h"
#include "eval/evaluator.h"
#include "optimizers/coevolution.h"

namespace coevo::api {

// What the experiments of one registry share; the registry owns it and outlives them.
struct ExperimentContext {
  ExperimentStore* store = nullptr;
  CommitLog* commit_log = nullptr;
  double lease_s = 60;  // an asked pair not told within this is offered again
  const Clock* clock = SteadyClock();  // what leases run out by
  const ThreadSource* thread_source = StdThreads();  // where a server-driven run's driver runs
  int threads = 0;      // evaluation threads of a server-driven run; 0 = all cores
  SpecLimits limits;
  eval::EvaluatorFactory evaluators;
  const std::atomic<bool>* shutting_down = nullptr;  // the server stops: drivers and watchers end
};

class Experiment final : public Journal {
 public:
  // Called exactly once: with the response once the tell is durable, or with the error.
  using TellDone = std::function<void(absl::StatusOr<v1::TellResponse>)>;

  // Rebuilds an experiment from its record: the last checkpoint, then every tell after it,
  // replayed in the order it was acknowledged. DATA_LOSS when the record no longer replays.
  static absl::StatusOr<std::shared_ptr<Experiment>> Load(StoredExperiment stored,
                                                          const ExperimentContext* context);

  // CREATED or RUNNING: what counts against the server's limit.
  bool active();
  std::int64_t created();  // the store's creation time, the order of List
  // The name of the token that created it; empty: nobody's (fixed for its life).
  const std::string& owner() const { return owner_; }
  // As it is now (List): no reload after a failed commit.
  v1::Experiment Snapshot(bool include_history);
  // As the store holds it (reloaded if a commit failed).
  absl::StatusOr<v1::Experiment> Get(bool include_history);
  absl::StatusOr<v1::Experiment> Cancel();
  // Deletes its record; every call after this is NOT_FOUND, its driver stops (JoinDriver).
  absl::Status Delete();

  // Checked by the registry: count within 1..max_pairs_per_request, a known population. With
  // max_reply_bytes, the reply stays within it: the pairs that would not fit are left for the next
  // Ask, not leased (RESOURCE_EXHAUSTED if not even one fits).
  absl::StatusOr<v1::AskResponse> Ask(v1::Population population, int count, const std::string& client_key,
                                      std::size_t max_reply_bytes = 0);
  // Never throws; `done` is called exactly once: here when there is nothing to wait for (an
  // error, or duplicates of durable tells only), else by the committer.
  void TellAsync(const std::vector<v1::PairFitness>& results, TellDone done);
  absl::StatusOr<v1::GetBestResponse> GetBest();
  // Genomes for an external population (opt::Coevolution::ProposeGenomes); answers once they are
  // durable: a checkpoint holding them, committed in order with the tells. A repeat of a proposal
  // is answered as duplicates once the proposal it repeats is durable. Waits on the store
  // (releasing the mutex meanwhile). Checked by the registry: a known population, fields in range.
  absl::StatusOr<v1::ProposeResponse> Propose(const v1::ProposeRequest& request);
  // The credited fitness of each individual of an external population's generation.
  absl::StatusOr<v1::GetProposalResultsResponse> ProposalResults(v1::Population population, int generation);
  // The robot and the physics its pairs are simulated on (fixed for its life).
  const model::Robot& robot() const { return prepared_.robot; }
  const v1::SimulationParams& physics() const { return prepared_.spec.physics(); }
  // Its estimated memory (ExperimentCost::bytes), for the server's --max-memory-mb: held until it
  // is deleted, whatever its state.
  std::uint64_t memory_bytes() const { return cost_.bytes; }
  std::uint64_t stored_bytes() const { return cost_.stored_bytes; }  // its whole record, estimated
  // What its record may still add to the store (for --max-db-mb): the estimated growth of the
  // evaluations it has not made yet; none once it has ended.
  std::uint64_t StoredBytesToCome();

  // Starts the server-driven run (idempotent).
  absl::Status StartRun();
  // After a load: drives again if it was server-driven and has not ended.
  void ResumeRun();
  // Waits for the driver to end (it ends once deleted or the server shuts down).
  void JoinDriver();
  // Streams the progress (v1::Progress); `min_interval` > 0 batches the rows made within it, the
  // experiment snapshot on the last row of each batch only.
  absl::Status Watch(const std::function<bool(const v1::Progress&)>& send, const std::function<bool()>& stop,
                     absl::Duration min_interval = absl::ZeroDuration());
  // Wakes the driver and the watchers, so that they see the server stopping.
  void Wake() {
    changed_.SignalAll();
    progressed_.SignalAll();
  }

 protected:
  // After each commit: reloads after a failure, wakes watchers, and returns the answers to the
  // asynchronous tells whose fate it decided.
  std::vector<std::function<void()>> OnCommitted(const absl::Status& status) override
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);

 private:
  // What an experiment rebuilds from its record (Load, and ReloadLocked after a failed commit).
  struct Replayed {
    StoredExperiment stored;
    PreparedExperiment prepared;
    std::unique_ptr<opt::Coevolution> run;
    LeasePool pool;
    TellLedger told;
    std::int64_t seq = 0;
    std::size_t history_rows = 0;  // the stored checkpoint's, which is not kept once restored
  };
  struct Applied {
    std::uint64_t ticket = 0;  // durable once this one is (0: nothing to wait for)
    std::uint32_t accepted = 0;
    int duplicates = 0;
  };
  struct Waiter {  // an asynchronous tell, answered once its ticket is durable or lost
    Applied applied;
    TellDone done;
  };

  Experiment(Replayed replayed, const ExperimentContext* context);
  static absl::StatusOr<Replayed> Replay(StoredExperiment stored, const ExperimentContext& context);
  bool shutting_down() const { return context_->shutting_down->load(); }

  // Checks a client's results and applies them.
  absl::StatusOr<Applied> TellLocked(const std::vector<v1::PairFitness>& results)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // Applies checked results and queues them (and a checkpoint at a generation boundary) for the
  // group commit; returns the ticket to wait for (`wait_for`, the ticket of already-applied
  // duplicates, if nothing is fresh). A failed commit undoes everything since the last durable one.
  absl::StatusOr<std::uint64_t> ApplyLocked(std::vector<opt::PairResult> fresh, std::uint64_t wait_for)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // The answer to a tell whose ticket is durable or lost.
  absl::StatusOr<v1::TellResponse> AnswerLocked(const Applied& applied) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  void PullLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  v1::Experiment SnapshotLocked(bool include_history) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // Queues a change (records, checkpoint, the experiment's current state) for the commit log.
  // The checkpoint of the state as it is now, with the history rows not queued before.
  Checkpoint CheckpointLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  std::uint64_t EnqueueLocked(std::vector<StoredTell> records, std::optional<Checkpoint> checkpoint)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // Commits the current state and waits for it (releasing the mutex meanwhile).
  absl::Status CommitStateLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // After a failed commit: back to what the store holds. False (and the experiment stale) if the
  // store cannot be read.
  bool ReloadLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // OK unless the experiment was deleted or is stale and still cannot be reloaded.
  absl::Status FreshLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // The optimizers cannot go on: FAILED, nothing more handed out or accepted.
  void FailLocked(const std::string& message) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  absl::StatusOr<eval::Evaluator*> EvaluatorLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  void StartDriverLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu);
  // The server-driven run, on a thread of its own: take every free pair, simulate, tell.
  void Drive() ABSL_LOCKS_EXCLUDED(mu);

  const ExperimentContext* const context_;
  const PreparedExperiment prepared_;  // its spec (resolved), robot and options: never change
  const std::string owner_;
  const ExperimentCost cost_;          // estimated from the spec, for the server's budgets
  absl::CondVar changed_;  // a tell, a state change: the driver wakes up
  // A generation row, a state change, a reload: watchers wake up. Not at every tell: a watcher
  // woken by each of thousands of tells a second would contend for `mu` with them.
  absl::CondVar progressed_;
  std::size_t history_signalled_ ABSL_GUARDED_BY(mu) = 0;  // rows watchers were woken for
  StoredExperiment stored_ ABSL_GUARDED_BY(mu);
  std::unique_ptr<opt::Coevolution> run_ ABSL_GUARDED_BY(mu);
  std::unique_ptr<eval::Evaluator> evaluator_ ABSL_GUARDED_BY(mu);  // created on first use
  LeasePool pool_ ABSL_GUARDED_BY(mu);  // asked from the co-evolution, not yet told
  TellLedger told_ ABSL_GUARDED_BY(mu);  // every applied tell, for idempotency
  std::int64_t seq_ ABSL_GUARDED_BY(mu) = 0;  // the last applied tell
  // The history rows of the checkpoints queued for the store so far: the next one brings only
  // the rows after them (store.h, "History"), so a checkpoint does not grow with the generations.
  std::size_t history_queued_ ABSL_GUARDED_BY(mu) = 0;
  std::vector<Waiter> waiters_ ABSL_GUARDED_BY(mu);
  std::uint64_t anonymous_ ABSL_GUARDED_BY(mu) = 0;  // keys handed to callers that gave none
  // The commit of the latest accepted proposal (0: every proposal in the state is durable): what a
  // repeated proposal waits for.
  std::uint64_t proposal_ticket_ ABSL_GUARDED_BY(mu) = 0;
  bool stale_ ABSL_GUARDED_BY(mu) = false;  // a failed commit could not be undone yet: refuse everything until it is
  bool deleted_ ABSL_GUARDED_BY(mu) = false;
  bool driving_ ABSL_GUARDED_BY(mu) = false;
  std::unique_ptr<ThreadSource::Thread> driver_ ABSL_GUARDED_BY(mu);
};

}  // namespace coevo::api
