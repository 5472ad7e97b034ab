#include "api/service/registry.h"

#include <malloc.h>

#include <algorithm>
#include <future>
#include <limits>
#include <unordered_set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "api/experiments/experiment_cost.h"

namespace coevo::api {

Registry::Registry(ExperimentStore* store, const ServerOptions& options)
    : store_(store),
      options_(options),
      context_{store, &commit_log_, options.lease_s, options.clock, options.thread_source, options.threads,
               options.limits, options.evaluators, &shutting_down_},
      evaluations_({options.threads, options.engine_workers, options.max_pairs_per_request, options.limits,
                    options.evaluators, options.thread_source}),
      commit_log_(store, options.thread_source) {}

Registry::~Registry() {
  Shutdown();
  for (auto& e : All()) e->JoinDriver();
  // The commit log goes last (a member destroyed first): the drivers and any tell still in
  // flight wait for it.
}

std::vector<std::shared_ptr<Experiment>> Registry::All() {
  absl::MutexLock lock(&mutex_);
  std::vector<std::shared_ptr<Experiment>> all;
  for (auto& [id, e] : experiments_) all.push_back(e);
  return all;
}

void Registry::Shutdown() {
  shutting_down_.store(true);
  evaluations_.Shutdown();
  absl::MutexLock lock(&mutex_);
  for (auto& [id, e] : experiments_) e->Wake();
}

absl::StatusOr<std::unique_ptr<Registry>> Registry::Open(ExperimentStore* store, const ServerOptions& options) {
  if (!options.evaluators) return absl::InvalidArgumentError("evaluators: no evaluator factory given");
  if (options.clock == nullptr) return absl::InvalidArgumentError("clock: no clock given (SteadyClock() in a server)");
  if (options.thread_source == nullptr) {
    return absl::InvalidArgumentError("thread_source: no thread source given (StdThreads() in a server)");
  }
  std::unique_ptr<Registry> registry(new Registry(store, options));
  auto stored = store->LoadAll();
  if (!stored.ok()) return stored.status();
  std::vector<std::shared_ptr<Experiment>> loaded;
  for (auto& s : *stored) {
    const std::string id = s.id;
    auto e = Experiment::Load(std::move(s), &registry->context_);
    if (!e.ok()) return e.status();
    absl::MutexLock lock(&registry->mutex_);
    registry->experiments_[id] = *e;
    loaded.push_back(*e);
  }
  for (auto& e : loaded) e->ResumeRun();  // once every experiment is in the table
  return registry;
}

absl::StatusOr<std::shared_ptr<Experiment>> Registry::Find(const std::string& id) {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  absl::MutexLock lock(&mutex_);
  auto it = experiments_.find(id);
  if (it == experiments_.end()) {
    return absl::NotFoundError(absl::StrCat("experiment_id: no experiment '", id, "'"));
  }
  return it->second;
}

absl::Status Registry::Reserve(const ExperimentCost& cost) {
  Holdings held;
  // The store's size is read before the lock: it may take a moment, and it only grows meanwhile
  // by the commits of experiments already counted below.
  if (options_.max_store_bytes > 0) {
    auto size = store_->SizeBytes();
    if (!size.ok()) return size.status();
    held.store_bytes = *size;
  }
  // What the experiments hold now, read with no registry lock held: each answer waits for its
  // experiment's own lock, which a large generation may hold a while, and the registry's lock
  // would stop every other experiment's calls meanwhile.
  const std::vector<std::shared_ptr<Experiment>> counted = All();
  for (const auto& e : counted) {
    held.active += e->active();
    held.memory_bytes += e->memory_bytes();
    held.to_come_bytes += e->StoredBytesToCome();
  }
  absl::MutexLock lock(&mutex_);
  // Those created since (the lookups need no experiment lock): counted whole. Those deleted
  // since are still counted, which errs on the safe side.
  std::unordered_set<const Experiment*> seen;
  for (const auto& e : counted) seen.insert(e.get());
  for (auto& [id, e] : experiments_) {
    if (seen.count(e.get())) continue;
    ++held.active;
    held.memory_bytes += e->memory_bytes();
    held.to_come_bytes += e->stored_bytes();
  }
  held.experiments = experiments_.size();
  held.active += creating_.active;
  held.memory_bytes += creating_.memory_bytes;
  held.to_come_bytes += creating_.to_come_bytes;
  const AdmissionLimits limits{options_.max_experiments, options_.max_memory_bytes, options_.max_store_bytes};
  if (auto s = Admit(held, cost, limits); !s.ok()) return s;
  creating_.Reserve(cost);  // held until the experiment is in experiments_ or the Create failed
  return absl::OkStatus();
}

absl::StatusOr<v1::Experiment> Registry::Create(const v1::ExperimentSpec& spec, const std::string& owner) {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  auto prepared = PrepareExperiment(spec, options_.limits);
  if (!prepared.ok()) return prepared.status();
  const ExperimentCost cost = EstimateExperimentCost(prepared->spec);
  if (auto s = Reserve(cost); !s.ok()) return s;
  StoredExperiment stored;
  stored.spec = prepared->spec;
  stored.owner = owner;
  stored.created_unix_s = absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch());  // metadata, never a result
  stored.state = v1::CREATED;
  const absl::Status created = store_->Create(&stored);
  absl::StatusOr<std::shared_ptr<Experiment>> e =
      created.ok() ? Experiment::Load(std::move(stored), &context_) : absl::StatusOr<std::shared_ptr<Experiment>>(created);
  absl::MutexLock lock(&mutex_);
  creating_.Release(cost);
  if (!e.ok()) return e.status();
  experiments_[(*e)->id()] = *e;
  return (*e)->Snapshot(false);
}

absl::StatusOr<v1::Experiment> Registry::Get(const std::string& id, bool include_history) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->Get(include_history);
}

std::vector<Registry::Listed> Registry::List() {
  std::vector<Listed> out;
  for (auto& e : All()) out.push_back({e->created(), e->Snapshot(false)});
  std::sort(out.begin(), out.end(), [](const Listed& a, const Listed& b) { return a.created < b.created; });
  return out;
}

absl::StatusOr<std::string> Registry::Owner(const std::string& id) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->owner();
}

std::size_t Registry::size() {
  absl::MutexLock lock(&mutex_);
  return experiments_.size();
}

absl::StatusOr<v1::Experiment> Registry::Cancel(const std::string& id) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->Cancel();
}

absl::Status Registry::Delete(const std::string& id) {
  auto found = Find(id);
  if (!found.ok()) return found.status();
  std::shared_ptr<Experiment> e = *found;
  if (auto s = e->Delete(); !s.ok()) return s;
  {
    absl::MutexLock lock(&mutex_);
    experiments_.erase(id);
  }
  e->JoinDriver();
  e.reset();
  // Give the freed memory back to the system (glibc keeps freed heap pages for reuse otherwise):
  // a long-lived server's resident memory then follows the experiments it holds.
  ::malloc_trim(0);
  return absl::OkStatus();
}

absl::StatusOr<v1::AskResponse> Registry::Ask(const std::string& id, v1::Population population, int count,
                                             const std::string& client_key, std::size_t max_reply_bytes) {
  if (count < 1) return absl::InvalidArgumentError("count: must be at least 1");
  if (count > options_.max_pairs_per_request) {
    return absl::ResourceExhaustedError(
        absl::StrCat("count: ", count, " is more than the limit of ", options_.max_pairs_per_request));
  }
  if (population != v1::POPULATION_UNSPECIFIED && population != v1::POPULATION_CONFIGURATION &&
      population != v1::POPULATION_CONTROLLERS) {
    return absl::InvalidArgumentError(absl::StrCat("population: unknown population ", population));
  }
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->Ask(population, count, client_key, max_reply_bytes);
}

absl::StatusOr<v1::TellResponse> Registry::Tell(const std::string& id, const std::vector<v1::PairFitness>& results) {
  std::promise<absl::StatusOr<v1::TellResponse>> answer;
  auto future = answer.get_future();
  TellAsync(id, results, [&answer](absl::StatusOr<v1::TellResponse> r) { answer.set_value(std::move(r)); });
  return future.get();
}

void Registry::TellAsync(const std::string& id, const std::vector<v1::PairFitness>& results, TellDone done) {
  // `done` is called or handed to the experiment (which answers exactly once) exactly once; an
  // exception before that (out of memory) is answered INTERNAL here.
  bool handed = false;
  try {
    if (static_cast<int>(results.size()) > options_.max_pairs_per_request) {
      handed = true;
      return done(absl::ResourceExhaustedError(absl::StrCat(
          "results: ", results.size(), " is more than the limit of ", options_.max_pairs_per_request)));
    }
    auto found = Find(id);
    handed = true;
    if (!found.ok()) return done(found.status());
    (*found)->TellAsync(results, std::move(done));
  } catch (const std::exception& ex) {
    if (!handed) done(absl::InternalError(absl::StrCat("internal error: ", ex.what())));
  }
}

absl::StatusOr<std::vector<v1::Evaluation>> Registry::Evaluate(const v1::EvaluateRequest& request,
                                                              const EvaluationService::Cancelled& cancelled) {
  if (auto s = evaluations_.CheckCount(request); !s.ok()) return s;
  if (request.experiment_id().empty()) return evaluations_.Evaluate(request, cancelled);
  auto e = Find(request.experiment_id());
  if (!e.ok()) return e.status();
  // The experiment's robot and physics are the ones simulated: another one sent beside its id
  // would be ignored without a word, and the caller would read distances of physics it did not ask.
  for (const auto& [field, set] : {std::pair<const char*, bool>{"robot", !request.robot().empty()},
                                   {"configuration", request.has_configuration()},
                                   {"physics", request.has_physics()}}) {
    if (set) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": not taken with experiment_id (the experiment's robot and physics are simulated)"));
    }
  }
  // The experiment's robot and physics (fixed for its life): no lock held while simulating.
  return evaluations_.Evaluate(request, (*e)->robot(), (*e)->physics(), cancelled);
}

absl::StatusOr<v1::GetBestResponse> Registry::GetBest(const std::string& id) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->GetBest();
}

namespace {

// A population Propose and GetProposalResults can name.
absl::Status CheckExternalPopulation(v1::Population population, const char* call) {
  if (population == v1::POPULATION_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        absl::StrCat("population: ", call, " needs POPULATION_CONFIGURATION or POPULATION_CONTROLLERS"));
  }
  if (population != v1::POPULATION_CONFIGURATION && population != v1::POPULATION_CONTROLLERS) {
    return absl::InvalidArgumentError(absl::StrCat("population: unknown population ", population));
  }
  return absl::OkStatus();
}

constexpr std::uint32_t kMaxInt = static_cast<std::uint32_t>(std::numeric_limits<int>::max());

}  // namespace

absl::StatusOr<v1::ProposeResponse> Registry::Propose(const v1::ProposeRequest& request) {
  if (auto s = CheckExternalPopulation(request.population(), "Propose"); !s.ok()) return s;
  if (request.genomes_size() > options_.limits.max_population) {
    return absl::ResourceExhaustedError(absl::StrCat("genomes: ", request.genomes_size(),
                                                     " is more than the limit of ", options_.limits.max_population));
  }
  if (request.generation() > kMaxInt) {
    return absl::FailedPreconditionError(absl::StrCat("generation: ", request.generation(), " has not begun"));
  }
  if (request.first_index() > kMaxInt) {
    return absl::InvalidArgumentError(
        absl::StrCat("first_index: ", request.first_index(), " is beyond every generation of this server"));
  }
  auto e = Find(request.experiment_id());
  if (!e.ok()) return e.status();
  return (*e)->Propose(request);
}

absl::StatusOr<v1::GetProposalResultsResponse> Registry::ProposalResults(const v1::GetProposalResultsRequest& request) {
  if (auto s = CheckExternalPopulation(request.population(), "GetProposalResults"); !s.ok()) return s;
  if (request.generation() > kMaxInt) {
    return absl::FailedPreconditionError(absl::StrCat("generation: ", request.generation(), " has not begun"));
  }
  auto e = Find(request.experiment_id());
  if (!e.ok()) return e.status();
  return (*e)->ProposalResults(request.population(), static_cast<int>(request.generation()));
}

absl::Status Registry::StartRun(const std::string& id) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->StartRun();
}

absl::Status Registry::Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& send,
                             const std::function<bool()>& stop, absl::Duration min_interval) {
  auto e = Find(id);
  if (!e.ok()) return e.status();
  return (*e)->Watch(send, stop, min_interval);
}

}  // namespace coevo::api
