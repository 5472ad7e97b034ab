// The experiments a server holds, by id. The service (service.cc) is a thin layer over this;
// everything here returns absl::Status with the field named, never throws.
//
// In parts: each experiment is an Experiment (experiment.h: its co-evolution, leases, tells,
// watchers and server-driven run, behind its own mutex); the group commit is the CommitLog
// (commit_log.h, which knows only the store); the stateless Evaluate the EvaluationService
// (evaluation_service.h); the evaluation step of a server-driven run the one Coevolution::Run
// uses (opt::EvaluateCandidates). What stays here is the experiment table and its limits, load
// and replay at start, and routing each call to its experiment.
//
// Concurrency: the table has a mutex of its own, held only to find, insert or erase an
// experiment (lock order: the table's, then an experiment's). A tell is acknowledged only once
// committed; a caller never blocks a thread of its own on the disk (TellAsync). Simulations run
// on the engine's own threads (an executor for Evaluate, a thread per server-driven Run), never
// on the caller's.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "api/service/admission.h"
#include "api/service/commit_log.h"
#include "api/service/evaluation_service.h"
#include "api/service/experiment.h"
#include "api/experiments/experiment_spec.h"
#include "api/store/store.h"
#include "coevo/v1/service.pb.h"
#include "eval/evaluator.h"

namespace coevo::api {

struct ServerOptions {
  double lease_s = 60;             // an asked pair not told within this is offered again
  const Clock* clock = SteadyClock();  // what leases run out by (api/service/clock.h); outlives the server
  // Where the committer, the engine workers and the drivers run (api/service/threads.h); outlives it.
  const ThreadSource* thread_source = StdThreads();
  int max_experiments = 16;        // concurrently CREATED or RUNNING
  int max_pairs_per_request = 4096;  // Ask count and Evaluate pairs
  // What all the experiments held may take together: their estimated memory (every stored
  // experiment is held, whatever its state, until deleted), and the store's bytes with what the
  // active ones may still add (ExperimentCost). A Create beyond either is RESOURCE_EXHAUSTED.
  std::uint64_t max_memory_bytes = std::uint64_t{4096} << 20;  // --max-memory-mb
  std::uint64_t max_store_bytes = std::uint64_t{10240} << 20;  // --max-db-mb
  int threads = 0;                 // evaluation threads; 0 = all cores
  int engine_workers = 2;          // concurrent Evaluate requests
  SpecLimits limits;
  // The back end; none is refused (Registry::Open). Server::Start's default, DefaultServerOptions()
  // in server.h, is DefaultEvaluatorFactory(): this library links no back end.
  eval::EvaluatorFactory evaluators;
};

class Registry {
 public:
  // Loads and resumes every stored experiment (server-driven ones start driving again).
  static absl::StatusOr<std::unique_ptr<Registry>> Open(ExperimentStore* store, const ServerOptions& options);
  ~Registry();  // stops the drivers

  // `owner`: the name of the caller's token (docs/SERVICE.md, "Security"); empty: nobody's.
  absl::StatusOr<v1::Experiment> Create(const v1::ExperimentSpec& spec, const std::string& owner = "");
  absl::StatusOr<v1::Experiment> Get(const std::string& id, bool include_history);
  struct Listed {
    std::int64_t created;  // the creation order (store.h), which ListExperiments pages by
    v1::Experiment experiment;
  };
  std::vector<Listed> List();  // oldest first
  // The owner of `id` (fixed for its life; "" if nobody's), NOT_FOUND if there is no such one.
  absl::StatusOr<std::string> Owner(const std::string& id);
  // How many experiments it holds (every stored one), without asking any of them.
  std::size_t size();
  absl::StatusOr<v1::Experiment> Cancel(const std::string& id);
  absl::Status Delete(const std::string& id);

  // population POPULATION_UNSPECIFIED: either (AskPairs).
  // max_reply_bytes: see Experiment::Ask (0: no limit).
  absl::StatusOr<v1::AskResponse> Ask(const std::string& id, v1::Population population, int count,
                                      const std::string& client_key, std::size_t max_reply_bytes = 0);
  absl::StatusOr<v1::TellResponse> Tell(const std::string& id, const std::vector<v1::PairFitness>& results);
  // Tell without waiting: `done` is called exactly once, with the response once the tell is
  // durable or with the error: on the caller's thread when there is nothing to wait for (an
  // error, or duplicates of durable tells only), else on the committer's.
  using TellDone = Experiment::TellDone;
  void TellAsync(const std::string& id, const std::vector<v1::PairFitness>& results, TellDone done);
  // `cancelled`: see EvaluationService::Cancelled.
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request,
                                                       const EvaluationService::Cancelled& cancelled = {});
  absl::StatusOr<v1::GetBestResponse> GetBest(const std::string& id);
  // Genomes for an external population of `request.experiment_id` (Experiment::Propose): answers
  // once they are durable.
  absl::StatusOr<v1::ProposeResponse> Propose(const v1::ProposeRequest& request);
  absl::StatusOr<v1::GetProposalResultsResponse> ProposalResults(const v1::GetProposalResultsRequest& request);

  // Starts the server-driven run of `id` (idempotent).
  absl::Status StartRun(const std::string& id);
  // Calls `send` with every generation row so far and then each new one, and a final message
  // with done = true when the experiment ends; returns early when `send` returns false or
  // `stop()` becomes true. `min_interval` > 0 batches rows (Experiment::Watch).
  absl::Status Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& send,
                     const std::function<bool()>& stop, absl::Duration min_interval = absl::ZeroDuration());

  // Stops the drivers; tells and asks after this are refused (UNAVAILABLE).
  void Shutdown();

 private:
  Registry(ExperimentStore* store, const ServerOptions& options);
  absl::StatusOr<std::shared_ptr<Experiment>> Find(const std::string& id) ABSL_LOCKS_EXCLUDED(mutex_);
  std::vector<std::shared_ptr<Experiment>> All() ABSL_LOCKS_EXCLUDED(mutex_);
  // Reserves `cost` against the server's limits (api/service/admission.h), or says which it would break.
  absl::Status Reserve(const ExperimentCost& cost) ABSL_LOCKS_EXCLUDED(mutex_);

  ExperimentStore* store_;
  ServerOptions options_;
  std::atomic<bool> shutting_down_{false};
  ExperimentContext context_;      // what the experiments share: store, commit log, options
  EvaluationService evaluations_;  // the stateless Evaluate
  absl::Mutex mutex_;
  std::map<std::string, std::shared_ptr<Experiment>> experiments_ ABSL_GUARDED_BY(mutex_);
  // The Creates admitted and not yet in experiments_, counted against the limits meanwhile.
  Holdings creating_ ABSL_GUARDED_BY(mutex_);
  CommitLog commit_log_;  // last member, destroyed first: drivers and tells in flight wait for it
};

}  // namespace coevo::api
