// api::Experiment's population endpoints: Ask (the pairs it leases, within the reply's size), Tell
// (idempotent by pair id, answered once durable), GetBest, and Propose and its results for an
// external population. The rest of the class: experiment.cc and experiment_run.cc.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "api/service/experiment.h"
#include "api/service/experiment_internal.h"

namespace coevo::api {

using experiment_internal::Lease;
using experiment_internal::StateName;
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

absl::StatusOr<v1::AskResponse> Experiment::Ask(v1::Population population, int count,
                                                const std::string& client_key, std::size_t max_reply_bytes) {
  absl::MutexLock lock(&mu);
  if (auto s = FreshLocked(); !s.ok()) return s;
  if (population == v1::POPULATION_CONFIGURATION && prepared_.spec.mode() == v1::MODE_CONTROLLERS) {
    return absl::FailedPreconditionError(
        "population: a controllers-mode experiment has no configuration population");
  }
  if (population == v1::POPULATION_CONFIGURATION && prepared_.spec.mode() == v1::MODE_JOINT) {
    return absl::FailedPreconditionError(
        "population: a joint-mode experiment asks every pair as POPULATION_CONTROLLERS (pair i is motion "
        "sequence i with controller i)");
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
