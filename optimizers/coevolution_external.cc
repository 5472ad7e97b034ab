// opt::Coevolution's external populations: the genomes a client proposes for a generation
// (ProposeGenomes), the proposals it awaits, and what became of them (ResultsOf). The rest:
// coevolution.cc (and the files it names).
#include <cstddef>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"
#include "optimizers/coevolution_internal.h"

namespace coevo::opt {

using namespace coevolution_internal;  // what the files of Coevolution share

bool Coevolution::external(v1::Population population) const {
  if (population != v1::POPULATION_CONFIGURATION && population != v1::POPULATION_CONTROLLERS) return false;
  return !joint() && external_[PopulationIndex(population)] != nullptr;  // the joint GA's parts are its own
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
    if (!external(PopulationOf(p))) continue;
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
      if (task.population != p && CreditsPartner(task) && task.partner_index >= 0) {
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

}  // namespace coevo::opt
