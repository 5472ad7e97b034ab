// api::Experiment, its server-driven run (StartRun, the driver thread that takes every free pair,
// simulates and tells, and the evaluator it simulates with) and its watchers (Watch). The rest of
// the class: experiment.cc and experiment_ask_tell.cc.
#include <algorithm>
#include <chrono>
#include <thread>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "api/service/experiment.h"
#include "api/service/experiment_internal.h"

namespace coevo::api {

using experiment_internal::kAll;
using experiment_internal::kServerClient;
using experiment_internal::Lease;
using experiment_internal::Terminal;

absl::Status Experiment::StartRun() {
  absl::MutexLock lock(&mu);
  if (Terminal(stored_.state)) return absl::OkStatus();  // Watch reports the end
  if (driving_) return absl::OkStatus();
  stored_.server_driven = true;
  if (stored_.state == v1::CREATED) stored_.state = v1::RUNNING;
  if (auto s = CommitStateLocked(); !s.ok()) return s;
  // The lock was released while committing: the experiment may have been deleted, or a driver
  // started, meanwhile.
  if (auto s = FreshLocked(); !s.ok()) return s;
  if (shutting_down()) return absl::UnavailableError("the server is shutting down");
  if (driving_ || Terminal(stored_.state)) return absl::OkStatus();
  if (driver_ != nullptr) driver_->Join();  // a driver that ended: it let go of the lock for good
  StartDriverLocked();
  return absl::OkStatus();
}

void Experiment::ResumeRun() {
  absl::MutexLock lock(&mu);
  if (stored_.server_driven && !Terminal(stored_.state)) StartDriverLocked();
}

void Experiment::StartDriverLocked() {
  driving_ = true;
  std::shared_ptr<Experiment> self = std::static_pointer_cast<Experiment>(shared_from_this());
  driver_ = context_->thread_source->Start("coevo-driver", [self] { self->Drive(); });
}

void Experiment::FailLocked(const std::string& message) {
  stored_.state = v1::FAILED;
  stored_.status_message = message;
  run_->Cancel();
  pool_.Clear();
  changed_.SignalAll();
  progressed_.SignalAll();
  (void)CommitStateLocked();
}

void Experiment::Drive() {
  for (;;) {
    std::vector<opt::PairCandidate> batch;
    eval::Evaluator* evaluator = nullptr;
    {
      absl::MutexLock lock(&mu);
      if (shutting_down() || deleted_) break;
      if (!FreshLocked().ok()) {  // the store is failing: try again shortly
        changed_.WaitWithTimeout(&mu, absl::Milliseconds(200));
        continue;
      }
      if (Terminal(stored_.state) || !run_->running()) break;
      const auto now = context_->clock->Now();
      if (!pool_.ReclaimExpired(now)) PullLocked();
      batch = pool_.Lease(kServerClient, kAll, now, Lease(context_->lease_s),
                          [](const opt::PairCandidate&) { return true; });
      if (batch.empty()) {
        // Clients hold the rest of the generation: wait for their tells or their leases.
        changed_.WaitWithTimeout(&mu, absl::Milliseconds(50));
        continue;
      }
      auto made = EvaluatorLocked();
      if (!made.ok()) {
        FailLocked(std::string(made.status().message()));
        break;
      }
      evaluator = *made;
    }
    absl::StatusOr<std::vector<opt::PairResult>> results = opt::EvaluateCandidates(*evaluator, batch);
    bool store_failing = false;
    {
      absl::MutexLock lock(&mu);
      if (shutting_down() || deleted_) break;
      if (!results.ok()) {
        FailLocked(std::string(results.status().message()));
        break;
      }
      if (stale_ || Terminal(stored_.state)) continue;  // reloaded or ended meanwhile
      std::vector<opt::PairResult> fresh;
      for (auto& result : *results) {
        // A client may have told some of these meanwhile.
        if (!pool_.Contains(result.id) || told_.Find(result.id)) continue;
        result.evaluation.clear_params();  // the experiment's physics, stored once in its spec
        fresh.push_back(std::move(result));
      }
      if (!fresh.empty()) {
        absl::StatusOr<std::uint64_t> ticket = ApplyLocked(std::move(fresh), 0);
        absl::Status told = ticket.ok() ? context_->commit_log->Await(*this, *ticket) : ticket.status();
        store_failing = !told.ok();
      }
    }
    if (store_failing) std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the store may recover
  }
  absl::MutexLock lock(&mu);
  driving_ = false;
  changed_.SignalAll();
  progressed_.SignalAll();
}

absl::Status Experiment::Watch(const std::function<bool(const v1::Progress&)>& send,
                               const std::function<bool()>& stop, absl::Duration min_interval) {
  {
    v1::Progress first;
    *first.mutable_experiment() = Snapshot(false);
    if (!send(first)) return absl::OkStatus();
  }
  size_t sent = 0;
  absl::Time next_batch = absl::InfinitePast();
  for (;;) {
    std::vector<v1::Progress> out;
    bool done = false;
    if (min_interval > absl::ZeroDuration()) {
      // Rows made meanwhile wait for the batch. Slept in slices, so that an end or a watcher that
      // went away is seen soon; the server's clock only paces messages, it changes no result.
      for (absl::Duration left = next_batch - absl::Now(); left > absl::ZeroDuration() && !stop() && !shutting_down();
           left = next_batch - absl::Now()) {
        {
          absl::MutexLock lock(&mu);
          if (Terminal(stored_.state) || deleted_) break;
        }
        absl::SleepFor(std::min(left, absl::Milliseconds(50)));
      }
    }
    {
      absl::MutexLock lock(&mu);
      if (sent == run_->history().size() && !Terminal(stored_.state) && !deleted_ && !shutting_down()) {
        progressed_.WaitWithTimeout(&mu, absl::Milliseconds(200));
      }
      // Read the history only now: a reload during the wait may have replaced (and shortened) it.
      const auto& history = run_->history();
      sent = std::min(sent, history.size());
      const bool batched = min_interval > absl::ZeroDuration();
      for (; sent < history.size(); ++sent) {
        v1::Progress p;
        *p.mutable_row() = opt::ToProto(history[sent]);
        if (!batched || sent + 1 == history.size()) *p.mutable_experiment() = SnapshotLocked(false);
        out.push_back(std::move(p));
      }
      if (batched && !out.empty()) next_batch = absl::Now() + min_interval;
      done = Terminal(stored_.state) || deleted_;
      if (done) {
        v1::Progress p;
        *p.mutable_experiment() = SnapshotLocked(false);
        p.set_done(true);
        out.push_back(std::move(p));
      }
    }
    for (const auto& p : out) {
      if (!send(p)) return absl::OkStatus();
    }
    if (done) return absl::OkStatus();
    if (stop()) return absl::CancelledError("the watcher went away");
    if (shutting_down()) return absl::UnavailableError("the server is shutting down");
  }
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

}  // namespace coevo::api
