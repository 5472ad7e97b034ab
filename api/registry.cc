#include "api/registry.h"

#include <cmath>
#include <future>
#include <limits>
#include <set>

#include "absl/strings/str_cat.h"
#include "model/builtin_robots.h"
#include "sim/params.h"

namespace coevo::api {
namespace {

constexpr int kAll = std::numeric_limits<int>::max();
constexpr char kServerClient[] = "\x01server-run";  // the lease holder of a server-driven Run

bool Terminal(v1::ExperimentState s) {
  return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED;
}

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

struct Registry::Live : Journal {
  Live(Registry* registry, const std::string& id) : Journal(id), registry(registry) {}
  Registry* registry;
  std::condition_variable changed;    // a tell, a state change: watchers and drivers wake up
  StoredExperiment stored;
  PreparedExperiment prepared;
  std::unique_ptr<opt::Coevolution> run;
  std::unique_ptr<eval::Evaluator> evaluator;  // created on first use
  LeasePool pool;  // asked from the co-evolution, not yet told
  struct Told {
    double distance_cm;
    bool failed;
    std::uint64_t ticket;  // the commit that records it
  };
  std::unordered_map<std::uint64_t, Told> told;  // every applied tell, for idempotency
  std::int64_t seq = 0;                          // the last applied tell
  struct Waiter {  // an asynchronous tell, answered once its ticket is durable or lost
    Applied applied;
    TellDone done;
  };
  std::vector<Waiter> waiters;
  bool stale = false;  // a failed commit could not be undone yet: refuse everything until it is
  bool deleted = false;
  bool driving = false;
  std::thread driver;

 protected:
  std::vector<std::function<void()>> OnCommitted(const absl::Status& status) override {
    return registry->CommittedLocked(*this, status);
  }
};

Registry::Registry(ExperimentStore* store, const ServerOptions& options)
    : store_(store),
      options_(options),
      evaluations_({options.threads, options.engine_workers, options.max_pairs_per_request, options.limits,
                    options.evaluators}),
      commit_log_(store) {}

Registry::~Registry() {
  Shutdown();
  std::vector<std::shared_ptr<Live>> all;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, e] : experiments_) all.push_back(e);
  }
  for (auto& e : all) {
    if (e->driver.joinable()) e->driver.join();
  }
  // The commit log goes last (a member destroyed first): the drivers and any tell still in
  // flight wait for it.
}

void Registry::Shutdown() {
  shutting_down_.store(true);
  evaluations_.Shutdown();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [id, e] : experiments_) e->changed.notify_all();
}

absl::StatusOr<std::unique_ptr<Registry>> Registry::Open(ExperimentStore* store, const ServerOptions& options) {
  if (!options.evaluators) return absl::InvalidArgumentError("evaluators: no evaluator factory given");
  std::unique_ptr<Registry> registry(new Registry(store, options));
  auto stored = store->LoadAll();
  if (!stored.ok()) return stored.status();
  std::vector<std::shared_ptr<Live>> to_drive;
  for (auto& s : *stored) {
    auto live = registry->Load(std::move(s));
    if (!live.ok()) return live.status();
    registry->experiments_[(*live)->stored.id] = *live;
    if ((*live)->stored.server_driven && !Terminal((*live)->stored.state)) to_drive.push_back(*live);
  }
  for (auto& e : to_drive) {
    std::lock_guard<std::mutex> lock(e->mu);
    e->driving = true;
    e->driver = std::thread(&Registry::Drive, registry.get(), e);
  }
  return registry;
}

// Rebuilds an experiment from its record: the last checkpoint, then every tell after it, replayed
// in the order it was acknowledged.
absl::StatusOr<std::shared_ptr<Registry::Live>> Registry::Load(StoredExperiment stored) {
  auto e = std::make_shared<Live>(this, stored.id);
  auto prepared = PrepareExperiment(stored.spec, options_.limits);
  if (!prepared.ok()) {
    return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": stored spec no longer valid: ",
                                            prepared.status().message()));
  }
  e->prepared = *std::move(prepared);
  auto run = opt::Coevolution::Create(e->prepared.options);
  if (!run.ok()) return run.status();
  e->run = *std::move(run);
  std::int64_t after = 0;
  if (stored.checkpoint) {
    if (auto s = e->run->RestoreState(stored.checkpoint->state); !s.ok()) {
      return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": checkpoint: ", s.message()));
    }
    after = stored.checkpoint->after_seq;
  }
  auto tells = store_->LoadTells(stored.id, 0);
  if (!tells.ok()) return tells.status();
  for (const auto& t : *tells) {
    e->told[t.pair_id] = {t.evaluation.distance_cm(), t.evaluation.failed(), 0};
    e->seq = t.seq;
    if (t.seq <= after) continue;
    (void)e->run->AskPairs(kAll);
    if (auto s = e->run->TellPairs({opt::PairResult{t.pair_id, t.evaluation}}); !s.ok()) {
      return absl::DataLossError(absl::StrCat("experiment ", stored.id, ": tell ", t.seq, " does not replay: ",
                                              s.message()));
    }
  }
  e->stored = std::move(stored);
  if (Terminal(e->stored.state)) {
    if (e->run->running()) e->run->Cancel();  // CANCELLED or FAILED: nothing more is handed out
    return e;
  }
  for (const auto& c : e->run->PendingPairs()) e->pool.Add(c);
  PullLocked(*e);
  return e;
}

absl::StatusOr<std::shared_ptr<Registry::Live>> Registry::Find(const std::string& id) {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = experiments_.find(id);
  if (it == experiments_.end()) {
    return absl::NotFoundError(absl::StrCat("experiment_id: no experiment '", id, "'"));
  }
  return it->second;
}

void Registry::PullLocked(Live& e) {
  if (!e.run->running()) return;
  for (auto& c : e.run->AskPairs(kAll)) e.pool.Add(std::move(c));
}

v1::Experiment Registry::SnapshotLocked(const Live& e, bool include_history) const {
  v1::Experiment x;
  x.set_id(e.stored.id);
  *x.mutable_spec() = e.stored.spec;
  x.set_state(e.stored.state);
  x.set_status_message(e.stored.status_message);
  x.set_generation(e.run->generation());
  x.set_evaluations(e.run->evaluations());
  x.set_best_distance_cm(e.run->best_pair() ? e.run->best_pair()->evaluation.distance_cm() : 0.0);
  if (include_history) {
    for (const auto& row : e.run->history()) *x.add_history() = opt::ToProto(row);
  }
  return x;
}

std::uint64_t Registry::EnqueueLocked(Live& e, std::vector<StoredTell> records, std::optional<Checkpoint> checkpoint) {
  return e.Enqueue({std::move(records), std::move(checkpoint), e.stored.state, e.stored.status_message,
                    e.stored.server_driven});
}

std::vector<std::function<void()>> Registry::CommittedLocked(Live& e, const absl::Status& status) {
  if (!status.ok()) {
    // Nothing of the batch, nor of what was applied after it, is acknowledged: go back to what
    // the store holds.
    try {
      if (!e.deleted) (void)ReloadLocked(e);
    } catch (const std::exception&) {
      // Still stale: the next call that finds it (FreshLocked) reloads it.
    }
  }
  e.changed.notify_all();
  // Answer the tells whose fate is known, once the lock is released.
  std::vector<std::function<void()>> answers;
  std::vector<Live::Waiter> still;
  for (auto& w : e.waiters) {
    if (e.Settled(w.applied.ticket)) {
      absl::StatusOr<v1::TellResponse> response;
      try {
        response = AnswerLocked(e, w.applied);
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
  e.waiters.swap(still);
  return answers;
}

absl::Status Registry::CommitStateLocked(Live& e, std::unique_lock<std::mutex>& lock) {
  return commit_log_.Await(e, lock, EnqueueLocked(e, {}, std::nullopt));
}

bool Registry::ReloadLocked(Live& e) {
  e.stale = true;  // until the store has been read back
  auto all = store_->LoadAll();
  if (!all.ok()) return false;
  for (auto& stored : *all) {
    if (stored.id != e.stored.id) continue;
    auto fresh = Load(std::move(stored));
    if (!fresh.ok()) return false;
    Live& f = **fresh;
    e.stored = f.stored;
    e.run = std::move(f.run);
    e.pool = std::move(f.pool);
    e.told = std::move(f.told);
    e.seq = f.seq;
    e.stale = false;
    return true;
  }
  return false;
}

absl::Status Registry::FreshLocked(Live& e) {
  if (e.deleted) return absl::NotFoundError(absl::StrCat("experiment_id: experiment ", e.stored.id, " was deleted"));
  if (e.stale && !ReloadLocked(e)) {
    return absl::UnavailableError(
        absl::StrCat("experiment ", e.stored.id, ": the store cannot be read back after a failed commit"));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Experiment> Registry::Create(const v1::ExperimentSpec& spec) {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  auto prepared = PrepareExperiment(spec, options_.limits);
  if (!prepared.ok()) return prepared.status();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    int active = 0;
    for (auto& [id, e] : experiments_) {
      std::lock_guard<std::mutex> el(e->mu);
      active += !Terminal(e->stored.state);
    }
    if (active + creating_ >= options_.max_experiments) {
      return absl::ResourceExhaustedError(absl::StrCat("experiments: ", active + creating_,
                                                       " are created or running, the limit of this server"));
    }
    ++creating_;  // a slot held until the experiment is in experiments_
  }
  auto release = [this] {
    std::lock_guard<std::mutex> lock(mutex_);
    --creating_;
  };
  StoredExperiment stored;
  stored.spec = prepared->spec;
  stored.state = v1::CREATED;
  if (auto s = store_->Create(&stored); !s.ok()) {
    release();
    return s;
  }
  auto live = Load(std::move(stored));
  if (!live.ok()) {
    release();
    return live.status();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  --creating_;
  experiments_[(*live)->stored.id] = *live;
  std::lock_guard<std::mutex> el((*live)->mu);
  return SnapshotLocked(**live, false);
}

absl::StatusOr<v1::Experiment> Registry::Get(const std::string& id, bool include_history) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  std::lock_guard<std::mutex> lock((*e)->mu);
  if (auto s = FreshLocked(**e); !s.ok()) return s;
  return SnapshotLocked(**e, include_history);
}

std::vector<v1::Experiment> Registry::List() {
  std::vector<std::shared_ptr<Live>> all;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, e] : experiments_) all.push_back(e);
  }
  std::vector<std::pair<std::int64_t, v1::Experiment>> snapshots;
  for (auto& e : all) {
    std::lock_guard<std::mutex> lock(e->mu);
    snapshots.emplace_back(e->stored.created, SnapshotLocked(*e, false));
  }
  std::sort(snapshots.begin(), snapshots.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<v1::Experiment> out;
  for (auto& [created, snapshot] : snapshots) out.push_back(std::move(snapshot));
  return out;
}

absl::StatusOr<v1::Experiment> Registry::Cancel(const std::string& id) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  Live& e = **found;
  std::unique_lock<std::mutex> lock(e.mu);
  if (auto s = FreshLocked(e); !s.ok()) return s;
  if (Terminal(e.stored.state)) {
    if (e.stored.state == v1::CANCELLED) return SnapshotLocked(e, false);  // idempotent
    return absl::FailedPreconditionError(
        absl::StrCat("experiment_id: experiment ", id, " is already ", StateName(e.stored.state)));
  }
  e.stored.state = v1::CANCELLED;
  e.stored.status_message = "cancelled by a client";
  e.run->Cancel();
  e.pool.Clear();
  e.changed.notify_all();
  if (auto s = CommitStateLocked(e, lock); !s.ok()) return s;
  return SnapshotLocked(e, false);
}

absl::Status Registry::Delete(const std::string& id) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  std::shared_ptr<Live> e = *found;
  std::thread driver;
  {
    std::lock_guard<std::mutex> lock(e->mu);
    if (e->deleted) return absl::NotFoundError(absl::StrCat("experiment_id: no experiment '", id, "'"));
    if (auto s = store_->Delete(id); !s.ok()) return s;
    e->deleted = true;
    e->run->Cancel();
    e->pool.Clear();
    e->changed.notify_all();
    driver.swap(e->driver);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    experiments_.erase(id);
  }
  if (driver.joinable()) driver.join();
  return absl::OkStatus();
}

absl::StatusOr<v1::AskResponse> Registry::Ask(const std::string& id, v1::Population population, int count,
                                             const std::string& client_key) {
  if (count < 1) return absl::InvalidArgumentError("count: must be at least 1");
  if (count > options_.max_pairs_per_request) {
    return absl::ResourceExhaustedError(
        absl::StrCat("count: ", count, " is more than the limit of ", options_.max_pairs_per_request));
  }
  if (population != v1::POPULATION_UNSPECIFIED && population != v1::POPULATION_CONFIGURATION &&
      population != v1::POPULATION_CONTROLLERS) {
    return absl::InvalidArgumentError(absl::StrCat("population: unknown population ", population));
  }
  auto found = Find(id);
  if (!found.ok()) return found.status();
  Live& e = **found;
  std::unique_lock<std::mutex> lock(e.mu);
  if (auto s = FreshLocked(e); !s.ok()) return s;
  if (population == v1::POPULATION_CONFIGURATION && e.prepared.spec.mode() == v1::MODE_CONTROLLERS) {
    return absl::FailedPreconditionError(
        "population: a controllers-mode experiment has no configuration population");
  }
  v1::AskResponse response;
  if (Terminal(e.stored.state)) {  // nothing more to hand out
    response.set_state(e.stored.state);
    return response;
  }
  if (e.stored.state == v1::CREATED) {
    e.stored.state = v1::RUNNING;
    if (auto s = CommitStateLocked(e, lock); !s.ok()) return s;
    if (auto s = FreshLocked(e); !s.ok()) return s;
  }
  const auto now = Clock::now();
  if (!e.pool.ReclaimExpired(now)) PullLocked(e);
  const auto lease = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.lease_s));
  // Anonymous callers each get a key of their own, so that they never share pending pairs.
  const std::string key = client_key.empty() ? absl::StrCat("\x02anonymous-", ++anonymous_) : client_key;
  for (const auto& c : e.pool.Lease(key, count, now, lease, [&](const opt::PairCandidate& c) {
         return population == v1::POPULATION_UNSPECIFIED || c.population == population;
       })) {
    *response.add_tasks() = ToTask(c, options_.lease_s);
  }
  response.set_state(e.stored.state);
  return response;
}

absl::StatusOr<v1::TellResponse> Registry::Tell(const std::string& id, const std::vector<v1::PairFitness>& results) {
  std::promise<absl::StatusOr<v1::TellResponse>> answer;
  auto future = answer.get_future();
  TellAsync(id, results, [&answer](absl::StatusOr<v1::TellResponse> r) { answer.set_value(std::move(r)); });
  return future.get();
}

void Registry::TellAsync(const std::string& id, const std::vector<v1::PairFitness>& results, TellDone done) {
  // `done` is called or handed to the committer exactly once; an exception before that (out of
  // memory) is answered INTERNAL here.
  bool handed = false;
  auto answer = [&](absl::StatusOr<v1::TellResponse> r) {
    handed = true;
    done(std::move(r));
  };
  try {
    if (static_cast<int>(results.size()) > options_.max_pairs_per_request) {
      return answer(absl::ResourceExhaustedError(absl::StrCat(
          "results: ", results.size(), " is more than the limit of ", options_.max_pairs_per_request)));
    }
    auto found = Find(id);
    if (!found.ok()) return answer(found.status());
    Live& e = **found;
    std::unique_lock<std::mutex> lock(e.mu);
    const absl::Status fresh = FreshLocked(e);
    absl::StatusOr<Applied> applied = fresh.ok() ? TellLocked(e, results) : absl::StatusOr<Applied>(fresh);
    if (!applied.ok()) {
      lock.unlock();
      return answer(applied.status());
    }
    if (applied->ticket > 0 && !e.Settled(applied->ticket)) {
      e.waiters.reserve(e.waiters.size() + 1);  // so that the push below cannot throw
      e.waiters.push_back({*applied, std::move(done)});
      handed = true;
      commit_log_.Request(e);
      return;
    }
    // Nothing to wait for (duplicates of durable tells), or a duplicate of a tell already lost.
    absl::StatusOr<v1::TellResponse> response = AnswerLocked(e, *applied);
    lock.unlock();
    answer(std::move(response));
  } catch (const std::exception& ex) {
    if (!handed) done(absl::InternalError(absl::StrCat("internal error: ", ex.what())));
  }
}

absl::StatusOr<Registry::Applied> Registry::TellLocked(Live& e, const std::vector<v1::PairFitness>& results) {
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
    auto told = e.told.find(r.id());
    if (told != e.told.end()) {
      if (told->second.failed != r.failed() || (!r.failed() && told->second.distance_cm != value)) {
        return absl::FailedPreconditionError(absl::StrCat(
            "results[", i, "]: pair ", r.id(), " was already told ",
            told->second.failed ? std::string("failed") : absl::StrCat(told->second.distance_cm), ", not ",
            r.failed() ? std::string("failed") : absl::StrCat(value)));
      }
      wait_for = std::max(wait_for, told->second.ticket);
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
    if (Terminal(e.stored.state)) {
      return absl::FailedPreconditionError(absl::StrCat("experiment_id: experiment ", e.stored.id, " is ",
                                                        StateName(e.stored.state)));
    }
    if (!e.pool.Contains(r.id())) {
      return absl::NotFoundError(absl::StrCat("results[", i, "].id: no pending pair ", r.id(), " in experiment ",
                                              e.stored.id));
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
  auto ticket = ApplyLocked(e, std::move(apply), wait_for);
  if (!ticket.ok()) return ticket.status();
  applied.ticket = *ticket;
  return applied;
}

absl::StatusOr<std::uint64_t> Registry::ApplyLocked(Live& e, std::vector<opt::PairResult> fresh,
                                                   std::uint64_t wait_for) {
  std::uint64_t ticket = wait_for;
  if (!fresh.empty()) {
    const int generation_before = e.run->generation();
    if (auto s = e.run->TellPairs(fresh); !s.ok()) return s;
    std::vector<StoredTell> records;
    for (const auto& r : fresh) {
      records.push_back({++e.seq, r.id, r.evaluation});
      e.pool.Remove(r.id);
    }
    if (!e.run->running()) {
      e.stored.state = StateFor(e.run->stop_reason());
      e.stored.status_message = e.run->stop_message();
      e.pool.Clear();
    } else if (e.stored.state == v1::CREATED) {
      e.stored.state = v1::RUNNING;
    }
    // A checkpoint at every generation boundary, so that a restart replays one generation at most.
    std::optional<Checkpoint> checkpoint;
    if (e.run->generation() != generation_before || !e.run->running()) {
      checkpoint = Checkpoint{e.seq, e.run->SaveState()};
    }
    ticket = EnqueueLocked(e, std::move(records), std::move(checkpoint));
    for (const auto& r : fresh) e.told[r.id] = {r.evaluation.distance_cm(), r.evaluation.failed(), ticket};
    PullLocked(e);
  }
  return ticket;
}

absl::StatusOr<v1::TellResponse> Registry::AnswerLocked(const Live& e, const Applied& applied) const {
  if (e.Lost(applied.ticket)) return e.failure();
  v1::TellResponse response;
  response.set_accepted(applied.accepted);
  response.set_duplicates(applied.duplicates);
  *response.mutable_experiment() = SnapshotLocked(e, false);
  return response;
}

absl::StatusOr<eval::Evaluator*> Registry::EvaluatorLocked(Live& e) {
  if (!e.evaluator) {
    eval::EvaluatorOptions options;
    options.max_threads = options_.threads;
    options.stop = &shutting_down_;  // a server-driven batch stops at shutdown (never acknowledged)
    auto evaluator = eval::MakeEvaluator(options_.evaluators, e.prepared.robot, e.prepared.spec.physics(), options);
    if (!evaluator.ok()) return evaluator.status();
    e.evaluator = *std::move(evaluator);
  }
  return e.evaluator.get();
}

absl::StatusOr<std::vector<v1::Evaluation>> Registry::Evaluate(const v1::EvaluateRequest& request,
                                                              const EvaluationService::Cancelled& cancelled) {
  if (auto s = evaluations_.CheckCount(request); !s.ok()) return s;
  if (request.experiment_id().empty()) return evaluations_.Evaluate(request, cancelled);
  auto found = Find(request.experiment_id());
  if (!found.ok()) return found.status();
  // The experiment's robot and physics, copied: no lock held while simulating.
  model::Robot robot;
  v1::SimulationParams physics;
  {
    std::lock_guard<std::mutex> lock((*found)->mu);
    robot = (*found)->prepared.robot;
    physics = (*found)->prepared.spec.physics();
  }
  return evaluations_.Evaluate(request, robot, physics, cancelled);
}

absl::StatusOr<v1::GetBestResponse> Registry::GetBest(const std::string& id) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  std::lock_guard<std::mutex> lock((*found)->mu);
  if (auto s = FreshLocked(**found); !s.ok()) return s;
  v1::GetBestResponse response;
  if (const auto& best = (*found)->run->best_pair()) {
    auto* b = response.mutable_best();
    b->set_id(best->id);
    b->set_generation(best->generation);
    *b->mutable_pair() = best->pair;
    *b->mutable_evaluation() = best->evaluation;
  }
  return response;
}

absl::Status Registry::StartRun(const std::string& id) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  std::shared_ptr<Live> e = *found;
  std::unique_lock<std::mutex> lock(e->mu);
  if (Terminal(e->stored.state)) return absl::OkStatus();  // Watch reports the end
  if (e->driving) return absl::OkStatus();
  e->stored.server_driven = true;
  if (e->stored.state == v1::CREATED) e->stored.state = v1::RUNNING;
  if (auto s = CommitStateLocked(*e, lock); !s.ok()) return s;
  // The lock was released while committing: the experiment may have been deleted, or a driver
  // started, meanwhile.
  if (auto s = FreshLocked(*e); !s.ok()) return s;
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  if (e->driving || Terminal(e->stored.state)) return absl::OkStatus();
  e->driving = true;
  if (e->driver.joinable()) e->driver.join();
  e->driver = std::thread(&Registry::Drive, this, e);
  return absl::OkStatus();
}

void Registry::FailLocked(Live& e, std::unique_lock<std::mutex>& lock, const std::string& message) {
  e.stored.state = v1::FAILED;
  e.stored.status_message = message;
  e.run->Cancel();
  e.pool.Clear();
  e.changed.notify_all();
  (void)CommitStateLocked(e, lock);
}

// A server-driven run, on a thread of its own: take every free pair, simulate, tell.
void Registry::Drive(std::shared_ptr<Live> e) {
  for (;;) {
    std::vector<opt::PairCandidate> batch;
    eval::Evaluator* evaluator = nullptr;
    {
      std::unique_lock<std::mutex> lock(e->mu);
      if (shutting_down_.load() || e->deleted) break;
      if (!FreshLocked(*e).ok()) {  // the store is failing: try again shortly
        e->changed.wait_for(lock, std::chrono::milliseconds(200));
        continue;
      }
      if (Terminal(e->stored.state) || !e->run->running()) break;
      const auto now = Clock::now();
      if (!e->pool.ReclaimExpired(now)) PullLocked(*e);
      const auto lease = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.lease_s));
      batch = e->pool.Lease(kServerClient, kAll, now, lease, [](const opt::PairCandidate&) { return true; });
      if (batch.empty()) {
        // Clients hold the rest of the generation: wait for their tells or their leases.
        e->changed.wait_for(lock, std::chrono::milliseconds(50));
        continue;
      }
      auto made = EvaluatorLocked(*e);
      if (!made.ok()) {
        FailLocked(*e, lock, std::string(made.status().message()));
        break;
      }
      evaluator = *made;
    }
    absl::StatusOr<std::vector<opt::PairResult>> results = opt::EvaluateCandidates(*evaluator, batch);
    std::unique_lock<std::mutex> lock(e->mu);
    if (shutting_down_.load() || e->deleted) break;
    if (!results.ok()) {
      FailLocked(*e, lock, std::string(results.status().message()));
      break;
    }
    if (e->stale || Terminal(e->stored.state)) continue;  // reloaded or ended meanwhile
    std::vector<opt::PairResult> fresh;
    for (auto& result : *results) {
      // A client may have told some of these meanwhile.
      if (!e->pool.Contains(result.id) || e->told.count(result.id)) continue;
      result.evaluation.clear_params();  // the experiment's physics, stored once in its spec
      fresh.push_back(std::move(result));
    }
    if (!fresh.empty()) {
      absl::StatusOr<std::uint64_t> ticket = ApplyLocked(*e, std::move(fresh), 0);
      absl::Status told = ticket.ok() ? commit_log_.Await(*e, lock, *ticket) : ticket.status();
      if (!told.ok()) {
        lock.unlock();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the store may recover
      }
    }
  }
  std::lock_guard<std::mutex> lock(e->mu);
  e->driving = false;
  e->changed.notify_all();
}

absl::Status Registry::Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& send,
                             const std::function<bool()>& stop) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  std::shared_ptr<Live> e = *found;
  {
    v1::Progress first;
    {
      std::lock_guard<std::mutex> lock(e->mu);
      *first.mutable_experiment() = SnapshotLocked(*e, false);
    }
    if (!send(first)) return absl::OkStatus();
  }
  size_t sent = 0;
  for (;;) {
    std::vector<v1::Progress> out;
    bool done = false;
    {
      std::unique_lock<std::mutex> lock(e->mu);
      if (sent == e->run->history().size() && !Terminal(e->stored.state) && !e->deleted &&
          !shutting_down_.load()) {
        e->changed.wait_for(lock, std::chrono::milliseconds(200));
      }
      // Read the history only now: a reload during the wait may have replaced (and shortened) it.
      const auto& history = e->run->history();
      sent = std::min(sent, history.size());
      for (; sent < history.size(); ++sent) {
        v1::Progress p;
        *p.mutable_row() = opt::ToProto(history[sent]);
        *p.mutable_experiment() = SnapshotLocked(*e, false);
        out.push_back(std::move(p));
      }
      done = Terminal(e->stored.state) || e->deleted;
      if (done) {
        v1::Progress p;
        *p.mutable_experiment() = SnapshotLocked(*e, false);
        p.set_done(true);
        out.push_back(std::move(p));
      }
    }
    for (const auto& p : out) {
      if (!send(p)) return absl::OkStatus();
    }
    if (done) return absl::OkStatus();
    if (stop()) return absl::CancelledError("the watcher went away");
    if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  }
}

}  // namespace coevo::api
