// NLopt baselines for the controller weights, made ask/tell (docs/OPTIMIZERS.md, "NLopt baselines").
//
// NLopt drives its own loop through a callback. Each instance runs nlopt_optimize on a thread of
// its own; the objective hands x out through a channel (mutex + condition variable) and blocks
// until its fitness is told. Tell waits until the instance has its next point ready (or has
// finished) before returning, so the instance behaves like a coroutine and the run is exactly
// what nlopt_optimize would do with the same seed. NLopt's random state is per thread: each run
// calls nlopt_srand on its thread with NloptRunSeed(). Nothing unwinds through NLopt's C frames:
// the callback catches everything, keeps std::current_exception(), calls nlopt_force_stop, and
// the exception becomes a Status after nlopt_optimize returns. Cancel and the destructor wake the
// blocked callback, which stops NLopt the same way; the thread is always joined.
//
// An instance has one pending point, so `instances` > 1 runs that many independent seeded runs
// side by side. A generation is `generation_size` slots (the GA's population, for comparisons
// at equal evaluation budgets); slot j belongs to instance j mod instances, and an instance
// serves its slots in order, so which point lands in which slot, and its id, do not depend on
// the order of tells. When a run meets NLopt's own stopping criteria it is restarted from a new
// random point if `restart`, else the instance finishes and its remaining slots are skipped;
// when every instance has finished, the optimizer stops with STOP_REASON_CONVERGED.
//
// Seeds: run r of instance i starts at NloptStartPoint(options, i, r), drawn from
// Rng(DeriveSeed({seed, population, i, r, kStreamNloptStart})), and seeds NLopt with
// DeriveSeed({seed, population, i, r, kStreamNloptSrand}).
//
// State: NLopt's internals cannot be saved, so the state keeps every value told to each
// instance with a fingerprint of its point; RestoreState replays them into fresh instances
// (deterministic, because seeded) and checks each fingerprint, then continues identically.
//
// Fitness is maximised (nlopt_set_max_objective) in the box [-weight_bound, weight_bound] per
// weight. A failed evaluation is told to NLopt as `failure_fitness`.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "model/controller.h"
#include "optimizers/generational_optimizer.h"

namespace coevo::opt {

struct NloptOptions : RunShape {
  std::string algorithm = "GN_CRS2_LM";  // any derivative-free name of ListNloptAlgorithms()
  // The local optimizer of the algorithms that need one (MLSL, AUGLAG variants).
  std::string local_algorithm = "LN_COBYLA";
  int hidden_size = model::kDefaultHiddenSize;  // the controller; dimension = model::ControllerGenomeLength
  double weight_bound = 2.0;  // the box [-w, w] per weight, as the controller GA's
  int instances = 1;          // independent seeded runs side by side
  int generation_size = 60;   // slots per generation (the GA's population)
  int nlopt_population = 0;   // nlopt_set_population (CRS2, ISRES, ESCH, MLSL); 0 = NLopt's
  double xtol_rel = 1e-6;     // NLopt stopping criteria; 0 = off
  double ftol_rel = 0;
  double local_xtol_rel = 1e-4;  // of the local optimizer
  bool restart = false;          // restart a run that stopped on NLopt's own criteria
  // Told to NLopt for a failed evaluation: a robot that did not move.
  double failure_fitness = 0.0;
  absl::Status Validate() const;  // also checks the algorithm names
  int dimension() const;
};

struct NloptAlgorithmInfo {
  std::string name;         // e.g. "GN_CRS2_LM", what NloptOptions.algorithm takes
  std::string description;  // NLopt's own
  bool global = false;
  bool needs_local_optimizer = false;
};

// The derivative-free algorithms compiled into this NLopt, in NLopt's order (`coevo algorithms`).
std::vector<NloptAlgorithmInfo> ListNloptAlgorithms();
// "2.7.1"
std::string NloptVersion();

std::uint64_t NloptRunSeed(const NloptOptions& options, int instance, int run);
std::vector<double> NloptStartPoint(const NloptOptions& options, int instance, int run);

struct NloptRunResult {
  std::vector<double> x;
  double fitness = 0;
  int evaluations = 0;
  std::string result;  // NLopt's result code, e.g. "MAXEVAL_REACHED"
};

// One nlopt_optimize run of instance 0, run 0 on the calling thread (so it reseeds this thread's
// NLopt generator), at most max_evaluations calls. The same callback as the ask/tell instances:
// an exception thrown by `objective` stops NLopt and comes back as INTERNAL with its message.
absl::StatusOr<NloptRunResult> NloptMaximize(
    const NloptOptions& options, const std::function<double(const std::vector<double>&)>& objective,
    int max_evaluations);

class NloptOptimizer final : public GenerationalOptimizer {
 public:
  static absl::StatusOr<std::unique_ptr<NloptOptimizer>> Create(const NloptOptions& options);
  ~NloptOptimizer() override;  // stops and joins every instance's thread
  const NloptOptions& options() const { return options_; }

  class Instance;  // a thread running nlopt_optimize; nlopt_optimizer.cc

 private:
  NloptOptimizer(const NloptOptions& options, int algorithm, int local_algorithm);
  void FillSlots(std::vector<Slot>& slots) override;
  void OnTold(int index, const Slot& slot) override;
  std::vector<v1::Genome> Breed(const std::vector<Slot>& completed, int next_generation) override;
  std::optional<std::string> Exhausted() const override;
  void Shutdown() override;
  void SaveExtra(v1::OptimizerState* state) const override;
  absl::Status RestoreExtra(const v1::OptimizerState& state) override;
  void StartInstances();
  v1::Genome MakeGenome(const std::vector<double>& x) const;

  NloptOptions options_;
  int algorithm_;  // nlopt_algorithm, kept as int so that nlopt.h stays out of this header
  int local_algorithm_;
  std::vector<std::unique_ptr<Instance>> instances_;
  std::vector<bool> finished_;
  std::vector<std::vector<v1::NloptTold>> told_;  // per instance, in order
};

}  // namespace coevo::opt
