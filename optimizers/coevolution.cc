#include "optimizers/coevolution.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/random.h"

namespace coevo::opt {
namespace {

constexpr int kConfiguration = 0;
constexpr int kControllers = 1;

v1::Population PopulationOf(int population) {
  return population == kConfiguration ? v1::POPULATION_CONFIGURATION
                                      : v1::POPULATION_CONTROLLERS;
}

int PopulationIndex(v1::Population population) {
  return population == v1::POPULATION_CONFIGURATION ? kConfiguration : kControllers;
}

template <typename Enum>
absl::StatusOr<Enum> ParseName(const std::string& field, const std::string& name,
                               std::initializer_list<Enum> values,
                               std::string (*to_name)(Enum)) {
  std::string known;
  for (Enum value : values) {
    if (to_name(value) == name) return value;
    absl::StrAppend(&known, known.empty() ? "" : ", ", to_name(value));
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": unknown value \"", name, "\"; expected one of ", known));
}

// The configuration population's optimizer options, with the coordinator's seed, population and
// CoordinatedBudget().
ConfigurationGaOptions ConfigurationGaOptionsOf(const CoevolutionOptions& options) {
  ConfigurationGaOptions o = options.configuration;
  o.seed = options.seed;
  o.budget = CoordinatedBudget();
  o.population = v1::POPULATION_CONFIGURATION;
  o.draw_anew = options.configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_RANDOM;
  return o;
}
ExternalOptions ExternalConfigurationOptions(const CoevolutionOptions& options) {
  ExternalOptions o = options.external_configurations;
  o.seed = options.seed;
  o.budget = CoordinatedBudget();
  o.population = v1::POPULATION_CONFIGURATION;
  return o;
}

absl::Status ValidateConfigurationOptimizer(const CoevolutionOptions& options) {
  switch (options.configuration_optimizer) {
    case v1::CONFIGURATION_OPTIMIZER_GA:
    case v1::CONFIGURATION_OPTIMIZER_RANDOM: return ConfigurationGaOptionsOf(options).Validate();
    case v1::CONFIGURATION_OPTIMIZER_EXTERNAL: return ExternalConfigurationOptions(options).Validate();
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("configuration_optimizer: unknown value ", static_cast<int>(options.configuration_optimizer)));
  }
}

}  // namespace

std::string ModeName(CoevolutionMode mode) {
  return mode == CoevolutionMode::kControllers ? "controllers" : "coevolution";
}
std::string CollaboratorPolicyName(CollaboratorPolicy policy) {
  switch (policy) {
    case CollaboratorPolicy::kRandom: return "random";
    case CollaboratorPolicy::kBest: return "best";
    case CollaboratorPolicy::kBestAndRandom: return "best_and_random";
  }
  return "?";
}
std::string CreditPolicyName(CreditPolicy credit) {
  return credit == CreditPolicy::kMax ? "max" : "mean";
}
absl::StatusOr<CoevolutionMode> ParseMode(const std::string& name) {
  return ParseName<CoevolutionMode>(
      "mode", name, {CoevolutionMode::kControllers, CoevolutionMode::kCoevolution}, &ModeName);
}
absl::StatusOr<CollaboratorPolicy> ParseCollaboratorPolicy(const std::string& name) {
  return ParseName<CollaboratorPolicy>(
      "collaborators", name,
      {CollaboratorPolicy::kRandom, CollaboratorPolicy::kBest, CollaboratorPolicy::kBestAndRandom},
      &CollaboratorPolicyName);
}
absl::StatusOr<CreditPolicy> ParseCreditPolicy(const std::string& name) {
  return ParseName<CreditPolicy>("credit", name, {CreditPolicy::kMax, CreditPolicy::kMean},
                                 &CreditPolicyName);
}

absl::Status CoevolutionOptions::Validate() const {
  if (!seed.has_value()) return absl::InvalidArgumentError("seed: required");
  if (absl::Status status = budget.Validate(); !status.ok()) return status;
  if (mode == CoevolutionMode::kCoevolution) {
    if (absl::Status status = ValidateConfigurationOptimizer(*this); !status.ok()) return status;
  } else if (configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_EXTERNAL ||
             configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_RANDOM) {
    return absl::InvalidArgumentError(absl::StrCat(
        "configuration_optimizer: ", v1::ConfigurationOptimizer_Name(configuration_optimizer),
        " needs MODE_COEVOLUTION (a controllers-mode experiment has no configuration population)"));
  }
  auto controllers = FindControllerOptimizer(controller_optimizer);
  if (!controllers.ok()) return controllers.status();
  return (*controllers)->validate(*this);
}

absl::StatusOr<std::unique_ptr<Coevolution>> Coevolution::Create(
    const CoevolutionOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  std::unique_ptr<Coevolution> c(new Coevolution(options));
  if (options.mode == CoevolutionMode::kCoevolution) {
    if (options.configuration_optimizer == v1::CONFIGURATION_OPTIMIZER_EXTERNAL) {
      absl::StatusOr<std::unique_ptr<ExternalOptimizer>> external =
          ExternalOptimizer::Create(ExternalConfigurationOptions(options));
      if (!external.ok()) return external.status();
      c->optimizers_[kConfiguration] = *std::move(external);
    } else {
      absl::StatusOr<std::unique_ptr<ConfigurationGa>> ga = ConfigurationGa::Create(ConfigurationGaOptionsOf(options));
      if (!ga.ok()) return ga.status();
      c->optimizers_[kConfiguration] = *std::move(ga);
    }
  }
  absl::StatusOr<std::unique_ptr<Optimizer>> controllers =
      (*FindControllerOptimizer(options.controller_optimizer))->create(options);  // validated above
  if (!controllers.ok()) return controllers.status();
  c->optimizers_[kControllers] = *std::move(controllers);
  for (int p : {kConfiguration, kControllers}) {
    c->external_[p] = dynamic_cast<ExternalOptimizer*>(c->optimizers_[p].get());
  }
  c->StartGeneration(0);
  return c;
}

Coevolution::Coevolution(const CoevolutionOptions& options) : options_(options), ledger_(options.budget) {}

int Coevolution::collaborators_per_individual() const {
  if (options_.mode == CoevolutionMode::kControllers) return 1;
  return options_.collaborators == CollaboratorPolicy::kBestAndRandom ? 2 : 1;
}

void Coevolution::StartGeneration(int generation) {
  ledger_.StartGeneration(generation, tasks_.size());
  tasks_.clear();
  ask_from_ = 0;
  open_from_ = 0;
  skips_stale_ = true;
  pull_needed_[kConfiguration] = pull_needed_[kControllers] = true;
  const int c = collaborators_per_individual();
  for (int p : {kControllers, kConfiguration}) {  // controllers' pairs first
    members_[p].clear();
    if (!present(p)) continue;
    const int size = optimizers_[p]->generation_size();
    members_[p].assign(size, Member{});
    for (int i = 0; i < size; ++i) {
      for (int k = 0; k < c; ++k) {
        Task task;
        task.id = ledger_.first_id() + tasks_.size();
        task.population = p;
        task.index = i;
        task.k = k;
        if (options_.mode == CoevolutionMode::kControllers) {
          task.partner = v1::CoevolutionTask::PARTNER_NONE;
        } else {
          const bool wants_best =
              options_.collaborators == CollaboratorPolicy::kBest ||
              (options_.collaborators == CollaboratorPolicy::kBestAndRandom && k == 0);
          task.partner = wants_best && previous_best_[1 - p].has_value()
                             ? v1::CoevolutionTask::PARTNER_PREVIOUS_BEST
                             : v1::CoevolutionTask::PARTNER_RANDOM;
        }
        tasks_.push_back(std::move(task));
      }
    }
  }
}

void Coevolution::PullMembers() {
  for (int p : {kConfiguration, kControllers}) {
    if (!present(p)) continue;
    Optimizer& optimizer = *optimizers_[p];
    if (!pull_needed_[p] || !optimizer.running() || optimizer.generation() != ledger_.generation()) continue;
    pull_needed_[p] = false;
    skips_stale_ = true;
    for (Candidate& candidate : optimizer.Ask(std::numeric_limits<int>::max())) {
      members_[p][candidate.index].candidate = std::move(candidate);
    }
  }
}

bool Coevolution::MemberSkipped(int population, int index) const {
  if (members_[population][index].candidate.has_value()) return false;
  const Optimizer& optimizer = *optimizers_[population];
  return !optimizer.running() || optimizer.generation() > ledger_.generation();
}

bool Coevolution::PoolComplete(int population) const {
  for (int i = 0; i < static_cast<int>(members_[population].size()); ++i) {
    if (!members_[population][i].candidate.has_value() && !MemberSkipped(population, i)) {
      return false;
    }
  }
  return true;
}

std::vector<int> Coevolution::Pool(int population) const {
  std::vector<int> pool;
  for (int i = 0; i < static_cast<int>(members_[population].size()); ++i) {
    if (members_[population][i].candidate.has_value()) pool.push_back(i);
  }
  return pool;
}

bool Coevolution::Resolve(Task& task) {
  const Member& primary = members_[task.population][task.index];
  if (!primary.candidate.has_value()) return false;
  const int other = 1 - task.population;
  const v1::Genome* partner = nullptr;
  switch (task.partner) {
    case v1::CoevolutionTask::PARTNER_NONE:
      break;
    case v1::CoevolutionTask::PARTNER_PREVIOUS_BEST:
      partner = &*previous_best_[other];
      break;
    case v1::CoevolutionTask::PARTNER_RANDOM: {
      if (!PoolComplete(other)) return false;
      const std::vector<int> pool = Pool(other);
      if (pool.empty()) return false;  // MarkSkipped skips it
      model::Rng rng(model::DeriveSeed(
          {*options_.seed, static_cast<std::uint64_t>(PopulationOf(task.population)),
           static_cast<std::uint64_t>(ledger_.generation()), static_cast<std::uint64_t>(task.index),
           kStreamCollaborator + static_cast<std::uint64_t>(task.k)}));
      task.partner_index = pool[rng.UniformInt(0, static_cast<int>(pool.size()) - 1)];
      partner = &members_[other][task.partner_index].candidate->genome;
      break;
    }
    default:
      return false;
  }
  const v1::Genome& own = primary.candidate->genome;
  task.pair.Clear();
  if (task.population == kControllers) {
    *task.pair.mutable_controller() = own.controller();
    *task.pair.mutable_motions() = partner != nullptr ? partner->motions() : v1::MotionSequence();
  } else {
    *task.pair.mutable_motions() = own.motions();
    *task.pair.mutable_controller() = partner->controller();
  }
  return true;
}

PairCandidate Coevolution::MakePairCandidate(const Task& task) const {
  PairCandidate out;
  out.id = task.id;
  out.generation = ledger_.generation();
  out.population = PopulationOf(task.population);
  out.index = task.index;
  out.pair = task.pair;
  return out;
}

std::vector<PairCandidate> Coevolution::AskPairs(int max_count) {
  std::vector<PairCandidate> out;
  if (!running() || max_count <= 0) return out;
  Progress();
  const int total = static_cast<int>(tasks_.size());
  const int askable = ledger_.Askable(static_cast<std::size_t>(total));
  while (ask_from_ < tasks_.size() && (tasks_[ask_from_].asked || tasks_[ask_from_].skipped)) ++ask_from_;
  for (int t = static_cast<int>(ask_from_); t < askable && static_cast<int>(out.size()) < max_count && running();
       ++t) {
    Task& task = tasks_[t];
    if (task.asked || task.skipped) continue;
    if (!Resolve(task)) continue;
    task.asked = true;
    out.push_back(MakePairCandidate(task));
  }
  if (!out.empty()) ledger_.NoteAsked();
  return out;
}

std::vector<PairCandidate> Coevolution::PendingPairs() const {
  std::vector<PairCandidate> out;
  if (!running()) return out;
  for (const Task& task : tasks_) {
    if (task.asked && !task.told) out.push_back(MakePairCandidate(task));
  }
  return out;
}

absl::Status Coevolution::ValidateTell(absl::Span<const PairResult> results) const {
  if (absl::Status s = ledger_.CheckTellsAccepted("the run", "pair"); !s.ok()) return s;
  std::vector<std::uint64_t> ids;
  for (const PairResult& r : results) ids.push_back(r.id);
  if (auto s = CheckTellIds(ids, ledger_.first_id(), tasks_.size(), "pair", [&](std::size_t t) { return tasks_[t].asked; },
                            [&](std::size_t t) { return tasks_[t].told; });
      !s.ok()) {
    return s;
  }
  for (std::size_t i = 0; i < results.size(); ++i) {
    const PairResult& r = results[i];
    if (!r.evaluation.failed() && !std::isfinite(r.evaluation.distance_cm())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "results[", i, "].evaluation.distance_cm: ", r.evaluation.distance_cm(),
          " is not finite; tell a failed evaluation with failed = true"));
    }
  }
  return absl::OkStatus();
}

absl::Status Coevolution::TellPairs(absl::Span<const PairResult> results) {
  if (absl::Status status = ValidateTell(results); !status.ok()) return status;
  settled_ = false;
  for (const PairResult& r : results) {
    Task& task = tasks_[r.id - ledger_.first_id()];
    task.told = true;
    task.evaluation = r.evaluation;
    ledger_.CountTold();
    const double distance = r.evaluation.distance_cm();
    if (!r.evaluation.failed() &&
        (!best_pair_ || distance > best_pair_->evaluation.distance_cm() ||
         (distance == best_pair_->evaluation.distance_cm() && task.id < best_pair_->id))) {
      best_pair_ = BestPair{task.id, ledger_.generation(), task.pair, r.evaluation};
    }
  }
  Progress();
  return absl::OkStatus();
}

std::vector<std::optional<double>> Coevolution::Credits(int population, bool own_pairs_only) const {
  struct Acc {
    int count = 0;
    double best = 0, sum = 0;
  };
  std::vector<Acc> acc(members_[population].size());
  for (const Task& task : tasks_) {  // in pair order, so that the mean is order-independent
    if (!task.told || task.evaluation.failed()) continue;
    int index = -1;
    if (task.population == population) {
      index = task.index;
    } else if (!own_pairs_only && task.partner == v1::CoevolutionTask::PARTNER_RANDOM) {
      index = task.partner_index;
    }
    if (index < 0 || index >= static_cast<int>(acc.size())) continue;
    Acc& a = acc[index];
    const double d = task.evaluation.distance_cm();
    a.best = a.count == 0 ? d : std::max(a.best, d);
    a.sum += d;
    ++a.count;
  }
  std::vector<std::optional<double>> out(acc.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    if (acc[i].count == 0) continue;
    out[i] = options_.credit == CreditPolicy::kMax ? acc[i].best : acc[i].sum / acc[i].count;
  }
  return out;
}

std::optional<double> Coevolution::Credit(int population, int index, bool own_pairs_only) const {
  return Credits(population, own_pairs_only)[index];
}

std::optional<double> Coevolution::CreditOf(v1::Population population, int index) const {
  const int p = PopulationIndex(population);
  if (!present(p) || index < 0 || index >= static_cast<int>(members_[p].size())) {
    return std::nullopt;
  }
  return Credit(p, index, optimizers_[p]->sequential());
}

void Coevolution::TellSequentialMembers() {
  for (int p : {kConfiguration, kControllers}) {
    if (!present(p)) continue;
    Optimizer& optimizer = *optimizers_[p];
    if (!optimizer.sequential() || !optimizer.running() ||
        optimizer.generation() != ledger_.generation()) {
      continue;
    }
    // An individual is ready when each of its own pairs is told or skipped.
    std::vector<bool> ready(members_[p].size(), true);
    for (const Task& task : tasks_) {
      if (task.population == p && !task.told && !task.skipped) ready[task.index] = false;
    }
    std::vector<Result> results;
    std::vector<std::optional<double>> credits;  // computed once a member is ready
    for (int i = 0; i < static_cast<int>(members_[p].size()); ++i) {
      Member& member = members_[p][i];
      if (!member.candidate.has_value() || member.told || !ready[i]) continue;
      if (credits.empty()) credits = Credits(p, /*own_pairs_only=*/true);
      const std::optional<double> credit = credits[i];
      results.push_back(Result{member.candidate->id, credit.value_or(0.0), !credit.has_value()});
      member.told = true;
    }
    if (results.empty()) continue;
    pull_needed_[p] = true;
    skips_stale_ = true;
    if (absl::Status status = optimizer.Tell(results); !status.ok()) {
      Stop(v1::STOP_REASON_ERROR, absl::StrCat(PopulationName(PopulationOf(p)),
                                               " optimizer refused a result: ", status.message()));
      return;
    }
  }
}

void Coevolution::MarkSkipped() {
  if (!skips_stale_) return;
  skips_stale_ = false;
  for (Task& task : tasks_) {
    if (task.asked || task.skipped) continue;
    if (MemberSkipped(task.population, task.index)) {
      task.skipped = true;
    } else if (task.partner == v1::CoevolutionTask::PARTNER_RANDOM &&
               PoolComplete(1 - task.population) && Pool(1 - task.population).empty()) {
      task.skipped = true;
    }
  }
}

void Coevolution::Progress() {
  if (settled_) return;
  settled_ = true;  // this call handles every change up to now, and the ones it makes itself
  while (running()) {
    PullMembers();
    TellSequentialMembers();
    if (!running()) return;
    PullMembers();  // a sequential optimizer may have proposed new points
    MarkSkipped();
    if (ledger_.EvaluationBudgetSpent()) {
      CloseGeneration();
      Stop(v1::STOP_REASON_EVALUATION_BUDGET, ledger_.EvaluationBudgetMessage());
      return;
    }
    while (open_from_ < tasks_.size() && (tasks_[open_from_].told || tasks_[open_from_].skipped)) ++open_from_;
    if (open_from_ < tasks_.size()) return;
    FinishGeneration();
  }
}

void Coevolution::FinishGeneration() {
  // The generational optimizers get their credits now that every pair is in.
  for (int p : {kConfiguration, kControllers}) {
    if (!present(p)) continue;
    Optimizer& optimizer = *optimizers_[p];
    if (optimizer.sequential() || !optimizer.running() ||
        optimizer.generation() != ledger_.generation()) {
      continue;
    }
    std::vector<Result> results;
    const std::vector<std::optional<double>> credits = Credits(p, /*own_pairs_only=*/false);
    for (int i = 0; i < static_cast<int>(members_[p].size()); ++i) {
      Member& member = members_[p][i];
      if (!member.candidate.has_value() || member.told) continue;
      const std::optional<double> credit = credits[i];
      results.push_back(Result{member.candidate->id, credit.value_or(0.0), !credit.has_value()});
      member.told = true;
    }
    pull_needed_[p] = true;
    if (absl::Status status = optimizer.Tell(results); !status.ok()) {
      Stop(v1::STOP_REASON_ERROR, absl::StrCat(PopulationName(PopulationOf(p)),
                                               " optimizer refused a result: ", status.message()));
      return;
    }
  }
  CloseGeneration();
  if (ledger_.LastGeneration()) {
    Stop(v1::STOP_REASON_GENERATION_BUDGET, ledger_.GenerationBudgetMessage());
    return;
  }
  for (int p : {kConfiguration, kControllers}) {
    if (present(p) && !optimizers_[p]->running()) {
      Stop(optimizers_[p]->stop_reason(), absl::StrCat(PopulationName(PopulationOf(p)), ": ",
                                                       optimizers_[p]->stop_message()));
      return;
    }
  }
  StartGeneration(ledger_.generation() + 1);
}

void Coevolution::CloseGeneration() {
  for (int p : {kConfiguration, kControllers}) {
    if (!present(p)) continue;
    const bool own_pairs_only = optimizers_[p]->sequential();
    // Individuals with at least one told pair (all of them, unless the budget cut the generation).
    std::vector<bool> evaluated(members_[p].size(), false);
    for (const Task& task : tasks_) {
      if (!task.told) continue;
      if (task.population == p) evaluated[task.index] = true;
      if (!own_pairs_only && task.population != p &&
          task.partner == v1::CoevolutionTask::PARTNER_RANDOM) {
        evaluated[task.partner_index] = true;
      }
    }
    std::vector<double> fitness;
    std::vector<bool> failed;
    int best_index = -1;
    double best = 0;
    const std::vector<std::optional<double>> credits = Credits(p, own_pairs_only);
    for (int i = 0; i < static_cast<int>(members_[p].size()); ++i) {
      if (!evaluated[i]) continue;
      const std::optional<double> credit = credits[i];
      fitness.push_back(credit.value_or(0.0));
      failed.push_back(!credit.has_value());
      if (credit.has_value() && (best_index < 0 || *credit > best)) {
        best_index = i;
        best = *credit;
      }
    }
    if (best_index >= 0) previous_best_[p] = members_[p][best_index].candidate->genome;
    ledger_.Record(PopulationOf(p), p, fitness, failed);  // none evaluated: no row
  }
}

void Coevolution::Stop(v1::StopReason reason, std::string message) {
  if (!ledger_.Stop(reason, std::move(message))) return;
  for (auto& optimizer : optimizers_) {
    if (optimizer != nullptr) optimizer->Cancel();  // NLopt's threads end here
  }
}

void Coevolution::Cancel() { Stop(v1::STOP_REASON_CANCELLED, "cancelled"); }

absl::StatusOr<std::vector<PairResult>> EvaluateCandidates(eval::Evaluator& evaluator,
                                                           absl::Span<const PairCandidate> batch) {
  std::vector<v1::EvaluationPair> pairs;
  pairs.reserve(batch.size());
  for (const PairCandidate& c : batch) pairs.push_back(c.pair);
  absl::StatusOr<std::vector<v1::Evaluation>> evaluations;
  try {
    evaluations = evaluator.Evaluate(pairs);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("the evaluator threw: ", e.what()));
  } catch (...) {
    return absl::InternalError("the evaluator threw a non-standard exception");
  }
  if (!evaluations.ok()) return evaluations.status();
  if (evaluations->size() != pairs.size()) {
    return absl::InternalError(absl::StrCat("the evaluator returned ", evaluations->size(), " evaluations for ",
                                            pairs.size(), " pairs"));
  }
  std::vector<PairResult> results(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    results[i].id = batch[i].id;
    results[i].evaluation = std::move((*evaluations)[i]);
    v1::Evaluation& e = results[i].evaluation;
    if (!std::isfinite(e.distance_cm())) {
      if (!e.failed()) {
        e.set_failed(true);
        e.set_failure_reason("non_finite_distance");
      }
      e.set_distance_cm(0);
    } else if (!e.failed() && std::abs(e.distance_cm()) > eval::kMaxDistanceCm) {
      e.set_failed(true);
      e.set_failure_reason("distance_beyond_bound");
      e.set_distance_cm(0);
    }
  }
  return results;
}

absl::Status Coevolution::Run(eval::Evaluator& evaluator, const RunOptions& run) {
  std::size_t reported = ledger_.history().size();
  const auto report = [&] {
    for (; reported < ledger_.history().size(); ++reported) {
      if (run.on_generation) run.on_generation(ledger_.history()[reported]);
    }
  };
  const int max_batch = run.max_batch > 0 ? run.max_batch : std::numeric_limits<int>::max();
  while (running()) {
    if (run.cancel != nullptr && run.cancel->load()) {
      Cancel();
      break;
    }
    std::vector<PairCandidate> batch = PendingPairs();  // left by an earlier, failed Run
    if (batch.empty()) {
      batch = AskPairs(max_batch);
    } else if (static_cast<int>(batch.size()) > max_batch) {
      batch.resize(max_batch);
    }
    if (batch.empty()) {
      if (!running()) break;
      if (const std::vector<AwaitedProposal> awaited = AwaitedProposals(); !awaited.empty()) {
        return absl::FailedPreconditionError(absl::StrCat(
            "generation ", awaited[0].generation, " awaits the genomes of the external population ",
            PopulationName(awaited[0].population), ", which a client proposes (Propose) on a server"));
      }
      return absl::InternalError("the run is not over, yet it has no pair to evaluate");
    }
    absl::StatusOr<std::vector<PairResult>> results = EvaluateCandidates(evaluator, batch);
    if (!results.ok()) {
      return absl::Status(results.status().code(),
                          absl::StrCat("evaluating generation ", ledger_.generation(), ": ", results.status().message(),
                                       "; the batch stays pending"));
    }
    if (absl::Status status = TellPairs(*results); !status.ok()) return status;
    report();
  }
  report();
  return absl::OkStatus();
}

bool Coevolution::external(v1::Population population) const {
  if (population != v1::POPULATION_CONFIGURATION && population != v1::POPULATION_CONTROLLERS) return false;
  return external_[PopulationIndex(population)] != nullptr;
}

absl::StatusOr<ProposeOutcome> Coevolution::ProposeGenomes(v1::Population population, int generation,
                                                           int first_index, absl::Span<const v1::Genome> genomes) {
  if (!external(population)) {
    return absl::FailedPreconditionError(
        absl::StrCat("population: ", v1::Population_Name(population), " is not external in this experiment"));
  }
  const int p = PopulationIndex(population);
  absl::StatusOr<ProposeOutcome> outcome = external_[p]->Propose(generation, first_index, genomes);
  if (outcome.ok() && outcome->accepted > 0) {
    settled_ = false;  // Progress pulls the new members and resolves their pairs
    pull_needed_[p] = true;
    skips_stale_ = true;
  }
  return outcome;
}

std::vector<AwaitedProposal> Coevolution::AwaitedProposals() const {
  std::vector<AwaitedProposal> out;
  if (!running()) return out;
  for (int p : {kConfiguration, kControllers}) {
    const ExternalOptimizer* e = external_[p];
    if (e == nullptr || e->generation() != ledger_.generation() || e->missing() == 0) continue;
    out.push_back(AwaitedProposal{PopulationOf(p), e->generation(), e->generation_size(), e->missing(),
                                  e->options().genome_length()});
  }
  return out;
}

absl::StatusOr<ProposalResults> Coevolution::ResultsOf(v1::Population population, int generation) const {
  if (!external(population)) {
    return absl::FailedPreconditionError(
        absl::StrCat("population: ", v1::Population_Name(population), " is not external in this experiment"));
  }
  const int p = PopulationIndex(population);
  const ExternalOptimizer& e = *external_[p];
  ProposalResults out;
  out.generation = generation;
  if (const auto& done = e.completed(); done.has_value() && done->generation == generation) {
    out.complete = true;
    for (const Result& r : done->results) out.individuals.push_back({true, r.failed ? 0.0 : r.fitness, r.failed});
    return out;
  }
  if (generation == ledger_.generation() && e.generation() == generation) {
    // The credits so far, as FinishGeneration would tell them: own pairs, and the pairs whose
    // random collaborator it was.
    std::vector<bool> evaluated(members_[p].size(), false);
    for (const Task& task : tasks_) {
      if (!task.told) continue;
      if (task.population == p) evaluated[task.index] = true;
      if (task.population != p && task.partner == v1::CoevolutionTask::PARTNER_RANDOM && task.partner_index >= 0) {
        evaluated[task.partner_index] = true;
      }
    }
    const std::vector<std::optional<double>> credits = Credits(p, /*own_pairs_only=*/false);
    for (std::size_t i = 0; i < members_[p].size(); ++i) {
      out.individuals.push_back({evaluated[i], credits[i].value_or(0.0), evaluated[i] && !credits[i].has_value()});
    }
    return out;
  }
  const std::string kept =
      e.completed().has_value() ? absl::StrCat(" and ", e.completed()->generation, " (the last completed)") : "";
  if (generation < ledger_.generation()) {
    return absl::FailedPreconditionError(absl::StrCat("generation: ", generation,
                                                      " is over and its results are no longer kept; they are for "
                                                      "generation ",
                                                      ledger_.generation(), " (the current)", kept));
  }
  if (!running()) {
    return absl::FailedPreconditionError(absl::StrCat("generation: ", generation, " will not begin: the run ended at generation ",
                                                      ledger_.generation(), " (", StopReasonName(stop_reason()), ")"));
  }
  return absl::FailedPreconditionError(
      absl::StrCat("generation: ", generation, " has not begun; the run is at generation ", ledger_.generation()));
}

v1::CoevolutionState Coevolution::SaveState(std::size_t history_from) const {
  v1::CoevolutionState state;
  state.set_seed(*options_.seed);
  state.set_mode(ModeName(options_.mode));
  state.set_collaborators(CollaboratorPolicyName(options_.collaborators));
  state.set_credit(CreditPolicyName(options_.credit));
  state.set_controller_optimizer_kind((*FindControllerOptimizer(options_.controller_optimizer))->name);
  ledger_.SaveTo(&state, history_from);
  for (int p : {kConfiguration, kControllers}) {
    auto* members = p == kConfiguration ? state.mutable_configuration_members()
                                        : state.mutable_controller_members();
    for (const Member& member : members_[p]) {
      v1::CoevolutionMember* m = members->Add();
      if (member.candidate) *m->mutable_candidate() = ToProto(*member.candidate);
      m->set_told(member.told);
    }
    state.add_best_so_far(ledger_.best_so_far(p));
    state.add_has_best_so_far(ledger_.has_best_so_far(p));
  }
  for (const Task& task : tasks_) {
    v1::CoevolutionTask* t = state.add_tasks();
    t->set_id(task.id);
    t->set_population(PopulationOf(task.population));
    t->set_index(static_cast<std::uint32_t>(task.index));
    t->set_partner(task.partner);
    t->set_partner_index(task.partner_index);
    t->set_asked(task.asked);
    t->set_told(task.told);
    t->set_skipped(task.skipped);
    if (task.asked) *t->mutable_pair() = task.pair;
    if (task.told) *t->mutable_evaluation() = task.evaluation;
  }
  if (previous_best_[kConfiguration]) {
    *state.mutable_configuration_previous_best() = *previous_best_[kConfiguration];
  }
  if (previous_best_[kControllers]) {
    *state.mutable_controllers_previous_best() = *previous_best_[kControllers];
  }
  if (best_pair_) {
    *state.mutable_best_pair() = best_pair_->pair;
    *state.mutable_best_evaluation() = best_pair_->evaluation;
    state.set_best_generation(static_cast<std::uint32_t>(best_pair_->generation));
    state.set_best_id(best_pair_->id);
  }
  // The populations' optimizers keep rows of their own that nothing here reads (the co-evolution's
  // history above is the record): left out, a checkpoint does not carry the history three times.
  auto without_history = [](const Optimizer& o) { return o.SaveStateFrom(o.history().size()); };
  if (present(kConfiguration)) {
    *state.mutable_configuration_optimizer() = without_history(*optimizers_[kConfiguration]);
  }
  *state.mutable_controller_optimizer() = without_history(*optimizers_[kControllers]);
  return state;
}

absl::Status Coevolution::RestoreState(const v1::CoevolutionState& state) {
  const auto mismatch = [](const char* field, const auto& saved, const auto& mine) {
    return absl::InvalidArgumentError(absl::StrCat("state.", field, ": saved with ", saved,
                                                   ", this run has ", mine));
  };
  if (state.seed() != *options_.seed) return mismatch("seed", state.seed(), *options_.seed);
  if (state.mode() != ModeName(options_.mode)) {
    return mismatch("mode", state.mode(), ModeName(options_.mode));
  }
  if (state.collaborators() != CollaboratorPolicyName(options_.collaborators)) {
    return mismatch("collaborators", state.collaborators(),
                    CollaboratorPolicyName(options_.collaborators));
  }
  if (state.credit() != CreditPolicyName(options_.credit)) {
    return mismatch("credit", state.credit(), CreditPolicyName(options_.credit));
  }
  if (const std::string& kind = (*FindControllerOptimizer(options_.controller_optimizer))->name;
      state.controller_optimizer_kind() != kind) {
    return mismatch("controller_optimizer_kind", state.controller_optimizer_kind(), kind);
  }
  const int sizes[2] = {
      present(kConfiguration) ? optimizers_[kConfiguration]->generation_size() : 0,
      optimizers_[kControllers]->generation_size()};
  if (state.configuration_members_size() != sizes[kConfiguration] ||
      state.controller_members_size() != sizes[kControllers] ||
      state.tasks_size() != (sizes[0] + sizes[1]) * collaborators_per_individual() ||
      state.best_so_far_size() != 2 || state.has_best_so_far_size() != 2) {
    return absl::InvalidArgumentError(
        "state: population sizes or pair counts differ from this run's options");
  }
  if (present(kConfiguration)) {
    if (absl::Status s = optimizers_[kConfiguration]->RestoreState(state.configuration_optimizer());
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = optimizers_[kControllers]->RestoreState(state.controller_optimizer());
      !s.ok()) {
    return s;
  }
  ledger_.RestoreFrom(state);
  settled_ = false;
  ask_from_ = 0;
  open_from_ = 0;
  skips_stale_ = true;
  pull_needed_[kConfiguration] = pull_needed_[kControllers] = true;
  for (int p : {kConfiguration, kControllers}) {
    const auto& members =
        p == kConfiguration ? state.configuration_members() : state.controller_members();
    members_[p].assign(members.size(), Member{});
    for (int i = 0; i < members.size(); ++i) {
      if (members[i].has_candidate()) members_[p][i].candidate = FromProto(members[i].candidate());
      members_[p][i].told = members[i].told();
    }
    ledger_.set_best_so_far(p, state.best_so_far(p), state.has_best_so_far(p));
  }
  const int c = collaborators_per_individual();
  tasks_.assign(state.tasks_size(), Task{});
  for (int t = 0; t < state.tasks_size(); ++t) {
    const v1::CoevolutionTask& s = state.tasks(t);
    Task& task = tasks_[t];
    task.id = s.id();
    task.population = PopulationIndex(s.population());
    task.index = static_cast<int>(s.index());
    task.k = t % c;
    task.partner = s.partner();
    task.partner_index = s.partner_index();
    task.asked = s.asked();
    task.told = s.told();
    task.skipped = s.skipped();
    task.pair = s.pair();
    task.evaluation = s.evaluation();
  }
  previous_best_[kConfiguration].reset();
  previous_best_[kControllers].reset();
  if (state.configuration_previous_best().kind_case() != v1::Genome::KIND_NOT_SET) {
    previous_best_[kConfiguration] = state.configuration_previous_best();
  }
  if (state.controllers_previous_best().kind_case() != v1::Genome::KIND_NOT_SET) {
    previous_best_[kControllers] = state.controllers_previous_best();
  }
  best_pair_.reset();
  if (state.has_best_pair()) {
    best_pair_ = BestPair{state.best_id(), static_cast<int>(state.best_generation()),
                          state.best_pair(), state.best_evaluation()};
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
