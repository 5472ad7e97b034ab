// What a study found: its runs per robot and arm, the measures of their best pairs, the rank tests
// between arms with Holm's correction, and the Markdown of its tables (paper.md, the section
// `coevo paper --markdown` writes into RESULTS.md).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "api/experiments/statistics.h"
#include "api/study/design.h"
#include "api/study/run_files.h"
#include "coevo/v1/experiment.pb.h"

namespace coevo::study {

// What a run's best pair did beyond its fitness: the measures the study tests besides it.
struct RunMeasures {
  std::optional<double> net_cm;          // from the settled start (best.json)
  std::optional<double> second_half_cm;  // over the second half of the run
  std::optional<double> second_engine_cm;  // in sim::SecondEngineParams (second_engine.json)
  std::optional<double> turned_cm;         // turned about the vertical, sim::TurnedParams (turned.json)
};

// A best pair locomotes when the second half of its run covers at least this share of its net
// distance: a steady gait covers half, a single fold or fall forward at the start none.
inline constexpr double kLocomotionShare = 0.25;
inline std::optional<bool> Locomotes(const RunMeasures& m) {
  if (!m.net_cm || !m.second_half_cm) return std::nullopt;
  return *m.net_cm > 0 && *m.second_half_cm >= kLocomotionShare * *m.net_cm;
}

// A run's best distance so far after `evaluations` evaluations (its last generation that ended
// within them); nullopt when no generation did.
inline std::optional<double> BestSoFarAt(const RunCurve& r, std::uint64_t evaluations) {
  std::optional<double> best;
  for (size_t g = 0; g < r.evaluations.size() && g < r.best_so_far.size(); ++g) {
    if (static_cast<std::uint64_t>(r.evaluations[g]) <= evaluations) best = r.best_so_far[g];
  }
  return best;
}

// What the study keeps of one arm of one robot: its completed runs.
struct ArmRuns {
  std::vector<RunCurve> runs;
  std::vector<RunMeasures> measures;  // one per run
  int missing = 0;
  std::vector<double> Finals() const {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.summary.best_distance_cm());
    return v;
  }
  // What the runs took together, as their summary.json files record it.
  double WallSeconds() const {
    double total = 0;
    for (const auto& r : runs) total += r.summary.wall_s();
    return total;
  }
  // The evaluations per second of each timed run (its evaluations over its own wall time).
  std::vector<double> Rates() const {
    std::vector<double> v;
    for (const auto& r : runs) {
      if (r.summary.wall_s() > 0) v.push_back(static_cast<double>(r.summary.evaluations()) / r.summary.wall_s());
    }
    return v;
  }
  // The same best pairs re-simulated at the check physics (of the runs that recorded it).
  std::vector<double> CheckFinals() const {
    std::vector<double> v;
    for (const auto& r : runs) {
      if (r.summary.has_best_check_distance_cm()) v.push_back(r.summary.best_check_distance_cm());
    }
    return v;
  }
  template <typename Field>
  std::vector<double> Of(Field field) const {
    std::vector<double> v;
    for (const auto& m : measures) {
      if (const std::optional<double> x = m.*field; x) v.push_back(*x);
    }
    return v;
  }
  // "k of n" runs whose best pair locomotes, of the runs that recorded both distances.
  std::string LocomotingShare() const {
    int yes = 0, known = 0;
    for (const auto& m : measures) {
      if (const std::optional<bool> l = Locomotes(m); l) {
        ++known;
        yes += *l ? 1 : 0;
      }
    }
    return known == 0 ? "-" : absl::StrCat(yes, " of ", known);
  }
};

// What the tests compare: the runs' best distances, the same pairs at the check physics (a verdict
// that rests on the solver's error does not hold there), over the second half of the run (what a
// fold at the start does not earn), in a second engine (a verdict about the robots, not about
// one model of their physics) and turned by 45° (a verdict about the robots, not about the axes of
// the contact model's friction).
enum Measure : size_t { kBestDistance = 0, kCheckDistance = 1, kSecondHalf = 2, kSecondEngine = 3, kTurned = 4 };
inline constexpr size_t kMeasureCount = 5;
inline constexpr const char* kMeasureLabels[] = {"the best distance", "at the check physics", "over the second half",
                                          "in the second engine", "turned 45°"};

// The values `arm` (`read_at`'s budget when it is not the arm itself) gives the tests under measure
// `m`; nullopt when that is not testable: a best pair part way through a run under any measure
// but the best distance.
std::optional<std::vector<double>> MeasureOf(const StudyOptions& f, const ArmRuns& arm, ArmIndex arm_index,
                                             ArmIndex read_at, Measure m);

struct RobotResult {
  std::string robot;
  std::string dir;               // its runs' study directory
  v1::SimulationParams physics;  // resolved, as its runs' specs hold it
  std::array<ArmRuns, kArmCount> arms;
  bool HasRuns() const {
    return std::any_of(arms.begin(), arms.end(), [](const ArmRuns& a) { return !a.runs.empty(); });
  }
};

struct TestResult {
  // The rank test: Mann-Whitney's U of the first arm, or for a paired comparison the Wilcoxon
  // signed-rank W+ of the pairs by seed index.
  double statistic = std::numeric_limits<double>::quiet_NaN();
  double p = std::numeric_limits<double>::quiet_NaN();  // its two-sided p-value
  std::string method;                                   // as the tables print it
  bool paired = false;
  bool first_ahead = false;  // the direction a verdict reads: A12 above 0.5 (W+ above its mean)
  // A paired comparison's a12 is the matched-pairs rank-biserial on A12's scale, its
  // median_difference the median of the pairs' differences and its ci a bootstrap of the pairs.
  double a12 = std::numeric_limits<double>::quiet_NaN();
  api::Interval ci{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  double median_difference = std::numeric_limits<double>::quiet_NaN();
  double p_holm = std::numeric_limits<double>::quiet_NaN();
  bool tested = false;
  bool testable = true;  // false: the measure has no value part way through a run
  size_t n_first = 0, n_second = 0;  // the runs tested of each arm (of a paired comparison, its pairs)
};

// Per measure and comparison, a test per robot.
using StudyTests = std::array<std::array<std::vector<TestResult>, kComparisonCount>, kMeasureCount>;

// The tests of every measure and comparison, robot by robot, with Holm's correction per measure
// over every comparison and robot tested.
StudyTests RunTests(const StudyOptions& f, const std::vector<RobotResult>& results);

// "better", "worse" or "no difference detected" at kAlpha after Holm; "-" when not tested.
std::string Verdict(const TestResult& t);
// "verdict (p Holm, A12, difference [CI] cm)".
std::string VerdictCell(const TestResult& t);

// The tests of one measure: a row per comparison and robot, but for the comparisons one of whose
// arms has no run yet, which a line after the table counts per robot.
std::string TestsTable(const StudyOptions& f, const std::vector<RobotResult>& results,
                       const std::array<std::vector<TestResult>, kComparisonCount>& tests);
// Per robot, how a measure of the same best pairs (every arm's) agrees with their distances at the
// run's physics: Spearman's rho of the two, and the median ratio, its column named "median distance
// `where` / at the run's physics" (the second engine's measure: "in the second engine").
std::string AgreementTable(const std::vector<RobotResult>& results, std::optional<double> RunMeasures::*measure,
                           const std::string& where);
// The evaluations the missing runs would make, and the hours they would take at the evaluations
// per second that the completed runs of their arm (else of their robot) recorded.
std::string RemainingWork(const StudyOptions& f, const std::vector<RobotResult>& results);
// The study's section: budgets, physics, the final bests beside their impulses, check, second-half
// and second-engine distances, the tests, the verdicts and the figures, with links relative to
// `link_dir`.
std::string PaperSection(const StudyOptions& f, const std::vector<RobotResult>& results,
                         const StudyTests& tests, const std::string& study_dir, const std::string& link_dir);
// Every run's best beside its impulse, its check, second-half and second-engine distances.
std::string RunsTable(const std::vector<RobotResult>& results);
// The study's paper.md, in `study_dir`: its section and every run.
std::string StudyDocument(const StudyOptions& f, const std::vector<RobotResult>& results, const StudyTests& tests,
                          const std::string& study_dir);
// Writes `section` into `path` between its markers: replacing what is between them when the file
// has them, appending them with the section when it has not, creating the file when it is missing.
absl::Status WriteMarkdownSection(const std::string& path, const std::string& key, const std::string& section);

}  // namespace coevo::study
