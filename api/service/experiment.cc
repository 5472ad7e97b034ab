#include "api/service/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "api/service/experiment_internal.h"

namespace coevo::api {

using experiment_internal::kAll;
using experiment_internal::kServerClient;
using experiment_internal::Lease;
using experiment_internal::Terminal;

namespace {

// The state an experiment is in once its co-evolution stopped for `reason`.
v1::ExperimentState StateFor(v1::StopReason reason) {
  switch (reason) {
    case v1::STOP_REASON_RUNNING: return v1::RUNNING;
    case v1::STOP_REASON_CANCELLED: return v1::CANCELLED;
    case v1::STOP_REASON_ERROR: return v1::FAILED;
    default: return v1::COMPLETED;
  }
}

std::string StateName(v1::ExperimentState s) { return v1::ExperimentState_Name(s); }

// An AskResponse's bytes besides its tasks' (its state), and each task's tag and length.
constexpr std::size_t kReplyOverhead = 16;
constexpr std::size_t kTaskOverhead = 8;

v1::PairTask ToTask(const opt::PairCandidate& c, double lease_s) {
  v1::PairTask t;
  t.set_id(c.id);
  t.set_generation(c.generation);
  t.set_population(c.population);
  t.set_index(c.index);
  *t.mutable_pair() = c.pair;
  t.set_lease_s(lease_s);
  return t;
}

}  // namespace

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
  std::thread driver;
  {
    absl::MutexLock lock(&mu);
    driver.swap(driver_);
  }
  if (driver.joinable()) driver.join();
}

absl::StatusOr<v1::AskResponse> Experiment::Ask(v1::Population population, int count,
                                                const std::string& client_key, std::size_t max_reply_bytes) {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  if (population == v1::POPULATION_CONFIGURATION && prepared_.spec.mode() == v1::MODE_CONTROLLERS) {
    return absl::FailedPreconditionError(
        "population: a controllers-mode experiment has no configuration population");
  }
  v1::AskResponse response;
  if (Terminal(stored_.state)) {  // nothing more to hand out
    response.set_state(stored_.state);
    return response;
  }
  if (stored_.state == v1::CREATED) {
    stored_.state = v1::RUNNING;
    if (auto s = CommitStateLocked(); !s.ok()) return s;
    if (auto s = FreshLocked(); !s.ok()) return s;
  }
  const auto now = context_->clock->Now();
  if (!pool_.ReclaimExpired(now)) PullLocked();
  // Anonymous callers each get a key of their own, so that they never share pending pairs.
  const std::string key = client_key.empty() ? absl::StrCat("\x02anonymous-", ++anonymous_) : client_key;
  // The reply's size, counted pair by pair as they are leased: a pair that would take the reply
  // past `max_reply_bytes` is neither sent nor leased (kReplyOverhead: the state field, and room
  // for each task's tag and length).
  std::size_t bytes = kReplyOverhead;
  std::size_t refused_bytes = 0;
  LeasePool::Filter fits = nullptr;
  if (max_reply_bytes > 0) {
    fits = [&](const opt::PairCandidate& c) {
      const std::size_t size = ToTask(c, context_->lease_s).ByteSizeLong() + kTaskOverhead;
      if (bytes + size > max_reply_bytes) {
        refused_bytes = size;
        return false;
      }
      bytes += size;
      return true;
    };
  }
  for (const auto& c : pool_.Lease(
           key, count, now, Lease(context_->lease_s),
           [&](const opt::PairCandidate& c) {
             return population == v1::POPULATION_UNSPECIFIED || c.population == population;
           },
           fits)) {
    *response.add_tasks() = ToTask(c, context_->lease_s);
  }
  if (response.tasks_size() == 0 && refused_bytes > 0) {
    return absl::ResourceExhaustedError(absl::StrCat("max_reply_bytes: a reply of ", max_reply_bytes,
                                                     " bytes cannot hold one pair of this experiment (",
                                                     refused_bytes + kReplyOverhead, " bytes)"));
  }
  response.set_state(stored_.state);
  return response;
}

void Experiment::TellAsync(const std::vector<v1::PairFitness>& results, TellDone done) {
  // `done` is called or handed to the committer exactly once; an exception before that (out of
  // memory) is answered INTERNAL here.
  bool handed = false;
  try {
    absl::StatusOr<v1::TellResponse> response;
    {
      absl::MutexLock lock(&mu);
      const absl::Status fresh = FreshLocked();
      absl::StatusOr<Applied> applied = fresh.ok() ? TellLocked(results) : absl::StatusOr<Applied>(fresh);
      if (!applied.ok()) {
        response = applied.status();
      } else if (applied->ticket > 0 && !Settled(applied->ticket)) {
        waiters_.reserve(waiters_.size() + 1);  // so that the push below cannot throw
        waiters_.push_back({*applied, std::move(done)});
        handed = true;
        context_->commit_log->Request(*this);
        return;
      } else {
        // Nothing to wait for (duplicates of durable tells), or a duplicate of a tell already lost.
        response = AnswerLocked(*applied);
      }
    }
    handed = true;
    done(std::move(response));
  } catch (const std::exception& ex) {
    if (!handed) done(absl::InternalError(absl::StrCat("internal error: ", ex.what())));
  }
}

absl::StatusOr<Experiment::Applied> Experiment::TellLocked(const std::vector<v1::PairFitness>& results) {
  // Check the whole batch before applying any of it.
  std::vector<const v1::PairFitness*> fresh;
  std::unordered_map<std::uint64_t, const v1::PairFitness*> in_batch;
  int duplicates = 0;
  std::uint64_t wait_for = 0;  // a duplicate is acknowledged once its first tell is durable
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    if (!r.failed() && !std::isfinite(r.distance_cm())) {
      return absl::InvalidArgumentError(
          absl::StrCat("results[", i, "].distance_cm: ", r.distance_cm(), " is not finite (mark it failed)"));
    }
    const double value = r.failed() ? 0.0 : r.distance_cm();
    if (const std::optional<TellLedger::Told> told = told_.Find(r.id()); told) {
      if (told->failed != r.failed() || (!r.failed() && told->distance_cm != value)) {
        return absl::FailedPreconditionError(absl::StrCat(
            "results[", i, "]: pair ", r.id(), " was already told ",
            told->failed ? std::string("failed") : absl::StrCat(told->distance_cm), ", not ",
            r.failed() ? std::string("failed") : absl::StrCat(value)));
      }
      wait_for = std::max(wait_for, told->ticket);
      ++duplicates;
      continue;
    }
    if (auto seen = in_batch.find(r.id()); seen != in_batch.end()) {
      const double earlier = seen->second->failed() ? 0.0 : seen->second->distance_cm();
      if (seen->second->failed() != r.failed() || earlier != value) {
        return absl::FailedPreconditionError(
            absl::StrCat("results[", i, "]: pair ", r.id(), " appears twice with different values"));
      }
      ++duplicates;
      continue;
    }
    if (Terminal(stored_.state)) {
      return absl::FailedPreconditionError(absl::StrCat("experiment_id: experiment ", stored_.id, " is ",
                                                        StateName(stored_.state)));
    }
    if (!pool_.Contains(r.id())) {
      return absl::NotFoundError(absl::StrCat("results[", i, "].id: no pending pair ", r.id(), " in experiment ",
                                              stored_.id));
    }
    if (!pool_.HandedOut(r.id())) {
      return absl::NotFoundError(absl::StrCat("results[", i, "].id: pair ", r.id(), " of experiment ", stored_.id,
                                              " was never handed out (Ask or AskPairs for it first)"));
    }
    in_batch[r.id()] = &r;
    fresh.push_back(&r);
  }
  std::vector<opt::PairResult> apply;
  for (const auto* r : fresh) {
    opt::PairResult pr;
    pr.id = r->id();
    // A client tells a fitness only: it is kept as a minimal evaluation.
    pr.evaluation.set_distance_cm(r->failed() ? 0.0 : r->distance_cm());
    pr.evaluation.set_failed(r->failed());
    if (r->failed()) pr.evaluation.set_failure_reason("told failed by a client");
    apply.push_back(std::move(pr));
  }
  Applied applied;
  applied.accepted = static_cast<std::uint32_t>(apply.size());
  applied.duplicates = duplicates;
  auto ticket = ApplyLocked(std::move(apply), wait_for);
  if (!ticket.ok()) return ticket.status();
  applied.ticket = *ticket;
  return applied;
}

absl::StatusOr<std::uint64_t> Experiment::ApplyLocked(std::vector<opt::PairResult> fresh, std::uint64_t wait_for) {
  std::uint64_t ticket = wait_for;
  if (!fresh.empty()) {
    const int generation_before = run_->generation();
    if (auto s = run_->TellPairs(fresh); !s.ok()) return s;
    std::vector<StoredTell> records;
    for (const auto& r : fresh) {
      records.push_back({++seq_, r.id, r.evaluation});
      pool_.Remove(r.id);
    }
    if (!run_->running()) {
      stored_.state = StateFor(run_->stop_reason());
      stored_.status_message = run_->stop_message();
      pool_.Clear();
    } else if (stored_.state == v1::CREATED) {
      stored_.state = v1::RUNNING;
    }
    // A checkpoint at every generation boundary, so that a restart replays one generation at most.
    std::optional<Checkpoint> checkpoint;
    if (run_->generation() != generation_before || !run_->running()) {
      checkpoint = CheckpointLocked();
    }
    ticket = EnqueueLocked(std::move(records), std::move(checkpoint));
    for (const auto& r : fresh) told_.Record(r.id, {r.evaluation.distance_cm(), r.evaluation.failed(), ticket});
    told_.Settle(run_->first_id());
    PullLocked();
  }
  return ticket;
}

absl::StatusOr<v1::TellResponse> Experiment::AnswerLocked(const Applied& applied) const {
  if (Lost(applied.ticket)) return failure();
  v1::TellResponse response;
  response.set_accepted(applied.accepted);
  response.set_duplicates(applied.duplicates);
  *response.mutable_experiment() = SnapshotLocked(false);
  return response;
}

absl::StatusOr<eval::Evaluator*> Experiment::EvaluatorLocked() {
  if (!evaluator_) {
    eval::EvaluatorOptions options;
    options.max_threads = context_->threads;
    options.stop = context_->shutting_down;  // a server-driven batch stops at shutdown (never acknowledged)
    auto evaluator = eval::MakeEvaluator(context_->evaluators, prepared_.robot, prepared_.spec.physics(), options);
    if (!evaluator.ok()) return evaluator.status();
    evaluator_ = *std::move(evaluator);
  }
  return evaluator_.get();
}

absl::StatusOr<v1::GetBestResponse> Experiment::GetBest() {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  v1::GetBestResponse response;
  if (const auto& best = run_->best_pair()) {
    auto* b = response.mutable_best();
    b->set_id(best->id);
    b->set_generation(best->generation);
    *b->mutable_pair() = best->pair;
    *b->mutable_evaluation() = best->evaluation;
  }
  return response;
}

absl::StatusOr<v1::ProposeResponse> Experiment::Propose(const v1::ProposeRequest& request) {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  const v1::Population population = request.population();
  if (population == v1::POPULATION_CONFIGURATION && prepared_.spec.mode() == v1::MODE_CONTROLLERS) {
    return absl::FailedPreconditionError(
        "population: a controllers-mode experiment has no configuration population");
  }
  const std::vector<v1::Genome> genomes(request.genomes().begin(), request.genomes().end());
  auto outcome = run_->ProposeGenomes(population, static_cast<int>(request.generation()),
                                      static_cast<int>(request.first_index()), genomes);
  if (!outcome.ok()) {
    // On an experiment that has ended, only a repeat of what it holds is accepted.
    if (Terminal(stored_.state) && run_->external(population) &&
        outcome.status().code() == absl::StatusCode::kFailedPrecondition) {
      return absl::FailedPreconditionError(absl::StrCat("experiment_id: experiment ", stored_.id, " is ",
                                                        StateName(stored_.state)));
    }
    return outcome.status();
  }
  std::uint64_t ticket = proposal_ticket_;
  if (outcome->accepted > 0) {
    if (stored_.state == v1::CREATED) stored_.state = v1::RUNNING;
    // Durable as a checkpoint of the whole state, the genomes included, in order with the tells:
    // a restart restores it and replays the tells after it.
    ticket = proposal_ticket_ = EnqueueLocked({}, CheckpointLocked());
    PullLocked();  // the pairs of the individuals proposed
    changed_.SignalAll();  // a driver waiting for genomes goes on
    progressed_.SignalAll();  // and a watcher sees the awaited proposals change
  }
  if (ticket > 0) {
    if (auto s = context_->commit_log->Await(*this, ticket); !s.ok()) return s;
    // The lock was released meanwhile: the experiment may have been deleted.
    if (auto s = FreshLocked(); !s.ok()) return s;
  }
  v1::ProposeResponse response;
  response.set_accepted(static_cast<std::uint32_t>(outcome->accepted));
  response.set_duplicates(static_cast<std::uint32_t>(outcome->duplicates));
  *response.mutable_experiment() = SnapshotLocked(false);
  return response;
}

absl::StatusOr<v1::GetProposalResultsResponse> Experiment::ProposalResults(v1::Population population,
                                                                          int generation) {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  if (population == v1::POPULATION_CONFIGURATION && prepared_.spec.mode() == v1::MODE_CONTROLLERS) {
    return absl::FailedPreconditionError(
        "population: a controllers-mode experiment has no configuration population");
  }
  auto results = run_->ResultsOf(population, generation);
  if (!results.ok()) return results.status();
  v1::GetProposalResultsResponse response;
  response.set_generation(static_cast<std::uint32_t>(results->generation));
  response.set_complete(results->complete);
  for (std::size_t i = 0; i < results->individuals.size(); ++i) {
    const auto& r = results->individuals[i];
    v1::ProposalResult* out = response.add_results();
    out->set_index(static_cast<std::uint32_t>(i));
    out->set_evaluated(r.evaluated);
    out->set_fitness(r.fitness);
    out->set_failed(r.failed);
  }
  response.set_state(stored_.state);
  return response;
}

}  // namespace coevo::api
