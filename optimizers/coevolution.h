// Cooperative co-evolution (Potter and De Jong 2000; the paper's section IV) of two populations:
// configurations (motion sequences, the ConfigurationGa) and controllers (weights, the
// ControllerGa or any NLopt algorithm). docs/OPTIMIZERS.md has the same description with the
// reasons.
//
// Modes. `controllers`: no configuration population; every pair is (empty motion sequence,
// controller), i.e. the fixed base configuration (the paper's first test). `coevolution`: both
// populations (its second test). `joint`: an ablation, one GA over the joint genome (joint_ga.h):
// pair i of a generation is motion sequence i with controller i, evaluated once and credited to
// both; the two populations are bred together by JointBreed (held as two internal external
// populations, which no client can propose to), so no collaborator is drawn. An elite pair kept
// unchanged carries its evaluation into the new generation (the physics is deterministic): its
// task is told already, after the children's, and counts no evaluation.
//
// A generation g. Both populations' generation g is asked from their optimizers. Every
// individual is evaluated with `c` collaborators from the other population (c = 1, or 2 for
// best plus random), one pair per collaborator:
//   random          an individual of the other population's generation g, drawn uniformly from
//                   Rng(DeriveSeed({seed, population, g, index, kStreamCollaborator + k}))
//                   (the paper);
//   best            the other population's best of generation g - 1 (random in generation 0);
//   best_and_random both, two pairs.
// Tasks (pairs) are numbered controllers first (individual j, collaborator k: j * c + k), then
// configurations; a pair's id is first_id + its number, so ids do not depend on the order of
// asks or tells. Each evaluation is credited to the individual it is for and, when it was the
// random collaborator, to that one too (the paper: "evaluate the two individuals and assign their
// fitness") -- except to an individual of a sequential optimizer (NLopt), which must be told as
// soon as its own pairs are in and so is credited with those only. Credit `max` (the paper: an
// individual's fitness is the best it has scored) or `mean` over the evaluations credited to it;
// failed evaluations count for nothing, and an individual with nothing else is told as failed.
// A generational optimizer (GA) is told its generation's credits once every pair of the
// generation is in; then the statistics of both populations are recorded and generation g + 1
// begins.
//
// Budgets: a generation budget of G runs generations 0..G-1; an evaluation budget of E hands out
// only the first E - (evaluations before this generation) pairs of a generation, in pair order,
// and stops once E are told (the last generation's row then covers the pairs told).
//
// Every random draw is seeded from (seed, population, generation, index, stream), so results do
// not depend on thread count, batch sizes or the order of tells. SaveState/RestoreState capture
// everything, the sub-optimizers' states included.
//
// External populations. Either population (or both) may be external (ExternalOptimizer): the
// coordinator pairs, credits and tells it like any generational optimizer, but its genomes come
// from ProposeGenomes, so a generation's pairs wait for them (a random collaborator waits for the
// whole other population, as always); AwaitedProposals() says what is missing and ResultsOf() gives
// back each individual's credit. The pairs, their ids and every draw are the same whatever the
// order or the pieces the genomes arrive in.
//
// Not an Optimizer itself (STYLE.md suggests one): its unit is a pair, not a genome, so
// AskPairs/TellPairs mirror Ask/Tell with the same rules.
//
// Not thread-safe: one instance per experiment; the caller serializes calls.
#pragma once

#include <any>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/sim.pb.h"
#include "eval/evaluator.h"
#include "optimizers/configuration_ga.h"
#include "optimizers/controller_ga.h"
#include "optimizers/controller_optimizers.h"
#include "optimizers/external_optimizer.h"
#include "optimizers/generation_ledger.h"
#include "optimizers/joint_ga.h"
#include "optimizers/nlopt_optimizer.h"
#include "optimizers/optimizer.h"

namespace coevo::opt {

enum class CoevolutionMode { kControllers, kCoevolution, kJoint };
enum class CollaboratorPolicy { kRandom, kBest, kBestAndRandom };
enum class CreditPolicy { kMax, kMean };

// "controllers"/"coevolution"/"joint", "random"/"best"/"best_and_random", "max"/"mean"; the controller
// optimizer's name is its row's (controller_optimizers.h).
std::string ModeName(CoevolutionMode mode);
std::string CollaboratorPolicyName(CollaboratorPolicy policy);
std::string CreditPolicyName(CreditPolicy credit);
absl::StatusOr<CoevolutionMode> ParseMode(const std::string& name);
absl::StatusOr<CollaboratorPolicy> ParseCollaboratorPolicy(const std::string& name);
absl::StatusOr<CreditPolicy> ParseCreditPolicy(const std::string& name);

struct CoevolutionOptions {
  CoevolutionMode mode = CoevolutionMode::kCoevolution;
  CollaboratorPolicy collaborators = CollaboratorPolicy::kRandom;  // the paper
  CreditPolicy credit = CreditPolicy::kMax;                        // the paper
  Budget budget;                       // of the whole run, in generations and/or evaluations
  std::optional<std::uint64_t> seed;   // required; the sub-optimizers get the same seed
  // The sub-optimizers. The coordinator sets their seed, population and budget (it owns the
  // budget); every other field is theirs. The configuration population's are unused in
  // controllers mode.
  //
  // Selects the configuration GA (`configuration`) or an external population
  // (`external_configurations`: a client proposes the motion sequences, ProposeGenomes).
  v1::ConfigurationOptimizer configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_GA;
  ConfigurationGaOptions configuration;
  ExternalOptions external_configurations;
  // Selects the row of ControllerOptimizers() whose options below are used.
  v1::ControllerOptimizer controller_optimizer = v1::CONTROLLER_OPTIMIZER_GA;
  ControllerGaOptions controller_ga;
  NloptOptions nlopt;  // nlopt.algorithm names the algorithm
  ExternalOptions external_controllers;  // CONTROLLER_OPTIMIZER_EXTERNAL
  // The options of a row added with no field above, by its kind (controller_optimizer_row.h: its
  // `read` sets them; unset, its optimizer takes its options struct's defaults).
  std::map<v1::ControllerOptimizer, std::any> row_options;
  absl::Status Validate() const;
};

// One pair to evaluate: for the individual (population, index) of `generation`.
struct PairCandidate {
  std::uint64_t id = 0;
  int generation = 0;
  v1::Population population = v1::POPULATION_UNSPECIFIED;
  int index = 0;
  v1::EvaluationPair pair;
};

// Its evaluation: distance_cm is the fitness; `failed` marks a failed one.
struct PairResult {
  std::uint64_t id = 0;
  v1::Evaluation evaluation;
};

// The best pair evaluated so far; ties go to the earlier id.
struct BestPair {
  std::uint64_t id = 0;
  int generation = 0;
  v1::EvaluationPair pair;
  v1::Evaluation evaluation;
};

// A generation of an external population that still lacks genomes.
struct AwaitedProposal {
  v1::Population population = v1::POPULATION_UNSPECIFIED;
  int generation = 0;
  int count = 0;          // individuals of the generation
  int missing = 0;        // not proposed yet
  int genome_length = 0;  // controllers: weights per genome; configurations: 0
};

// The credited fitness of each individual of an external population's generation: the result
// its optimizer is told (complete) or the credits so far.
struct ProposalResults {
  int generation = 0;
  bool complete = false;  // every pair of the generation is in
  struct Individual {
    bool evaluated = false;  // some pair credited to it was told
    double fitness = 0;      // 0 unless evaluated and not failed
    bool failed = false;     // evaluated, and every evaluation credited to it failed
  };
  std::vector<Individual> individuals;
};

struct RunOptions {
  int max_batch = 0;  // pairs per Evaluate call; 0 = every pair available at once
  std::function<void(const GenerationStats&)> on_generation;  // each new row of history()
  const std::atomic<bool>* cancel = nullptr;  // checked between batches; cancels the run
};

// The evaluation step of every driver loop (Coevolution::Run here, the server's driven runs in
// api/): one Evaluate call for the batch, result i for candidate i. An evaluator error or
// exception, or a wrong number of results, is an error and nothing is told; a non-finite distance
// becomes 0 and its evaluation failed, with reason "non_finite_distance" unless it had failed
// already (a failed evaluation never yields a NaN or a reward: docs/OPTIMIZERS.md), and so does one beyond
// eval::kMaxDistanceCm ("distance_beyond_bound"), whatever the back end.
absl::StatusOr<std::vector<PairResult>> EvaluateCandidates(eval::Evaluator& evaluator,
                                                           absl::Span<const PairCandidate> batch);

class Coevolution {
 public:
  static absl::StatusOr<std::unique_ptr<Coevolution>> Create(const CoevolutionOptions& options);

  // Up to max_count pairs, in pair order; fewer (maybe none) while the generation awaits results.
  std::vector<PairCandidate> AskPairs(int max_count);
  // Results by id, any order, any batch. The batch is checked first: an unknown, never asked or
  // repeated id, or a non-finite distance not marked failed, is INVALID_ARGUMENT; a tell before
  // any ask or after the end is FAILED_PRECONDITION. A failed evaluation never stops a run.
  absl::Status TellPairs(absl::Span<const PairResult> results);
  // Asked and not yet told, in pair order.
  std::vector<PairCandidate> PendingPairs() const;

  // Drives the run to its end: pending pairs first, then ask, evaluate the batch, tell. An
  // evaluation with a non-finite distance is told as failed. An evaluator error or exception is
  // returned, the batch stays pending, and Run can be called again to resume. A run that awaits
  // genomes of an external population is FAILED_PRECONDITION: a server runs those, its clients
  // proposing.
  absl::Status Run(eval::Evaluator& evaluator, const RunOptions& run = {});

  void Cancel();
  v1::StopReason stop_reason() const { return ledger_.stop_reason(); }
  const std::string& stop_message() const { return ledger_.stop_message(); }
  bool running() const { return ledger_.running(); }
  int generation() const { return ledger_.generation(); }
  // The id of this generation's first pair: ids start at 1 and grow by each generation's size, and
  // a generation ends only once every one of its pairs is told, so every id below it was told.
  std::uint64_t first_id() const { return ledger_.first_id(); }
  std::int64_t evaluations() const { return ledger_.evaluations(); }
  // Rows per generation: configuration then controllers (controllers only in that mode).
  const std::vector<GenerationStats>& history() const { return ledger_.history(); }
  const std::optional<BestPair>& best_pair() const { return best_pair_; }
  // The credit of individual `index` of the current generation from the pairs told so far
  // (nullopt when none, or all failed).
  std::optional<double> CreditOf(v1::Population population, int index) const;

  // External populations (external_optimizer.h): a client proposes their genomes and reads back
  // their credits. Whether `population` is one.
  bool external(v1::Population population) const;
  // Genomes for the current generation of an external population (ExternalOptimizer::Propose,
  // whose refusals name the field); FAILED_PRECONDITION "population: ... is not external".
  // Pairs of the individuals proposed become askable as their collaborators allow.
  absl::StatusOr<ProposeOutcome> ProposeGenomes(v1::Population population, int generation, int first_index,
                                                absl::Span<const v1::Genome> genomes);
  // The external populations whose current generation lacks genomes; none once stopped.
  std::vector<AwaitedProposal> AwaitedProposals() const;
  // The credits of generation `generation` of an external population: the last one completed
  // (complete) or the current one (so far; all it will get once the run has stopped). Any other
  // generation is FAILED_PRECONDITION naming `generation`.
  absl::StatusOr<ProposalResults> ResultsOf(v1::Population population, int generation) const;
  const CoevolutionOptions& options() const { return options_; }
  // Null in controllers mode.
  const Optimizer* configuration_optimizer() const { return optimizers_[0].get(); }
  const Optimizer* controller_optimizer() const { return optimizers_[1].get(); }

  // `history_from` > 0 leaves out the history rows before it (a store that holds them already).
  v1::CoevolutionState SaveState(std::size_t history_from = 0) const;
  // Into a Coevolution created with the same options.
  absl::Status RestoreState(const v1::CoevolutionState& state);

 private:
  struct Member {
    std::optional<Candidate> candidate;
    bool told = false;
  };
  struct Task {
    std::uint64_t id = 0;
    int population = 0;  // kConfiguration or kControllers
    int index = 0;
    int k = 0;           // which of the individual's collaborators
    v1::CoevolutionTask::Partner partner = v1::CoevolutionTask::PARTNER_NONE;
    int partner_index = -1;
    bool asked = false;
    bool told = false;
    bool skipped = false;
    bool carried = false;  // joint mode: an elite's evaluation carried, never asked (v1::CoevolutionTask)
    v1::EvaluationPair pair;
    v1::Evaluation evaluation;
  };

  explicit Coevolution(const CoevolutionOptions& options);
  bool present(int population) const { return optimizers_[population] != nullptr; }
  bool joint() const { return options_.mode == CoevolutionMode::kJoint; }
  // Joint mode: the two populations' genomes of `generation`, pair i's parts at slot i of each.
  absl::Status ProposeJoint(int generation, const std::vector<JointIndividual>& pairs);
  // Joint mode: breeds the next generation from the one both populations were just told.
  void BreedJointGeneration(int next_generation);
  int collaborators_per_individual() const;
  void StartGeneration(int generation);
  // The pairs of a saved generation, as RestoreState reads them back.
  void RestoreTasks(const v1::CoevolutionState& state);
  // After a tell (and before an ask): hands out new members, tells sequential optimizers, marks
  // what can never be evaluated, closes the generation when every pair is in, applies budgets.
  void Progress();
  void PullMembers();
  void TellSequentialMembers();
  void MarkSkipped();
  void FinishGeneration();
  void CloseGeneration();
  void Stop(v1::StopReason reason, std::string message);
  bool MemberSkipped(int population, int index) const;
  bool PoolComplete(int population) const;
  std::vector<int> Pool(int population) const;
  bool Resolve(Task& task);
  std::optional<double> Credit(int population, int index, bool own_pairs_only) const;
  // Credit of every member of `population` in one pass over the tasks (Credit member by member
  // would rescan the generation for each: quadratic in the population).
  std::vector<std::optional<double>> Credits(int population, bool own_pairs_only) const;
  // Whether `task`'s evaluation is credited to its partner too (a random collaborator's, or in
  // joint mode the same index's).
  static bool CreditsPartner(const Task& task);
  PairCandidate MakePairCandidate(const Task& task) const;
  absl::Status ValidateTell(absl::Span<const PairResult> results) const;

  CoevolutionOptions options_;
  std::unique_ptr<Optimizer> optimizers_[2];  // [kConfiguration], [kControllers]
  ExternalOptimizer* external_[2] = {nullptr, nullptr};  // the same optimizers where they are external
  GenerationLedger ledger_;  // generation, ids, counts, stop reason, history, budgets
  // Progress has seen every change since the last tell or restore (asks change nothing it reads).
  bool settled_ = false;
  // An optimizer may have new candidates: it started a generation, was told or was restored.
  bool pull_needed_[2] = {true, true};
  // Every task before this one is asked or skipped (both are final within a generation).
  std::size_t ask_from_ = 0;
  // Every task before this one is told or skipped (final too): the generation is complete when
  // it reaches the end. Keeps a tell from rescanning the generation.
  std::size_t open_from_ = 0;
  // What MarkSkipped reads (members, the optimizers' state, the generation) may have changed
  // since it last ran; without such a change it would mark nothing new.
  bool skips_stale_ = true;
  std::vector<Member> members_[2];
  std::vector<Task> tasks_;
  // Joint mode: the elites of the generation being started, by slot, with the pair and evaluation
  // they carry from the generation before (BreedJointGeneration fills it, StartGeneration uses it).
  struct Carried {
    int slot = 0;
    v1::EvaluationPair pair;
    v1::Evaluation evaluation;
  };
  std::vector<Carried> carried_;
  std::optional<v1::Genome> previous_best_[2];
  std::optional<BestPair> best_pair_;
};

}  // namespace coevo::opt
