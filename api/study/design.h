// A study's design: its arms (the paper's three and the ablations), the comparisons between them,
// their seeds and budgets, and the keys that name a study's directories. What the study found is
// api/study/tables.h; how its runs are made and read back, api/study/runs.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/sim.pb.h"

namespace coevo::study {

// What `coevo paper` studies: robots x arms x seeds at one budget, each robot at its physics.
struct StudyOptions {
  int seeds = 10;                 // per arm and robot, 1..kSeedsPerArm - 1
  unsigned generations = 100;     // of the paper's protocol
  unsigned population = 60;       // of each population
  std::optional<unsigned> steps;  // control steps of every run, else the physics' (or the default)
  v1::SimulationParams physics;                              // of the robots robot_physics leaves out
  std::map<std::string, v1::SimulationParams> robot_physics;  // a robot's own
  std::vector<std::string> robots = {"worm5", "linear7", "quadruped16", "spider17"};
  bool ablations = false;  // also the arms that separate the search space from the method
  // The arms whose missing runs are run (Arm::id); empty: every arm of the design. The others'
  // completed runs are read and tabulated all the same, so a study can be run arm by arm (or on
  // several machines, an arm each) into one directory.
  std::vector<std::string> run_arms;
  // The seeds whose missing runs are run: shard `shard_index` of `shard_count` (1-based) runs
  // seeds shard_index, shard_index + shard_count, ... Whole seeds, so that the ablation from the
  // co-evolved pose stays with the co-evolution it starts from and every machine of a study shared
  // over `shard_count` of them fills all arms alike; the other seeds' completed runs are read.
  int shard_index = 1;
  int shard_count = 1;
};

struct PaperFigure {
  const char* robot;
  double controllers_cm;
  double coevolution_cm;
};
inline constexpr unsigned kPaperGenerations = 100, kPaperPopulation = 60;  // its Tables I and II
inline constexpr PaperFigure kPaper[] = {{"worm5", 20.96, 54.48},
                                  {"linear7", 37.45, 65.48},
                                  {"quadruped16", 42.56, 69.64},
                                  {"spider17", 31.80, 94.58}};

// The study's three arms. Co-evolution evaluates both populations every generation, so it makes
// twice the evaluations of controllers alone at the same generations; the third arm gives the
// controllers alone the co-evolution's number of evaluations (twice the generations).
struct Arm {
  const char* id;     // in run directory names
  const char* short_label;
  v1::ExperimentMode mode;
  unsigned generation_factor;
  v1::ConfigurationOptimizer configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_UNSPECIFIED;
};

// The ablations (--ablations) give the controllers alone the co-evolution's evaluations from
// another starting pose: the one the co-evolution run of the same seed index found (its best
// pair's motion sequence applied to the base), or one a random motion sequence makes. Co-evolution
// that beats the first is more than a searched starting pose; a random pose that beats the base
// says any pose change helps. The third ablation co-evolves the controllers against configurations
// that learn nothing (CONFIGURATION_OPTIMIZER_RANDOM: motion sequences drawn anew every
// generation): co-evolution that beats it gains from evolving the configuration, not from
// varying it. The fourth searches the same two parts as one genome (MODE_JOINT: one GA breeds
// each pair as one individual, at the co-evolution's evaluations): co-evolution that beats it
// gains from being cooperative, not merely from searching the pose as well.
inline constexpr Arm kArms[] = {
    {"controllers", "controllers", v1::MODE_CONTROLLERS, 1},
    {"coevolution", "co-evolution", v1::MODE_COEVOLUTION, 1},
    {"controllers-equal", "controllers, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"controllers-coevolved-pose", "controllers from the co-evolved pose, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"controllers-random-pose", "controllers from a random pose, equal evaluations", v1::MODE_CONTROLLERS, 2},
    {"coevolution-random-configurations", "co-evolution against random configurations", v1::MODE_COEVOLUTION, 1,
     v1::CONFIGURATION_OPTIMIZER_RANDOM},
    {"joint", "one GA over the joint genome, equal evaluations", v1::MODE_JOINT, 2},
};
inline constexpr size_t kArmCount = std::size(kArms);
enum ArmIndex : size_t {
  kControllers = 0,
  kCoevolution = 1,
  kControllersEqual = 2,
  kCoevolvedPose = 3,
  kRandomPose = 4,
  kRandomConfigurations = 5,
  kJoint = 6
};
inline constexpr size_t kPaperArmCount = 3;  // the arms before the ablations

// The pairs of arms compared: first against second, the first read at the evaluations of
// `first_read_at`'s budget (its best so far then; the first arm itself: at its end), so that arms
// of different budgets also compare at equal evaluations. Reading part way is possible for the
// best distance only: a run keeps no other best pair than its last. A paired comparison's second
// arm depends on the first seed index by seed index (the controllers from the co-evolved pose start
// from the pose its co-evolution found), so it is tested pair by pair rather than as two samples.
struct Comparison {
  ArmIndex first, second, first_read_at;
  const char* label;
  bool paired = false;
};
enum ComparisonIndex : size_t { kPrimary = 0, kProtocol = 1, kCoevolutionEarly = 2, kAA = 3, kLonger = 4, kFirstAblation = 5 };
inline constexpr Comparison kComparisons[] = {
    {kCoevolution, kControllersEqual, kCoevolution,
     "co-evolution against controllers at equal evaluations (the primary endpoint)"},
    {kCoevolution, kControllers, kCoevolution, "co-evolution against controllers, the paper's protocol (equal generations)"},
    {kCoevolution, kControllers, kControllers,
     "co-evolution at the protocol's controllers' evaluations (half its budget) against them"},
    {kControllersEqual, kControllers, kControllers,
     "A/A: controllers at equal evaluations, read at the protocol's budget, against the protocol's controllers"},
    {kControllersEqual, kControllers, kControllersEqual, "controllers: twice the generations against the paper's protocol"},
    {kCoevolution, kCoevolvedPose, kCoevolution, "ablation: co-evolution against controllers from its own best pose",
     true},
    {kCoevolution, kRandomPose, kCoevolution, "ablation: co-evolution against controllers from a random pose"},
    {kCoevolvedPose, kControllersEqual, kCoevolvedPose,
     "ablation: controllers from the co-evolved pose against controllers from the base"},
    {kRandomPose, kControllersEqual, kRandomPose, "ablation: controllers from a random pose against controllers from the base"},
    {kCoevolution, kRandomConfigurations, kCoevolution, "ablation: co-evolution against co-evolution with random configurations"},
    {kCoevolution, kJoint, kCoevolution, "ablation: co-evolution against one GA over the joint genome"},
};
inline constexpr size_t kComparisonCount = std::size(kComparisons);

size_t ArmCount(const StudyOptions& f);
// Whether arm `a`'s missing runs are run (StudyOptions::run_arms).
bool RunsArm(const StudyOptions& f, size_t a);
// Whether seed `seed`'s missing runs are run (StudyOptions::shard_index of shard_count).
bool RunsSeed(const StudyOptions& f, int seed);
// "K/N" read into shard_index and shard_count: 1 <= K <= N, and N at most the seeds (a shard with
// no seed would run nothing). INVALID_ARGUMENT names `flag` and the reason.
absl::Status ParseShard(const std::string& text, const std::string& flag, StudyOptions* f);
// run_arms checked: each an arm of the design (an ablation's needs `ablations`), named once.
// INVALID_ARGUMENT names `flag` and lists the arms.
absl::Status ValidateRunArms(const StudyOptions& f, const std::string& flag);
size_t ComparisonCount(const StudyOptions& f);
inline constexpr double kAlpha = 0.05;

// The arms' seeds are disjoint (controllers 1..N, co-evolution 1001.., controllers at equal
// evaluations 2001..), so that the arms are the independent samples the rank test assumes: with
// a shared seed, the controllers at equal evaluations would repeat the protocol's run for its
// first generations, and the co-evolution would start from the same controllers.
inline constexpr int kSeedsPerArm = 1000;
int ArmSeed(size_t arm, int k);
inline constexpr std::uint64_t kBootstrapSeed = 1;

const PaperFigure* PaperFigureOf(const std::string& robot);

// An arm's generations: its factor times --generations; the joint arm's, as many as its
// evaluations allow (its kept elites are not evaluated again: 66 of 20 pairs at 800 evaluations).
std::uint64_t ArmGenerations(const StudyOptions& f, const Arm& arm);

std::uint64_t ArmEvaluations(const StudyOptions& f, const Arm& arm);

std::string ArmBudget(const StudyOptions& f, const Arm& arm);

// FNV-1a of `bytes`, lower 32 bits in 8 hex digits: stable across platforms and versions, for
// directory names.
std::string Hash8(const std::string& bytes);

// "" for the default physics; otherwise "-{rate}hz-{iterations}it" and, when any other field differs
// from its default, "-x" and 8 hex digits of a hash of those fields. The control steps are the
// key's own "-s" part.
std::string PhysicsKey(const v1::SimulationParams& given);

// The physics `robot` runs at: its own --params ROBOT=FILE, or the study's.
const v1::SimulationParams& PhysicsOf(const StudyOptions& f, const std::string& robot);

// The control steps of `robot`'s runs when --steps or its --params file sets them.
std::optional<unsigned> StepsOf(const StudyOptions& f, const std::string& robot);
std::string GenerationsKey(const StudyOptions& f);

// The directory under --out that holds `robot`'s runs: one per budget and physics (its control
// steps as "-sS"), so that studies accumulate side by side and never mix, and a robot's runs are
// reused by any study of that budget that runs it at the same physics.
std::string BudgetKey(const StudyOptions& f, const std::string& robot);
bool OnePhysics(const StudyOptions& f);

// The study's own key (its paper.md's directory, its --markdown markers): the robots' directory when
// they all run at one physics; otherwise "gG-pP[-sS]-per-robot-x" and a hash of the robots' keys.
std::string StudyKey(const StudyOptions& f);

// The spec of one run: the budget in generations and in evaluations (they end together).
v1::ExperimentSpec ArmSpec(const StudyOptions& f, const std::string& robot, const Arm& arm, int seed);

}  // namespace coevo::study
