// api::Experiment: its state, its reload from the store, its durability (checkpoints and the commit
// log's tickets), Get, Cancel and Delete. Its population endpoints (Ask, Tell, GetBest, Propose):
// experiment_ask_tell.cc; its server-driven run and watchers: experiment_run.cc.
#include "api/service/experiment.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "api/service/experiment_internal.h"

namespace coevo::api {

using experiment_internal::kAll;
using experiment_internal::kServerClient;
using experiment_internal::StateName;
using experiment_internal::Terminal;

Experiment::Experiment(Replayed replayed, const ExperimentContext* context)
    : Journal(replayed.stored.id),
      context_(context),
      prepared_(std::move(replayed.prepared)),
      owner_(replayed.stored.owner),
      cost_(EstimateExperimentCost(prepared_.spec)),
      stored_(std::move(replayed.stored)),
      run_(std::move(replayed.run)),
      pool_(std::move(replayed.pool)),
      told_(std::move(replayed.told)),
      seq_(replayed.seq),
      history_queued_(replayed.history_rows) {
  absl::MutexLock lock(&mu);  // no one else sees it yet; the annotations ask for it
  told_.Settle(run_->first_id());
}

Checkpoint Experiment::CheckpointLocked() {
  Checkpoint c{seq_, run_->SaveState(history_queued_), static_cast<std::int64_t>(history_queued_)};
  history_queued_ = run_->history().size();
  return c;
}

absl::StatusOr<std::shared_ptr<Experiment>> Experiment::Load(StoredExperiment stored,
                                                             const ExperimentContext* context) {
  auto replayed = Replay(std::move(stored), *context);
  if (!replayed.ok()) return replayed.status();
  return std::shared_ptr<Experiment>(new Experiment(*std::move(replayed), context));
}

absl::StatusOr<Experiment::Replayed> Experiment::Replay(StoredExperiment stored, const ExperimentContext& context) {
  Replayed r;
  auto prepared = PrepareExperiment(stored.spec, context.limits);
  if (!prepared.ok()) {
    return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": stored spec no longer valid: ",
                                            prepared.status().message()));
  }
  r.prepared = *std::move(prepared);
  auto run = opt::Coevolution::Create(r.prepared.options);
  if (!run.ok()) return run.status();
  r.run = *std::move(run);
  std::int64_t after = 0;
  if (stored.checkpoint) {
    if (auto s = r.run->RestoreState(stored.checkpoint->state); !s.ok()) {
      return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": checkpoint: ", s.message()));
    }
    after = stored.checkpoint->after_seq;
    r.history_rows = static_cast<std::size_t>(stored.checkpoint->state.history_size());
    stored.checkpoint.reset();  // restored: the co-evolution holds it now, a copy would double the memory
  }
  auto tells = context.store->LoadTells(stored.id, 0);
  if (!tells.ok()) return tells.status();
  for (const auto& t : *tells) {
    r.told.Record(t.pair_id, {t.evaluation.distance_cm(), t.evaluation.failed(), 0});
    r.seq = t.seq;
    if (t.seq <= after) continue;
    (void)r.run->AskPairs(kAll);
    if (auto s = r.run->TellPairs({opt::PairResult{t.pair_id, t.evaluation}}); !s.ok()) {
      return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": tell ", t.seq, " does not replay: ",
                                              s.message()));
    }
  }
  r.stored = std::move(stored);
  if (Terminal(r.stored.state)) {
    if (r.run->running()) r.run->Cancel();  // CANCELLED or FAILED: nothing more is handed out
    return r;
  }
  // A RUNNING experiment may have handed these pairs out before it was read back (a restart):
  // their tells are taken without a lease, so that a client's tell retried after a crash is
  // accepted. A CREATED one has handed out nothing (its first Ask commits RUNNING first).
  const bool maybe_handed_out = r.stored.state == v1::RUNNING;
  for (const auto& c : r.run->PendingPairs()) r.pool.Add(c, maybe_handed_out);
  if (r.run->running()) {
    for (auto& c : r.run->AskPairs(kAll)) r.pool.Add(std::move(c), maybe_handed_out);
  }
  return r;
}

bool Experiment::active() {
  absl::MutexLock lock(&mu);
  return !Terminal(stored_.state);
}

std::uint64_t Experiment::StoredBytesToCome() {
  absl::MutexLock lock(&mu);
  if (Terminal(stored_.state) || cost_.evaluations == 0) return 0;
  const double done = std::min(1.0, static_cast<double>(run_->evaluations()) / static_cast<double>(cost_.evaluations));
  return static_cast<std::uint64_t>(static_cast<double>(cost_.stored_bytes) * (1.0 - done));
}

std::int64_t Experiment::created() {
  absl::MutexLock lock(&mu);
  return stored_.created;
}

void Experiment::PullLocked() {
  if (!run_->running()) return;
  for (auto& c : run_->AskPairs(kAll)) pool_.Add(std::move(c));
}

v1::Experiment Experiment::SnapshotLocked(bool include_history) const {
  v1::Experiment x;
  x.set_id(stored_.id);
  *x.mutable_spec() = stored_.spec;
  x.set_state(stored_.state);
  x.set_status_message(stored_.status_message);
  x.set_owner(stored_.owner);
  x.set_created_unix_s(stored_.created_unix_s);
  for (const auto& [client, pairs] : pool_.Holders()) {
    v1::LeaseHolder* holder = x.add_leases();
    if (client == kServerClient) {
      holder->set_server(true);
    } else {
      holder->set_client_key(client);
    }
    holder->set_pairs(static_cast<std::uint32_t>(pairs));
  }
  x.set_generation(run_->generation());
  x.set_evaluations(run_->evaluations());
  x.set_best_distance_cm(run_->best_pair() ? run_->best_pair()->evaluation.distance_cm() : 0.0);
  if (include_history) {
    for (const auto& row : run_->history()) *x.add_history() = opt::ToProto(row);
  }
  if (!Terminal(stored_.state)) {
    for (const opt::AwaitedProposal& a : run_->AwaitedProposals()) {
      v1::AwaitedProposal* p = x.add_awaiting_proposals();
      p->set_population(a.population);
      p->set_generation(static_cast<std::uint32_t>(a.generation));
      p->set_count(static_cast<std::uint32_t>(a.count));
      p->set_missing(static_cast<std::uint32_t>(a.missing));
      p->set_genome_length(static_cast<std::uint32_t>(a.genome_length));
    }
  }
  return x;
}

std::uint64_t Experiment::EnqueueLocked(std::vector<StoredTell> records, std::optional<Checkpoint> checkpoint) {
  return Enqueue({std::move(records), std::move(checkpoint), stored_.state, stored_.status_message,
                  stored_.server_driven});
}

std::vector<std::function<void()>> Experiment::OnCommitted(const absl::Status& status) {
  if (!status.ok()) {
    // Nothing of the batch, nor of what was applied after it, is acknowledged: go back to what
    // the store holds.
    try {
      if (!deleted_) (void)ReloadLocked();
    } catch (const std::exception&) {
      // Still stale: the next call that finds it (FreshLocked) reloads it.
    }
  }
  changed_.SignalAll();
  if (!status.ok() || run_->history().size() != history_signalled_ || Terminal(stored_.state)) {
    history_signalled_ = run_->history().size();
    progressed_.SignalAll();
  }
  // Answer the tells whose fate is known, once the lock is released.
  std::vector<std::function<void()>> answers;
  std::vector<Waiter> still;
  for (auto& w : waiters_) {
    if (Settled(w.applied.ticket)) {
      absl::StatusOr<v1::TellResponse> response;
      try {
        response = AnswerLocked(w.applied);
      } catch (const std::exception& ex) {
        response = absl::InternalError(absl::StrCat("internal error: ", ex.what()));
      }
      answers.push_back([done = std::move(w.done), response = std::move(response)]() mutable {
        done(std::move(response));
      });
    } else {
      still.push_back(std::move(w));
    }
  }
  waiters_.swap(still);
  return answers;
}

absl::Status Experiment::CommitStateLocked() {
  return context_->commit_log->Await(*this, EnqueueLocked({}, std::nullopt));
}

bool Experiment::ReloadLocked() {
  stale_ = true;  // until the store has been read back
  auto all = context_->store->LoadAll();
  if (!all.ok()) return false;
  for (auto& stored : *all) {
    if (stored.id != stored_.id) continue;
    auto fresh = Replay(std::move(stored), *context_);
    if (!fresh.ok()) return false;
    stored_ = std::move(fresh->stored);
    history_queued_ = fresh->history_rows;
    run_ = std::move(fresh->run);
    pool_ = std::move(fresh->pool);
    told_ = std::move(fresh->told);  // what the store holds is durable: its tickets are 0
    told_.Settle(run_->first_id());
    seq_ = fresh->seq;
    proposal_ticket_ = 0;  // what the store holds is durable
    stale_ = false;
    return true;
  }
  return false;
}

absl::Status Experiment::FreshLocked() {
  if (deleted_) return absl::NotFoundError(absl::StrCat("experiment_id: experiment ", stored_.id, " was deleted"));
  if (stale_ && !ReloadLocked()) {
    return absl::UnavailableError(
        absl::StrCat("experiment ", stored_.id, ": the store cannot be read back after a failed commit"));
  }
  return absl::OkStatus();
}

v1::Experiment Experiment::Snapshot(bool include_history) {
  absl::MutexLock lock(&mu);
  return SnapshotLocked(include_history);
}

absl::StatusOr<v1::Experiment> Experiment::Get(bool include_history) {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  return SnapshotLocked(include_history);
}

absl::StatusOr<v1::Experiment> Experiment::Cancel() {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  if (Terminal(stored_.state)) {
    if (stored_.state == v1::CANCELLED) return SnapshotLocked(false);  // idempotent
    return absl::FailedPreconditionError(
        absl::StrCat("experiment_id: experiment ", stored_.id, " is already ", StateName(stored_.state)));
  }
  stored_.state = v1::CANCELLED;
  stored_.status_message = "cancelled by a client";
  run_->Cancel();
  pool_.Clear();
  changed_.SignalAll();
  progressed_.SignalAll();
  if (auto s = CommitStateLocked(); !s.ok()) return s;
  return SnapshotLocked(false);
}

absl::Status Experiment::Delete() {
  absl::MutexLock lock(&mu);
  if (deleted_) return absl::NotFoundError(absl::StrCat("experiment_id: no experiment '", stored_.id, "'"));
  if (auto s = context_->store->Delete(stored_.id); !s.ok()) return s;
  deleted_ = true;
  run_->Cancel();
  pool_.Clear();
  changed_.SignalAll();
  progressed_.SignalAll();
  return absl::OkStatus();
}

void Experiment::JoinDriver() {
  std::unique_ptr<ThreadSource::Thread> driver;
  {
    absl::MutexLock lock(&mu);
    driver.swap(driver_);
  }
  if (driver != nullptr) driver->Join();
}

}  // namespace coevo::api
