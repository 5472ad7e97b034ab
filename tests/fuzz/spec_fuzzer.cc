// Experiment specs as `coevo run --spec` and CreateExperiment take them: an ExperimentSpec
// (fuzz_support.h's encoding) resolved and validated by api::PrepareExperiment, and a spec that
// passes run for a few generations of its co-evolution, asked and told with a fitness computed
// from each pair, and saved and restored at every generation boundary.
//
// Checks: no crash, leak or undefined behaviour; an error has a documented code and a message;
// resolving a resolved spec changes nothing; every statistic is finite; a restored co-evolution
// asks exactly what the original asks.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "api/experiments/experiment_spec.h"
#include "fuzz_limits.h"
#include "fuzz_support.h"
#include "optimizers/coevolution.h"

namespace coevo::fuzz {
namespace {

constexpr int kGenerations = 3;  // driven per input at most
constexpr int kMaxPairs = 200;   // told per input at most

// A distance that depends on the pair only (as tests/api's FakeDistance), some of them failed.
opt::PairResult Evaluate(const opt::PairCandidate& c) {
  opt::PairResult r;
  r.id = c.id;
  double s = 0;
  for (double w : c.pair.controller().weights()) s += w * w;
  const double distance = 10.0 / (1.0 + s) + 0.1 * c.pair.motions().actions_size();
  if (c.id % 7 == 3) {
    r.evaluation.set_failed(true);
    r.evaluation.set_failure_reason("fuzz");
  } else {
    r.evaluation.set_distance_cm(c.id % 5 == 1 ? -distance : distance);
  }
  return r;
}

void CheckSamePairs(const std::vector<opt::PairCandidate>& a, const std::vector<opt::PairCandidate>& b) {
  Check(a.size() == b.size(), "a restored co-evolution asks a different number of pairs");
  for (std::size_t i = 0; i < a.size(); ++i) {
    Check(a[i].id == b[i].id && fuzz::SameMessage(a[i].pair, b[i].pair),
          "a restored co-evolution asks a different pair");
  }
}

void Drive(const opt::CoevolutionOptions& options) {
  auto created = opt::Coevolution::Create(options);
  CheckError(created.status(), "Coevolution::Create of a prepared spec");
  if (!created.ok()) return;
  opt::Coevolution& run = **created;
  int told = 0;
  int boundary = -1;
  while (run.running() && run.generation() < kGenerations && told < kMaxPairs) {
    if (run.generation() != boundary) {
      // A saved state restores to a co-evolution that asks the same pairs.
      boundary = run.generation();
      const v1::CoevolutionState state = run.SaveState();
      CheckFinite(state, "state");
      auto copy = opt::Coevolution::Create(options);
      Check(copy.ok(), "Coevolution::Create again: " + copy.status().ToString());
      const absl::Status restored = (*copy)->RestoreState(state);
      Check(restored.ok(), "RestoreState of SaveState: " + restored.ToString());
      std::vector<opt::PairCandidate> asked = run.PendingPairs();
      std::vector<opt::PairCandidate> again = (*copy)->PendingPairs();
      CheckSamePairs(asked, again);
      CheckSamePairs(run.AskPairs(8), (*copy)->AskPairs(8));
    }
    std::vector<opt::PairCandidate> batch = run.PendingPairs();
    if (batch.empty()) batch = run.AskPairs(32);
    if (batch.empty()) break;  // nothing to ask while nothing is pending: a stalled run
    std::vector<opt::PairResult> results;
    for (const auto& c : batch) {
      CheckFinite(c.pair, "pair");
      results.push_back(Evaluate(c));
    }
    const absl::Status s = run.TellPairs(results);
    Check(s.ok(), "TellPairs of the pairs asked: " + s.ToString());
    told += static_cast<int>(results.size());
  }
  for (const auto& row : run.history()) {
    Check(std::isfinite(row.best) && std::isfinite(row.mean) && std::isfinite(row.stddev) &&
              std::isfinite(row.best_so_far),
          "a history row with a statistic that is not finite");
  }
  if (run.best_pair()) CheckFinite(run.best_pair()->evaluation, "best");
}

}  // namespace
}  // namespace coevo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  v1::ExperimentSpec spec;
  if (!fuzz::ParseInput(data, size, &spec)) return 0;
  const v1::ExperimentSpec resolved = api::ResolveSpec(spec);
  fuzz::Check(fuzz::SameMessage(api::ResolveSpec(resolved), resolved),
              "ResolveSpec of a resolved spec changes it");
  auto prepared = api::PrepareExperiment(spec, fuzz::FuzzLimits());
  fuzz::CheckError(prepared.status(), "PrepareExperiment");
  if (!prepared.ok()) return 0;
  fuzz::CheckFinite(prepared->spec, "spec");
  fuzz::Drive(prepared->options);
  return 0;
}
