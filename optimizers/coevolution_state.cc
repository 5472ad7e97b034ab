// opt::Coevolution's checkpoints: SaveState and RestoreState (docs/SERVICE.md, "Durability"). The
// rest of the class: coevolution.cc (and the files it names).
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "io/finite.h"
#include "optimizers/coevolution.h"
#include "optimizers/coevolution_internal.h"

namespace coevo::opt {

using namespace coevolution_internal;  // what the files of Coevolution share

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
    t->set_carried(task.carried);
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

namespace {

// OK when `state` was saved by a run of the same seed, mode, policies and controller optimizer.
absl::Status CheckSavedWith(const v1::CoevolutionState& state, const CoevolutionOptions& options) {
  const auto mismatch = [](const char* field, const auto& saved, const auto& mine) {
    return absl::InvalidArgumentError(absl::StrCat("state.", field, ": saved with ", saved,
                                                   ", this run has ", mine));
  };
  if (state.seed() != *options.seed) return mismatch("seed", state.seed(), *options.seed);
  if (state.mode() != ModeName(options.mode)) {
    return mismatch("mode", state.mode(), ModeName(options.mode));
  }
  if (state.collaborators() != CollaboratorPolicyName(options.collaborators)) {
    return mismatch("collaborators", state.collaborators(),
                    CollaboratorPolicyName(options.collaborators));
  }
  if (state.credit() != CreditPolicyName(options.credit)) {
    return mismatch("credit", state.credit(), CreditPolicyName(options.credit));
  }
  if (const std::string& kind = (*FindControllerOptimizer(options.controller_optimizer))->name;
      state.controller_optimizer_kind() != kind) {
    return mismatch("controller_optimizer_kind", state.controller_optimizer_kind(), kind);
  }
  return absl::OkStatus();
}

// OK when every task of `state` refers to members and partners that exist in populations of
// `sizes` (0: absent): a checkpoint is read from disk, and an index out of range would be read
// past the end of a population rather than refused.
absl::Status CheckTasks(const v1::CoevolutionState& state, const int sizes[2], bool joint) {
  using Task = v1::CoevolutionTask;
  const bool has_previous_best[2] = {
      state.configuration_previous_best().kind_case() != v1::Genome::KIND_NOT_SET,
      state.controllers_previous_best().kind_case() != v1::Genome::KIND_NOT_SET};
  for (int t = 0; t < state.tasks_size(); ++t) {
    const Task& task = state.tasks(t);
    const auto refuse = [t](const std::string& field, const std::string& why) {
      return absl::InvalidArgumentError(absl::StrCat("state.tasks[", t, "].", field, ": ", why));
    };
    if (task.population() != v1::POPULATION_CONFIGURATION && task.population() != v1::POPULATION_CONTROLLERS) {
      return refuse("population", absl::StrCat("unknown value ", static_cast<int>(task.population())));
    }
    const int p = PopulationIndex(task.population());
    const int other = 1 - p;
    if (sizes[p] == 0) return refuse("population", "this run has no such population");
    if (task.index() >= static_cast<std::uint32_t>(sizes[p])) {
      return refuse("index", absl::StrCat(task.index(), " is outside a population of ", sizes[p]));
    }
    switch (task.partner()) {
      case Task::PARTNER_NONE:
        if (sizes[other] != 0) return refuse("partner", "PARTNER_NONE where the other population evolves");
        break;
      case Task::PARTNER_PREVIOUS_BEST:
        if (!has_previous_best[other]) return refuse("partner", "PARTNER_PREVIOUS_BEST with no previous best saved");
        break;
      case Task::PARTNER_RANDOM:
      case Task::PARTNER_SAME_INDEX:
        if (sizes[other] == 0) return refuse("partner", "a partner from a population this run does not have");
        if ((task.partner() == Task::PARTNER_SAME_INDEX) != joint) {
          return refuse("partner", joint ? "joint mode pairs the same index" : "PARTNER_SAME_INDEX outside joint mode");
        }
        break;
      default:
        return refuse("partner", absl::StrCat("unknown value ", static_cast<int>(task.partner())));
    }
    // Only a drawn partner's index is read (-1: not drawn yet); the others' is never used.
    const bool drawn = task.partner() == Task::PARTNER_RANDOM || task.partner() == Task::PARTNER_SAME_INDEX;
    if (drawn && (task.partner_index() < (task.told() ? 0 : -1) || task.partner_index() >= sizes[other])) {
      return refuse("partner_index", absl::StrCat(task.partner_index(), " is outside the partner's population of ",
                                                  sizes[other]));
    }
  }
  return absl::OkStatus();
}

}  // namespace

void Coevolution::RestoreTasks(const v1::CoevolutionState& state) {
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
    task.carried = s.carried();
    task.pair = s.pair();
    task.evaluation = s.evaluation();
  }
}

absl::Status Coevolution::RestoreState(const v1::CoevolutionState& state) {
  if (absl::Status s = CheckSavedWith(state, options_); !s.ok()) return s;
  const int sizes[2] = {
      present(kConfiguration) ? optimizers_[kConfiguration]->generation_size() : 0,
      optimizers_[kControllers]->generation_size()};
  // Joint mode asks pair i once, as controller i's.
  const int pairs = joint() ? sizes[kControllers] : (sizes[0] + sizes[1]) * collaborators_per_individual();
  if (state.configuration_members_size() != sizes[kConfiguration] ||
      state.controller_members_size() != sizes[kControllers] || state.tasks_size() != pairs ||
      state.best_so_far_size() != 2 || state.has_best_so_far_size() != 2) {
    return absl::InvalidArgumentError(
        "state: population sizes or pair counts differ from this run's options");
  }
  // Everything is checked before anything is restored: a refused checkpoint leaves the run as it was.
  if (absl::Status s = io::CheckFinite(state, "state"); !s.ok()) return s;
  if (absl::Status s = CheckTasks(state, sizes, joint()); !s.ok()) return s;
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
  RestoreTasks(state);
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
