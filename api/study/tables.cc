#include "api/study/tables.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include "absl/strings/str_join.h"
#include "api/study/text.h"
#include "io/message_file.h"
#include "sim/params.h"

namespace coevo::study {

using api::Quantile;

// The tables name the turn as "45°" (headers, kMeasureLabels, text).
static_assert(sim::kTurnedCheckDeg == 45, "the tables' headers say 45°");

namespace {

// The value run `i` of `arm` gives measure `m` (read at `read_at`'s budget when that is not the arm
// itself: its best distance so far then); nullopt when the run did not record it.
std::optional<double> RunValue(const StudyOptions& f, const ArmRuns& arm, size_t i, ArmIndex arm_index,
                               ArmIndex read_at, Measure m) {
  const RunCurve& run = arm.runs[i];
  const RunMeasures measures = i < arm.measures.size() ? arm.measures[i] : RunMeasures{};
  if (read_at != arm_index) return BestSoFarAt(run, ArmEvaluations(f, kArms[read_at]));
  switch (m) {
    case kBestDistance: return run.summary.best_distance_cm();
    case kCheckDistance:
      if (run.summary.has_best_check_distance_cm()) return run.summary.best_check_distance_cm();
      return std::nullopt;
    case kSecondHalf: return measures.second_half_cm;
    case kSecondEngine: return measures.second_engine_cm;
    case kTurned: return measures.turned_cm;
  }
  return std::nullopt;
}

// Whether measure `m` can be read of `arm_index` at `read_at`'s budget: only the best distance can,
// part way through a run.
bool Readable(ArmIndex arm_index, ArmIndex read_at, Measure m) { return read_at == arm_index || m == kBestDistance; }

// The values of a paired comparison's two arms, pair by pair: the runs of the same seed index (a
// run's seed modulo kSeedsPerArm; the first run of an index, should two share it) that both have
// the measure, in the order of the seed indices.
std::pair<std::vector<double>, std::vector<double>> PairsBySeed(const StudyOptions& f, const RobotResult& r,
                                                                const Comparison& cmp, Measure m) {
  auto by_seed = [&](ArmIndex a, ArmIndex read_at) {
    std::map<std::uint64_t, double> values;
    const ArmRuns& arm = r.arms[a];
    for (size_t i = 0; i < arm.runs.size(); ++i) {
      if (const std::optional<double> v = RunValue(f, arm, i, a, read_at, m); v) {
        values.emplace(arm.runs[i].summary.seed() % kSeedsPerArm, *v);
      }
    }
    return values;
  };
  const std::map<std::uint64_t, double> first = by_seed(cmp.first, cmp.first_read_at);
  const std::map<std::uint64_t, double> second = by_seed(cmp.second, cmp.second);
  std::pair<std::vector<double>, std::vector<double>> pairs;
  for (const auto& [seed, x] : first) {
    if (const auto y = second.find(seed); y != second.end()) {
      pairs.first.push_back(x);
      pairs.second.push_back(y->second);
    }
  }
  return pairs;
}

}  // namespace

std::optional<std::vector<double>> MeasureOf(const StudyOptions& f, const ArmRuns& arm, ArmIndex arm_index,
                                             ArmIndex read_at, Measure m) {
  if (!Readable(arm_index, read_at, m)) return std::nullopt;
  std::vector<double> values;
  for (size_t i = 0; i < arm.runs.size(); ++i) {
    if (const std::optional<double> v = RunValue(f, arm, i, arm_index, read_at, m); v) values.push_back(*v);
  }
  return values;
}

StudyTests RunTests(const StudyOptions& f, const std::vector<RobotResult>& results) {
  StudyTests tests;
  for (size_t m = 0; m < kMeasureCount; ++m) {
    const Measure measure = static_cast<Measure>(m);
    std::vector<double> p;
    for (size_t c = 0; c < kComparisonCount; ++c) {
      const Comparison& cmp = kComparisons[c];
      for (const auto& r : results) {
        TestResult t;
        t.paired = cmp.paired;
        std::optional<std::vector<double>> x, y;
        if (Readable(cmp.first, cmp.first_read_at, measure)) {
          if (cmp.paired) {
            std::tie(x, y) = PairsBySeed(f, r, cmp, measure);
          } else {
            x = MeasureOf(f, r.arms[cmp.first], cmp.first, cmp.first_read_at, measure);
            y = MeasureOf(f, r.arms[cmp.second], cmp.second, cmp.second, measure);
          }
        }
        t.testable = x && y;
        if (t.testable) {
          t.n_first = x->size();
          t.n_second = y->size();
        }
        if (x && y && !x->empty() && !y->empty()) {
          t.tested = true;
          if (cmp.paired) {
            // Every figure of the row pair by pair: the effect and the difference of the pairs,
            // the interval from the pairs resampled as pairs.
            const api::SignedRank w = api::WilcoxonSignedRank(*x, *y);
            std::vector<double> differences(x->size());
            for (size_t i = 0; i < x->size(); ++i) differences[i] = (*x)[i] - (*y)[i];
            t.statistic = w.w_plus;
            t.p = w.p;
            t.method = absl::StrCat(w.Method(), ", paired by seed");
            t.a12 = w.Effect();
            t.median_difference = api::Median(differences);
            t.ci = api::BootstrapMedian(differences, 0.95, api::kBootstrapResamples, kBootstrapSeed);
            t.first_ahead = w.w_plus > w.expected;
          } else {
            const api::MannWhitney u = api::MannWhitneyU(*x, *y);
            t.statistic = u.u;
            t.p = u.p;
            t.method = u.Method();
            t.a12 = api::VarghaDelaneyA12(*x, *y);
            t.median_difference = api::Median(*x) - api::Median(*y);
            t.ci = api::BootstrapMedianDifference(*x, *y, 0.95, api::kBootstrapResamples, kBootstrapSeed);
            t.first_ahead = t.a12 > 0.5;
          }
        }
        p.push_back(t.tested ? t.p : std::numeric_limits<double>::quiet_NaN());
        tests[m][c].push_back(t);
      }
    }
    const std::vector<double> adjusted = api::HolmAdjust(p);
    for (size_t c = 0; c < kComparisonCount; ++c) {
      for (size_t i = 0; i < results.size(); ++i) tests[m][c][i].p_holm = adjusted[c * results.size() + i];
    }
  }
  return tests;
}

std::string Verdict(const TestResult& t) {
  if (!t.tested || std::isnan(t.p_holm)) return "-";
  if (t.p_holm >= kAlpha) return "no difference detected";
  return t.first_ahead ? "better" : "worse";
}

std::string VerdictCell(const TestResult& t) {
  if (!t.tested) return "-";
  return absl::StrCat("**", Verdict(t), "** (p ", Format(t.p_holm, "%.3g"), " after Holm, A12 ", Format(t.a12, "%.2f"),
                      ", ", Format(t.median_difference, "%+.2f"), " cm [", Format(t.ci.low, "%.2f"), ", ",
                      Format(t.ci.high, "%.2f"), "])");
}

namespace {

// False while one of the comparison's arms has no run (an arm not run so far): such a comparison
// is left out of the tables, which count it instead.
bool BothArmsHaveRuns(const RobotResult& r, const Comparison& c) {
  return !r.arms[c.first].runs.empty() && !r.arms[c.second].runs.empty();
}

// What the rows can call a difference at all: the smallest A12 (of a paired row, the paired
// effect) whose test, without ties, reaches alpha before the correction and at alpha / family,
// Holm's strictest step. A reader of "no difference detected" learns which effects the runs
// could not have shown.
std::string DetectableEffects(const std::set<std::pair<size_t, size_t>>& sample_sizes,
                              const std::set<size_t>& pair_counts, int family) {
  if (family == 0 || (sample_sizes.empty() && pair_counts.empty())) return "";
  auto effect = [](double smallest) {
    return std::isnan(smallest)
               ? std::string("none (not even 1)")
               : absl::StrCat(Format(smallest, "%.3f"), " (", Format(1 - smallest, "%.3f"), " or less)");
  };
  std::vector<std::string> parts;
  for (auto it = sample_sizes.rbegin(); it != sample_sizes.rend(); ++it) {
    const int m = static_cast<int>(it->first), n = static_cast<int>(it->second);
    parts.push_back(absl::StrCat("with ", m, " runs against ", n, ", ", effect(api::SmallestSignificantA12(m, n, kAlpha)),
                                 " before Holm's correction and ",
                                 effect(api::SmallestSignificantA12(m, n, kAlpha / family)), " at alpha / ", family,
                                 ", its strictest step"));
  }
  for (auto it = pair_counts.rbegin(); it != pair_counts.rend(); ++it) {
    const int n = static_cast<int>(*it);
    parts.push_back(absl::StrCat("a paired row of ", n, " pairs (the signed-rank test, its paired effect), ",
                                 effect(api::SmallestSignificantSignedRankEffect(n, kAlpha)), " before and ",
                                 effect(api::SmallestSignificantSignedRankEffect(n, kAlpha / family)), " at alpha / ",
                                 family));
  }
  return absl::StrCat("The smallest effect a row can call a difference (no ties; exact up to ", api::kMannWhitneyExactMax,
                      " runs an arm or pairs, the normal approximation above): ",
                      absl::StrJoin(parts, "; "), ".\n");
}

}  // namespace

std::string TestsTable(const StudyOptions& f, const std::vector<RobotResult>& results,
                       const std::array<std::vector<TestResult>, kComparisonCount>& tests) {
  std::string s =
      "| robot | first against second | runs | U (W+) | p | method | p after Holm | A12 | difference of medians [95% CI] "
      "(cm) | verdict |\n|---|---|---:|---:|---:|---|---:|---:|---:|---|\n";
  // A comparison one of whose arms has no run yet (an arm not run so far) is counted, not shown:
  // a row of dashes per such comparison and measure would bury the rows that say something.
  std::vector<int> not_run(results.size(), 0);
  int family = 0;  // the p-values Holm's correction adjusted together: every row with a p
  std::set<std::pair<size_t, size_t>> sample_sizes;  // of the two-sample rows tested
  std::set<size_t> pair_counts;                      // of the paired rows tested
  for (size_t c = 0; c < ComparisonCount(f); ++c) {
    for (size_t i = 0; i < results.size(); ++i) {
      const TestResult& t = tests[c][i];
      if (t.tested && !std::isnan(t.p)) ++family;
      // The threshold is the same for m against n as for n against m: named once, larger first.
      if (t.tested && !t.paired) sample_sizes.insert({std::max(t.n_first, t.n_second), std::min(t.n_first, t.n_second)});
      if (t.tested && t.paired) pair_counts.insert(t.n_first);
      if (!BothArmsHaveRuns(results[i], kComparisons[c])) {
        ++not_run[i];
        continue;
      }
      absl::StrAppend(&s, "| ", results[i].robot, " | ", kComparisons[c].label, " | ");
      if (!t.testable) {
        absl::StrAppend(&s, "- | no best pair kept part way | - | - | - | - | - | - |\n");
        continue;
      }
      absl::StrAppend(&s, t.n_first, " / ", t.n_second, " | ");
      if (!t.tested) {
        absl::StrAppend(&s, "- | - | - | - | - | - | - |\n");
        continue;
      }
      absl::StrAppend(&s, Format(t.statistic, "%g"), " | ", Format(t.p, "%.3g"), " | ", t.method, " | ",
                      Format(t.p_holm, "%.3g"), " | ", Format(t.a12, "%.2f"), " | ",
                      Format(t.median_difference, "%+.2f"), " [", Format(t.ci.low, "%.2f"), ", ",
                      Format(t.ci.high, "%.2f"), "] | ", Verdict(t), " |\n");
    }
  }
  std::string left_out;
  for (size_t i = 0; i < results.size(); ++i) {
    if (not_run[i] == 0) continue;
    absl::StrAppend(&left_out, left_out.empty() ? "" : ", ", not_run[i], not_run[i] == 1 ? " comparison" : " comparisons",
                    " of ", results[i].robot);
  }
  if (!left_out.empty()) absl::StrAppend(&s, "\nNot shown, for want of a run in one of their arms: ", left_out, ".\n");
  absl::StrAppend(&s, "\nHolm's family in this table: ", family, family == 1 ? " comparison" : " comparisons",
                  " (every row with a p-value).\n");
  absl::StrAppend(&s, DetectableEffects(sample_sizes, pair_counts, family));
  return s;
}

std::string AgreementTable(const std::vector<RobotResult>& results, std::optional<double> RunMeasures::*measure,
                           const std::string& where) {
  std::string s = absl::StrCat("| robot | best pairs | Spearman rho | median distance ", where,
                               " / at the run's physics |\n|---|---:|---:|---:|\n");
  for (const auto& r : results) {
    std::vector<double> here, there, ratio;
    for (const auto& arm : r.arms) {
      for (size_t k = 0; k < arm.runs.size(); ++k) {
        const std::optional<double>& measured = arm.measures[k].*measure;
        if (!measured) continue;
        here.push_back(arm.runs[k].summary.best_distance_cm());
        there.push_back(*measured);
        if (here.back() > 0) ratio.push_back(there.back() / here.back());
      }
    }
    absl::StrAppend(&s, "| ", r.robot, " | ", here.size(), " | ",
                    here.size() >= 3 ? Format(api::SpearmanRho(here, there), "%.2f") : "-", " | ",
                    ratio.empty() ? "-" : Format(Quantile(ratio, 0.5), "%.2f"), " |\n");
  }
  return s;
}

std::string RemainingWork(const StudyOptions& f, const std::vector<RobotResult>& results) {
  double evaluations = 0, seconds = 0;
  int untimed = 0;
  for (const auto& r : results) {
    std::array<std::vector<double>, kArmCount> arm_rates;
    std::vector<double> robot_rates;
    for (size_t a = 0; a < kArmCount; ++a) {
      arm_rates[a] = r.arms[a].Rates();
      robot_rates.insert(robot_rates.end(), arm_rates[a].begin(), arm_rates[a].end());
    }
    for (size_t a = 0; a < kArmCount; ++a) {
      const ArmRuns& arm = r.arms[a];
      if (arm.missing == 0) continue;
      // Medians of the runs' own rates: a run slowed by other work on its machine does not set the estimate.
      const double rate = !arm_rates[a].empty()  ? api::Median(arm_rates[a])
                          : !robot_rates.empty() ? api::Median(robot_rates)
                                                 : 0;
      const double more = static_cast<double>(arm.missing) * static_cast<double>(ArmEvaluations(f, kArms[a]));
      evaluations += more;
      if (rate > 0) {
        seconds += more / rate;
      } else {
        untimed += arm.missing;
      }
    }
  }
  std::string s = absl::StrCat("They would make ", Format(evaluations, "%.0f"), " evaluations more");
  if (seconds > 0) {
    absl::StrAppend(&s, ": about ", ApproximateDuration(seconds),
                    " at the median evaluations per second of the completed runs of their arm (else of their ",
                    "robot), on the machine those ran on");
  }
  if (untimed > 0) {
    absl::StrAppend(&s, seconds > 0 ? "; " : " (", untimed, untimed == 1 ? " run" : " runs",
                    " of them with no timed run of their robot to time them by", seconds > 0 ? "" : ")");
  }
  return absl::StrCat(s, ".");
}

namespace {

// Whether `r`'s runs had the paper's fitness (the net distance from the settled start), so that
// the paper's figures can stand beside them.
bool PapersFitness(const RobotResult& r) { return r.physics.distance_from_step() == 0; }

// The engines of the robots' runs, "mujoco newton at 960 Hz" (each once, in the robots' order).
std::string EngineLabelsOf(const std::vector<RobotResult>& results) {
  std::vector<std::string> labels;
  for (const auto& r : results) {
    const std::string label =
        absl::StrCat(sim::EngineLabel(r.physics), " at ", Format(1.0 / r.physics.timestep_s(), "%.4g"), " Hz");
    if (std::find(labels.begin(), labels.end(), label) == labels.end()) labels.push_back(label);
  }
  return absl::StrJoin(labels, "; ");
}

// The arms, their budgets and seeds.
std::string ArmsParagraph(const StudyOptions& f) {
  std::string s = absl::StrCat(
      "Budget `", StudyKey(f), "`: ", f.generations, " generations of ", f.population,
      " per population (the paper: 100 of 60), ", f.seeds, " seeds per arm and robot. The arms:\n\n",
      "- **controllers**: the controllers alone on the robot's fixed configuration, the paper's first test: ",
      ArmBudget(f, kArms[kControllers]), ";\n",
      "- **co-evolution**: the configuration and the controllers, the paper's second test: ",
      ArmBudget(f, kArms[kCoevolution]), " (both populations are evaluated every generation);\n",
      "- **controllers, equal evaluations**: the controllers alone at the co-evolution's number of evaluations: ",
      ArmBudget(f, kArms[kControllersEqual]), f.ablations ? ";\n" : ".\n\n",
      f.ablations ? absl::StrCat("- **controllers from the co-evolved pose** (ablation): the controllers alone from the ",
                                 "pose that the co-evolution run of the same seed index found (its best pair's motion ",
                                 "sequence applied to the base): ", ArmBudget(f, kArms[kCoevolvedPose]), ";\n",
                                 "- **controllers from a random pose** (ablation): the controllers alone from the pose ",
                                 "a random motion sequence (drawn from the run's seed) makes: ",
                                 ArmBudget(f, kArms[kRandomPose]), ";\n",
                                 "- **co-evolution against random configurations** (ablation): the configurations ",
                                 "drawn anew every generation (they learn nothing), the controllers co-evolved against ",
                                 "them: ", ArmBudget(f, kArms[kRandomConfigurations]), ";\n",
                                 "- **one GA over the joint genome** (ablation): each individual a (motion sequence, ",
                                 "controller) pair, bred as one by the two GAs' operators (MODE_JOINT), its kept elites ",
                                 "not evaluated again, at the co-evolution's number of evaluations: ",
                                 ArmBudget(f, kArms[kJoint]), ".\n\n")
                  : std::string(),
      "Seeds ", ArmSeed(kControllers, 1), "..", ArmSeed(kControllers, f.seeds), ", ", ArmSeed(kCoevolution, 1), "..",
      ArmSeed(kCoevolution, f.seeds), " and ", ArmSeed(kControllersEqual, 1), "..", ArmSeed(kControllersEqual, f.seeds),
      f.ablations ? absl::StrCat(" (the ablations: ", ArmSeed(kCoevolvedPose, 1), ".., ", ArmSeed(kRandomPose, 1), ".., ",
                                 ArmSeed(kRandomConfigurations, 1), ".. and ", ArmSeed(kJoint, 1), "..)")
                  : std::string(),
      " respectively: disjoint, so that the arms are independent samples (a shared seed would make the controllers at ",
      "equal evaluations repeat the protocol's run for its first generations). ");
  return s;
}

// The physics of the runs, at the check and in the second engine: one line, or one per robot.
std::string PhysicsParagraph(const StudyOptions& f, const std::vector<RobotResult>& results) {
  std::string s;
  if (OnePhysics(f)) {
    const v1::SimulationParams& physics = results.front().physics;
    absl::StrAppend(&s, "Physics: ", PhysicsLine(physics), ". Check physics: ", CheckPhysicsLine(physics),
                    ". Second engine: ", PhysicsLine(sim::SecondEngineParams(physics)), ".\n\n");
  } else {
    absl::StrAppend(&s, "Physics, robot by robot (each robot's runs are in the directory of its budget and physics):\n\n");
    for (const auto& r : results) {
      absl::StrAppend(&s, "- ", r.robot, " (`", BudgetKey(f, r.robot), "`): ", PhysicsLine(r.physics),
                      "; check physics: ", CheckPhysicsLine(r.physics), "; second engine: ",
                      PhysicsLine(sim::SecondEngineParams(r.physics)), ".\n");
    }
    absl::StrAppend(&s, "\n");
  }
  return s;
}

// Every arm's final bests beside the paper's and the measures of the same best pairs.
std::string FinalBestsTable(const StudyOptions& f, const std::vector<RobotResult>& results) {
  std::string s;
  int missing = 0;
  for (const auto& r : results) {
    for (const auto& a : r.arms) missing += a.missing;
  }
  absl::StrAppend(
      &s, "#### Final best distances\n\n",
      "The best distance of each run, median [interquartile range] over its seeds; beside it, of the same best ",
      "pairs, the peak contact impulse (the largest single contact impulse of a physics step, kg*cm/s), the ",
      "distance at the check physics and the share kept there, the distance over the second half of the run, the ",
      "runs whose best pair locomotes (its second half covers at least ", Format(100 * kLocomotionShare, "%.0f"),
      "% of its net distance: a steady gait covers half, a single fold at the start none), the distance in the ",
      "second engine, and the distance with the robot turned 45° about the vertical. Wall time: all the runs of the row together, as their summary.json files record it; ",
      "evaluations/s: the median of the runs' own rates (a run slowed by other work on its machine does not pull it ",
      "down).\n\n",
      "| robot | arm | budget | runs | best distance (cm) | the paper (cm) | peak contact impulse | ",
      "at the check physics (cm) | kept | second half (cm) | locomotes | in the second engine (cm) | ",
      "turned 45° (cm) | wall time (s) | evaluations/s |\n",
      "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& r : results) {
    const PaperFigure* paper = PapersFitness(r) ? PaperFigureOf(r.robot) : nullptr;
    for (size_t a = 0; a < ArmCount(f); ++a) {
      const ArmRuns& arm = r.arms[a];
      std::vector<double> impulse, kept;
      for (const auto& run : arm.runs) {
        impulse.push_back(run.summary.best_peak_contact_impulse());
        if (run.summary.has_best_kept_fraction()) kept.push_back(run.summary.best_kept_fraction());
      }
      const std::vector<double> check = arm.CheckFinals();
      const double wall = arm.WallSeconds();
      const std::vector<double> rates = arm.Rates();
      std::string paper_cm = "-";
      if (paper && a == kControllers) paper_cm = Format(paper->controllers_cm, "%.2f");
      if (paper && a == kCoevolution) paper_cm = Format(paper->coevolution_cm, "%.2f");
      absl::StrAppend(&s, "| ", r.robot, " | ", kArms[a].short_label, " | ", ArmGenerations(f, kArms[a]), " x ",
                      f.population, " = ", ArmEvaluations(f, kArms[a]), " | ", arm.runs.size(),
                      arm.missing ? absl::StrCat(" of ", arm.runs.size() + arm.missing) : "", " | ",
                      MedianIqr(arm.Finals()), " | ", paper_cm, " | ", MedianIqr(impulse, "%.3g"), " | ",
                      MedianIqr(check), " | ", kept.empty() ? "-" : Format(Quantile(kept, 0.5), "%.2f"), " | ",
                      MedianIqr(arm.Of(&RunMeasures::second_half_cm)), " | ", arm.LocomotingShare(), " | ",
                      MedianIqr(arm.Of(&RunMeasures::second_engine_cm)), " | ",
                      MedianIqr(arm.Of(&RunMeasures::turned_cm)), " | ", arm.runs.empty() ? "-" : Format(wall, "%.0f"), " | ",
                      rates.empty() ? "-" : Format(api::Median(rates), "%.1f"), " |\n");
    }
  }
  if (missing > 0) {
    absl::StrAppend(&s, "\n", missing, " run", missing == 1 ? " is" : "s are",
                    " not there yet; the statistics are over the runs that are. ", RemainingWork(f, results), "\n");
  }

  return s;
}

// The tests of every measure, and how the engines rank the best pairs.
std::string TestsSections(const StudyOptions& f, const std::vector<RobotResult>& results, const StudyTests& tests) {
  std::string s;
  absl::StrAppend(
      &s, "\n#### Tests\n\n",
      "Per robot and comparison (first against second): the two-sided Mann-Whitney U test of the final best ",
      "distances (U of the first arm; exact null distribution without ties and up to ", api::kMannWhitneyExactMax,
      " runs an arm, the normal approximation with tie and continuity corrections otherwise), its p-value ",
      "adjusted by Holm's method over every comparison and robot of the table, the Vargha-Delaney A12 (the chance ",
      "that a run of the first arm beats one of the second; 0.5: none), and a 95% percentile bootstrap interval of ",
      "the difference of the medians (", api::kBootstrapResamples, " resamples, generator seed ", kBootstrapSeed,
      "). A first arm read at another arm's budget is its runs' best distance so far at that many evaluations. ",
      "A comparison whose second arm starts from what the first found (the controllers from the co-evolved pose ",
      "start from the best pose of the co-evolution of their seed index) is tested pair by pair instead: the ",
      "two-sided Wilcoxon signed-rank test of the runs of the seed indices both arms have (W+, the sum of the ranks ",
      "of the pairs the first arm wins; zero differences dropped; exact without zeros or ties and up to ",
      api::kSignedRankExactMax, " pairs); its A12 column is the matched-pairs rank-biserial correlation on A12's ",
      "scale (W+ / (n (n + 1) / 2); 0.5: none), its difference the median of the pairs' differences, its interval ",
      "from the pairs resampled as pairs. Verdict at alpha ", kAlpha, " after Holm: **better** or **worse** (the ",
      "first arm against the second, by the A12 column), or **no difference detected**.\n\n", TestsTable(f, results, tests[kBestDistance]),
      "\n#### Tests at the check physics\n\n",
      "The same tests on the same best pairs re-simulated at the check physics (Holm's correction over this table): ",
      "a difference found above that does not hold here rests on the solver's error rather than on the gaits. ",
      "Rows that read a run part way have no best pair to re-simulate.\n\n",
      TestsTable(f, results, tests[kCheckDistance]),
      "\n#### Tests over the second half of the run\n\n",
      "The same best pairs measured over the second half of their run only (at the runs' physics): locomotion, ",
      "which a single fold or fall forward at the start does not earn.\n\n",
      TestsTable(f, results, tests[kSecondHalf]),
      "\n#### Tests in the second engine\n\n",
      "The same best pairs re-simulated in the second engine (another model of the same robots' physics, at its ",
      "own converging setting, named under the budget above). A verdict that holds in both ",
      "engines is about the robots; one that holds in one is about that model.\n\n",
      TestsTable(f, results, tests[kSecondEngine]),
      "\nHow the two engines rank the best pairs:\n\n",
      AgreementTable(results, &RunMeasures::second_engine_cm, "in the second engine"),
      "\n#### Tests with the robot turned 45°\n\n",
      "The same best pairs re-simulated at the runs' physics with the robot turned 45° about the vertical ",
      "before it settles. On a flat, level floor the heading is no property of a gait: a ",
      "difference found above that is not detected here may rest on a contact model whose friction has axes that ",
      "do not turn with the robot (MuJoCo's default pyramidal cone bounds it along the world's x and y, so a ",
      "diagonal slip meets less of it; docs/PHYSICS.md), or on a rollout that the turn's rounding sends elsewhere.\n\n",
      TestsTable(f, results, tests[kTurned]), "\nHow the turn ranks the best pairs and what they keep:\n\n",
      AgreementTable(results, &RunMeasures::turned_cm, "turned"));

  return s;
}

// The verdicts of the primary, the protocol, the A/A and the ablation rows under every measure (those
// whose arms both have runs).
std::string VerdictsTable(const StudyOptions& f, const std::vector<RobotResult>& results, const StudyTests& tests) {
  std::string s;
  absl::StrAppend(&s, "\n#### Verdicts\n\n", "| robot | comparison");
  for (size_t m = 0; m < kMeasureCount; ++m) absl::StrAppend(&s, " | ", kMeasureLabels[m]);
  absl::StrAppend(&s, " |\n|---|---|");
  for (size_t m = 0; m < kMeasureCount; ++m) absl::StrAppend(&s, "---|");
  absl::StrAppend(&s, "\n");
  std::vector<size_t> verdict_rows = {kPrimary, kProtocol, kAA};
  for (size_t c = kFirstAblation; c < ComparisonCount(f); ++c) verdict_rows.push_back(c);
  for (size_t i = 0; i < results.size(); ++i) {
    for (const size_t c : verdict_rows) {
      if (!BothArmsHaveRuns(results[i], kComparisons[c])) continue;  // counted after the tests tables
      absl::StrAppend(&s, "| ", results[i].robot, " | ", kComparisons[c].label);
      for (size_t m = 0; m < kMeasureCount; ++m) absl::StrAppend(&s, " | ", VerdictCell(tests[m][c][i]));
      absl::StrAppend(&s, " |\n");
    }
  }
  return s;
}

// The paper's one run per robot beside this study's medians and verdicts.
std::string PaperBesideOurs(const StudyOptions& f, const std::vector<RobotResult>& results, const StudyTests& tests) {
  std::string s;
  absl::StrAppend(
      &s, "\nThe paper's one run per robot (PhysX, ", kPaperGenerations, " generations of ", kPaperPopulation,
      " per population) beside this study's medians [interquartile range] over its seeds (", EngineLabelsOf(results),
      ", ", f.generations, " generations of ", f.population, "), and the verdicts:\n\n",
      "| robot | the paper: controllers / co-evolution (cm) | here: controllers (cm) | here: co-evolution (cm) | ",
      "here, the paper's protocol | the primary endpoint: in one engine or in two |\n|---|---|---|---|---|---|\n");
  for (size_t i = 0; i < results.size(); ++i) {
    const PaperFigure* paper = PapersFitness(results[i]) ? PaperFigureOf(results[i].robot) : nullptr;
    const std::string v = Verdict(tests[kBestDistance][kProtocol][i]);
    std::string paper_cell = "-";
    if (paper) {
      paper_cell = absl::StrCat(Format(paper->controllers_cm, "%.2f"), " / ", Format(paper->coevolution_cm, "%.2f"),
                                ": co-evolution better");
    }
    const std::string here = Verdict(tests[kBestDistance][kPrimary][i]);
    const std::string there = Verdict(tests[kSecondEngine][kPrimary][i]);
    std::string engines = "-";
    if (here != "-" && there != "-") {
      engines = here == there ? absl::StrCat(here, " in both engines") : absl::StrCat(here, " here, ", there, " in the second engine");
    }
    absl::StrAppend(&s, "| ", results[i].robot, " | ", paper_cell, " | ", MedianIqr(results[i].arms[kControllers].Finals()),
                    " | ", MedianIqr(results[i].arms[kCoevolution].Finals()), " | ", v,
                    paper && v != "-" ? (v == "better" ? ": agrees" : ": differs") : "", " | ", engines, " |\n");
  }
  if (std::any_of(results.begin(), results.end(), [](const RobotResult& r) { return !PapersFitness(r); })) {
    absl::StrAppend(&s, "\nThe paper's figures are net distances over the whole run; a robot whose runs had another ",
                    "fitness (distance_from_step) is not set beside them.\n");
  }
  return s;
}

// The figures of every robot, linked relative to `link_dir`.
std::string FiguresSection(const std::vector<RobotResult>& results, const std::string& study_dir, const std::string& link_dir) {
  std::string s;
  absl::StrAppend(&s, "\n#### Figures\n\n",
                  "Median best distance so far against evaluations, with the interquartile range over seeds shaded ",
                  "(the paper's Figs. 6c-9c), and the final best of every run per arm (box: quartiles, bar: ",
                  "median, whiskers: smallest and largest). Every run: [`paper.md`](",
                  RelativeTo(study_dir + "/paper.md", link_dir), ").\n\n");
  for (const auto& r : results) {
    if (!r.HasRuns()) {
      absl::StrAppend(&s, "| ", r.robot, " |\n|---|\n| no completed run yet |\n\n");
      continue;
    }
    absl::StrAppend(&s, "| ", r.robot, " |  |\n|---|---|\n| ![", r.robot, "](",
                    RelativeTo(absl::StrCat(r.dir, "/", r.robot, ".png"), link_dir), ") | ![", r.robot,
                    " final bests](", RelativeTo(absl::StrCat(r.dir, "/", r.robot, "-box.png"), link_dir),
                    ") |\n\n");
  }
  return s;
}

}  // namespace

std::string PaperSection(const StudyOptions& f, const std::vector<RobotResult>& results,
                         const StudyTests& tests, const std::string& study_dir, const std::string& link_dir) {
  std::string s = ArmsParagraph(f);
  absl::StrAppend(&s, PhysicsParagraph(f, results));
  const bool papers = std::all_of(results.begin(), results.end(), [](const RobotResult& r) { return PapersFitness(r); });
  absl::StrAppend(
      &s, "**The primary endpoint**, declared before the runs: the final best distance (",
      papers ? "the paper's fitness" : "the runs' own fitness, named with their physics above", ") of ",
      "co-evolution against controllers at equal evaluations, at the runs' physics. Every other row is secondary. ",
      "Holm's correction runs over every comparison and robot of a table (", ComparisonCount(f),
      " comparisons a robot, among them the A/A row: two samples of the same search, which must show no difference; ",
      "each table of tests names the size of its family).\n\n");

  absl::StrAppend(&s, FinalBestsTable(f, results), TestsSections(f, results, tests), VerdictsTable(f, results, tests),
                  PaperBesideOurs(f, results, tests), FiguresSection(results, study_dir, link_dir));
  return s;
}

std::string RunsTable(const std::vector<RobotResult>& results) {
  std::string s =
      "| robot | arm | seed | best distance (cm) | peak contact impulse | at the check physics (cm) | kept | "
      "second half (cm) | in the second engine (cm) | turned 45° (cm) | evaluations | wall time (s) |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  auto cm = [](const std::optional<double>& x) { return x ? Format(*x, "%.2f") : std::string("-"); };
  for (const auto& r : results) {
    for (size_t a = 0; a < kArmCount; ++a) {
      for (size_t k = 0; k < r.arms[a].runs.size(); ++k) {
        const v1::RunSummary& m = r.arms[a].runs[k].summary;
        const RunMeasures& more = r.arms[a].measures[k];
        absl::StrAppend(&s, "| ", r.robot, " | ", kArms[a].short_label, " | ", m.seed(), " | ",
                        Format(m.best_distance_cm(), "%.2f"), " | ", Format(m.best_peak_contact_impulse(), "%.3g"),
                        " | ", m.has_best_check_distance_cm() ? Format(m.best_check_distance_cm(), "%.2f") : "-",
                        " | ", m.has_best_kept_fraction() ? Format(m.best_kept_fraction(), "%.2f") : "-", " | ",
                        cm(more.second_half_cm), " | ", cm(more.second_engine_cm), " | ", cm(more.turned_cm), " | ",
                        m.evaluations(), " | ",
                        Format(m.wall_s(), "%.1f"), " |\n");
      }
    }
  }
  return s;
}

absl::Status WriteMarkdownSection(const std::string& path, const std::string& key, const std::string& section) {
  const std::string begin = absl::StrCat("<!-- coevo paper ", key, ": begin (written by coevo paper --markdown) -->\n");
  const std::string end = absl::StrCat("<!-- coevo paper ", key, ": end -->\n");
  std::string text;
  const bool exists = std::filesystem::exists(path);
  if (exists) {
    if (auto s = io::ReadFile(path, &text); !s.ok()) return s;
  }
  const size_t b = text.find(begin);
  const size_t e = b == std::string::npos ? std::string::npos : text.find(end, b);
  if (b != std::string::npos && e != std::string::npos) {
    text = absl::StrCat(text.substr(0, b + begin.size()), section, text.substr(e));
  } else {
    if (!text.empty() && text.back() != '\n') text += "\n";
    absl::StrAppend(&text, text.empty() ? "" : "\n", begin, section, end);
  }
  return io::WriteFileAtomically(path, text);
}

std::string StudyDocument(const StudyOptions& f, const std::vector<RobotResult>& results, const StudyTests& tests,
                          const std::string& study_dir) {
  return absl::StrCat("# The paper's claim, tested (", StudyKey(f), ")\n\n", PaperSection(f, results, tests, study_dir, study_dir),
                      "#### Every run\n\n", RunsTable(results));
}

}  // namespace coevo::study
