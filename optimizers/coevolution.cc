// opt::Coevolution: its generations, the pairs it asks and is told, and their credit. Its options:
// coevolution_options.cc; its checkpoints: coevolution_state.cc; its run against an evaluator:
// coevolution_run.cc; its external populations' proposals: coevolution_external.cc.
#include "optimizers/coevolution.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/random.h"
#include "optimizers/coevolution_internal.h"

namespace coevo::opt {

using namespace coevolution_internal;  // what the files of Coevolution share

absl::StatusOr<std::unique_ptr<Coevolution>> Coevolution::Create(
    const CoevolutionOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  std::unique_ptr<Coevolution> c(new Coevolution(options));
  if (options.mode == CoevolutionMode::kJoint) {
    for (int p : {kConfiguration, kControllers}) {
      absl::StatusOr<std::unique_ptr<ExternalOptimizer>> part =
          ExternalOptimizer::Create(JointPartOptions(options, PopulationOf(p)));
      if (!part.ok()) return part.status();
      c->external_[p] = part->get();
      c->optimizers_[p] = *std::move(part);
    }
    if (absl::Status status = c->ProposeJoint(0, JointFirstGeneration(JointGaOptionsOf(options))); !status.ok()) {
      return status;
    }
    c->StartGeneration(0);
    return c;
  }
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

absl::Status Coevolution::ProposeJoint(int generation, const std::vector<JointIndividual>& pairs) {
  std::vector<v1::Genome> parts[2];
  for (const JointIndividual& pair : pairs) {
    *parts[kConfiguration].emplace_back().mutable_motions() = pair.motions;
    *parts[kControllers].emplace_back().mutable_controller() = pair.controller;
  }
  for (int p : {kConfiguration, kControllers}) {
    absl::StatusOr<ProposeOutcome> outcome = external_[p]->Propose(generation, 0, parts[p]);
    if (!outcome.ok()) {
      return absl::InternalError(absl::StrCat("joint GA: its ", PopulationName(PopulationOf(p)),
                                              " parts were refused: ", outcome.status().message()));
    }
    pull_needed_[p] = true;
  }
  return absl::OkStatus();
}

void Coevolution::BreedJointGeneration(int next_generation) {
  const std::optional<CompletedGeneration>& motions = external_[kConfiguration]->completed();
  const std::optional<CompletedGeneration>& controllers = external_[kControllers]->completed();
  // Both parts were told the pairs' credits just now (FinishGeneration), the same for both.
  const int generation = next_generation - 1;
  if (!motions || !controllers || motions->generation != generation || controllers->generation != generation ||
      motions->genomes.size() != controllers->genomes.size() || controllers->results.size() != controllers->genomes.size()) {
    Stop(v1::STOP_REASON_ERROR, absl::StrCat("joint GA: generation ", generation, " was not told whole to both parts"));
    return;
  }
  std::vector<JointIndividual> completed(controllers->genomes.size());
  std::vector<double> fitness(completed.size());
  std::vector<bool> failed(completed.size());
  for (std::size_t i = 0; i < completed.size(); ++i) {
    completed[i].motions = motions->genomes[i].motions();
    completed[i].controller = controllers->genomes[i].controller();
    failed[i] = controllers->results[i].failed;
    fitness[i] = failed[i] ? 0.0 : controllers->results[i].fitness;
  }
  const JointGeneration next = JointBreed(JointGaOptionsOf(options_), completed, fitness, failed, next_generation);
  // The kept pairs' evaluations, from this generation's tasks (one a pair, by index).
  std::vector<const Task*> by_index(completed.size(), nullptr);
  for (const Task& task : tasks_) by_index[task.index] = &task;
  carried_.clear();
  for (std::size_t i = 0; i < next.kept_from.size(); ++i) {
    const int from = next.kept_from[i];
    if (from < 0) continue;
    const Task* kept = by_index[from];
    carried_.push_back(Carried{static_cast<int>(i), kept->pair, kept->evaluation});
  }
  if (absl::Status status = ProposeJoint(next_generation, next.pairs); !status.ok()) {
    Stop(v1::STOP_REASON_ERROR, std::string(status.message()));
  }
}

bool Coevolution::CreditsPartner(const Task& task) {
  return task.partner == v1::CoevolutionTask::PARTNER_RANDOM || task.partner == v1::CoevolutionTask::PARTNER_SAME_INDEX;
}

int Coevolution::collaborators_per_individual() const {
  if (options_.mode != CoevolutionMode::kCoevolution) return 1;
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
    if (joint() && p == kConfiguration) continue;  // pair i is asked once, as controller i's
    std::vector<bool> carried(size, false);
    for (const Carried& kept : carried_) carried[kept.slot] = true;
    for (int i = 0; i < size; ++i) {
      if (carried[i]) continue;  // after the children, below
      for (int k = 0; k < c; ++k) {
        Task task;
        task.id = ledger_.first_id() + tasks_.size();
        task.population = p;
        task.index = i;
        task.k = k;
        if (options_.mode == CoevolutionMode::kControllers) {
          task.partner = v1::CoevolutionTask::PARTNER_NONE;
        } else if (joint()) {
          task.partner = v1::CoevolutionTask::PARTNER_SAME_INDEX;
          task.partner_index = i;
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
  // Joint mode's kept elites last, so that an evaluation budget's askable prefix holds only pairs
  // to evaluate.
  for (Carried& kept : carried_) {
    Task task;
    task.id = ledger_.first_id() + tasks_.size();
    task.population = kControllers;
    task.index = kept.slot;
    task.partner = v1::CoevolutionTask::PARTNER_SAME_INDEX;
    task.partner_index = kept.slot;
    task.asked = task.told = task.carried = true;
    task.pair = std::move(kept.pair);
    task.evaluation = std::move(kept.evaluation);
    tasks_.push_back(std::move(task));
  }
  carried_.clear();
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
    case v1::CoevolutionTask::PARTNER_SAME_INDEX: {
      const Member& same = members_[other][task.index];
      if (!same.candidate.has_value()) return false;
      partner = &same.candidate->genome;
      break;
    }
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
  std::vector<GenerationLedger::Told> batch;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const v1::Evaluation& e = results[i].evaluation;
    // The service refuses these too; an embedder telling the library directly gets the same
    // answer, so that a credit (a sum of distances) can never overflow into a checkpoint.
    if (!e.failed() && std::isfinite(e.distance_cm()) && std::abs(e.distance_cm()) > eval::kMaxDistanceCm) {
      return absl::InvalidArgumentError(absl::StrCat("results[", i, "].evaluation.distance_cm: ", e.distance_cm(),
                                                     " is beyond the bound of +-", eval::kMaxDistanceCm,
                                                     " cm (mark a broken simulation failed)"));
    }
    batch.push_back({results[i].id, e.distance_cm(), e.failed()});
  }
  return ledger_.CheckTellBatch(batch, tasks_.size(), {"the run", "pair", "evaluation.distance_cm"},
                                [&](std::size_t t) { return tasks_[t].asked; },
                                [&](std::size_t t) { return tasks_[t].told; });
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
    } else if (!own_pairs_only && CreditsPartner(task)) {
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
    } else if (task.partner == v1::CoevolutionTask::PARTNER_SAME_INDEX &&
               MemberSkipped(1 - task.population, task.index)) {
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
  if (joint()) {
    BreedJointGeneration(ledger_.generation() + 1);
    if (!running()) return;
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
      if (!own_pairs_only && task.population != p && CreditsPartner(task)) {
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

}  // namespace coevo::opt
