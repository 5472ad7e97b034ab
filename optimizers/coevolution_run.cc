// opt::Coevolution run against an evaluator in this process (Run, and EvaluateCandidates, which
// turns what an evaluator returns into results a tell accepts). The rest: coevolution.cc (and the
// files it names).
#include <cmath>
#include <cstddef>
#include <exception>
#include <limits>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "optimizers/coevolution.h"

namespace coevo::opt {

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

}  // namespace coevo::opt
