// The experiments a server holds: each one's co-evolution, its pool of pairs handed out under
// leases, its durable record, and its watchers. The service (service.cc) is a thin layer over
// this; everything here returns absl::Status with the field named, never throws.
//
// In parts: the group commit is the CommitLog (commit_log.h, which knows only the store), the
// stateless Evaluate the EvaluationService (evaluation_service.h), the evaluation step of a
// server-driven run the one Coevolution::Run uses (opt::EvaluateCandidates); what stays here is
// the experiment table and its limits, load and replay, leases and idempotent tells.
//
// Concurrency: one mutex per experiment serializes its asks and tells; a tell is acknowledged
// only once committed to the store, and committed in the order it was applied, so a restart
// (restore the last checkpoint, replay the tells after it) rebuilds exactly the acknowledged
// state. A caller never blocks a thread of its own on the disk (TellAsync). Simulations run on
// the engine's own threads (an executor for Evaluate, a thread per server-driven Run), never on
// the caller's.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "api/commit_log.h"
#include "api/evaluation_service.h"
#include "api/lease_pool.h"
#include "api/experiment_spec.h"
#include "api/store.h"
#include "coevo/v1/service.pb.h"
#include "eval/evaluator.h"
#include "optimizers/coevolution.h"

namespace coevo::api {

struct ServerOptions {
  double lease_s = 60;             // an asked pair not told within this is offered again
  int max_experiments = 16;        // concurrently CREATED or RUNNING
  int max_pairs_per_request = 4096;  // Ask count and Evaluate pairs
  int threads = 0;                 // evaluation threads; 0 = all cores
  int engine_workers = 2;          // concurrent Evaluate requests
  SpecLimits limits;
  eval::EvaluatorFactory evaluators = eval::DefaultEvaluatorFactory();  // the back end
};

class Registry {
 public:
  // Loads and resumes every stored experiment (server-driven ones start driving again).
  static absl::StatusOr<std::unique_ptr<Registry>> Open(ExperimentStore* store, const ServerOptions& options);
  ~Registry();  // stops the drivers

  absl::StatusOr<v1::Experiment> Create(const v1::ExperimentSpec& spec);
  absl::StatusOr<v1::Experiment> Get(const std::string& id, bool include_history);
  std::vector<v1::Experiment> List();
  absl::StatusOr<v1::Experiment> Cancel(const std::string& id);
  absl::Status Delete(const std::string& id);

  // population POPULATION_UNSPECIFIED: either (AskPairs).
  absl::StatusOr<v1::AskResponse> Ask(const std::string& id, v1::Population population, int count,
                                      const std::string& client_key);
  absl::StatusOr<v1::TellResponse> Tell(const std::string& id, const std::vector<v1::PairFitness>& results);
  // Tell without waiting: `done` is called exactly once, with the response once the tell is
  // durable or with the error: on the caller's thread when there is nothing to wait for (an
  // error, or duplicates of durable tells only), else on the committer's.
  using TellDone = std::function<void(absl::StatusOr<v1::TellResponse>)>;
  void TellAsync(const std::string& id, const std::vector<v1::PairFitness>& results, TellDone done);
  // `cancelled`: see EvaluationService::Cancelled.
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request,
                                                       const EvaluationService::Cancelled& cancelled = {});
  absl::StatusOr<v1::GetBestResponse> GetBest(const std::string& id);

  // Starts the server-driven run of `id` (idempotent).
  absl::Status StartRun(const std::string& id);
  // Calls `send` with every generation row so far and then each new one, and a final message
  // with done = true when the experiment ends; returns early when `send` returns false or
  // `stop()` becomes true.
  absl::Status Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& send,
                     const std::function<bool()>& stop);

  // Stops the drivers; tells and asks after this are refused (UNAVAILABLE).
  void Shutdown();

 private:
  struct Live;
  using Clock = std::chrono::steady_clock;

  Registry(ExperimentStore* store, const ServerOptions& options);
  absl::StatusOr<std::shared_ptr<Live>> Find(const std::string& id);
  absl::StatusOr<std::shared_ptr<Live>> Load(StoredExperiment stored);
  struct Applied {
    std::uint64_t ticket = 0;  // durable once this one is (0: nothing to wait for)
    std::uint32_t accepted = 0;
    int duplicates = 0;
  };
  // Checks a client's results and applies them.
  absl::StatusOr<Applied> TellLocked(Live& e, const std::vector<v1::PairFitness>& results);
  // Applies checked results and queues them (and a checkpoint at a generation boundary) for the
  // group commit; returns the ticket to wait for (`wait_for`, the ticket of already-applied
  // duplicates, if nothing is fresh). A failed commit undoes everything since the last durable one.
  absl::StatusOr<std::uint64_t> ApplyLocked(Live& e, std::vector<opt::PairResult> fresh, std::uint64_t wait_for);
  // The answer to a tell whose ticket is durable or lost.
  absl::StatusOr<v1::TellResponse> AnswerLocked(const Live& e, const Applied& applied) const;
  void PullLocked(Live& e);
  v1::Experiment SnapshotLocked(const Live& e, bool include_history) const;
  // Queues a change (records, checkpoint, the experiment's current state) for the commit log.
  std::uint64_t EnqueueLocked(Live& e, std::vector<StoredTell> records, std::optional<Checkpoint> checkpoint);
  // After each of `e`'s commits (the commit log calls it with e.mu held): reloads after a failure,
  // wakes watchers, and returns the answers to the asynchronous tells whose fate it decided.
  std::vector<std::function<void()>> CommittedLocked(Live& e, const absl::Status& status);
  absl::Status CommitStateLocked(Live& e, std::unique_lock<std::mutex>& lock);
  // After a failed commit: back to what the store holds. False (and the experiment stale) if the
  // store cannot be read.
  bool ReloadLocked(Live& e);
  // OK unless the experiment was deleted or is stale and still cannot be reloaded.
  absl::Status FreshLocked(Live& e);
  void Drive(std::shared_ptr<Live> e);
  // The optimizers cannot go on: FAILED, nothing more handed out or accepted.
  void FailLocked(Live& e, std::unique_lock<std::mutex>& lock, const std::string& message);
  absl::StatusOr<eval::Evaluator*> EvaluatorLocked(Live& e);

  ExperimentStore* store_;
  ServerOptions options_;
  EvaluationService evaluations_;  // the stateless Evaluate
  std::mutex mutex_;  // guards experiments_
  std::map<std::string, std::shared_ptr<Live>> experiments_;
  std::atomic<bool> shutting_down_{false};
  std::atomic<std::uint64_t> anonymous_{0};
  int creating_ = 0;  // Creates between their limit check and their insert (guarded by mutex_)
  CommitLog commit_log_;  // last member, destroyed first: drivers and tells in flight wait for it
};

}  // namespace coevo::api
