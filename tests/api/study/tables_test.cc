// What a study found (api/study/tables.h): the rank tests between arms with Holm's correction, a
// first arm read part way through its runs, locomotion, and the Markdown section written between
// its markers. Runs are made up here: no physics, milliseconds.
#include "api/study/tables.h"

#include <cmath>
#include <cstdlib>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "api/study/text.h"
#include "io/message_file.h"
#include "sim/params.h"

namespace coevo::study {
namespace {

StudyOptions Worm5() {
  StudyOptions o;
  o.robots = {"worm5"};
  o.generations = 2;
  o.population = 10;
  o.seeds = 8;
  return o;
}

// A run whose best so far is `early` after its first generation and `best` at its end.
RunCurve Run(double best, double early, std::uint64_t evaluations_per_generation) {
  RunCurve r;
  r.best_so_far = {early, best};
  r.best = {early, best};
  r.evaluations = {static_cast<long long>(evaluations_per_generation),
                   static_cast<long long>(2 * evaluations_per_generation)};
  r.summary.set_best_distance_cm(best);
  r.summary.set_evaluations(2 * evaluations_per_generation);
  r.summary.set_wall_s(10);
  return r;
}

// worm5 with `n` runs in each paper arm: co-evolution's bests from `coevolution`, both controller
// arms' from `controllers`.
RobotResult Robot(const StudyOptions& o, double coevolution, double controllers, int n) {
  RobotResult r;
  r.robot = "worm5";
  r.dir = "study/g2-p10";
  for (int k = 0; k < n; ++k) {
    const double spread = 0.1 * k;
    r.arms[kCoevolution].runs.push_back(Run(coevolution + spread, controllers + spread, 2 * o.population));
    r.arms[kControllers].runs.push_back(Run(controllers + spread, controllers + spread, o.population));
    r.arms[kControllersEqual].runs.push_back(Run(controllers + spread, controllers + spread, o.population));
    for (size_t a : {kCoevolution, kControllers, kControllersEqual}) r.arms[a].measures.push_back({});
  }
  return r;
}

TEST(StudyTables, AnArmBetterInEveryRunIsBetterAfterHolmAndEqualArmsShowNoDifference) {
  const StudyOptions o = Worm5();
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 8)};
  const StudyTests tests = RunTests(o, results);
  const TestResult& primary = tests[kBestDistance][kPrimary][0];
  ASSERT_TRUE(primary.tested);
  EXPECT_EQ(primary.n_first, 8u);
  EXPECT_EQ(primary.a12, 1.0);
  EXPECT_NEAR(primary.median_difference, 10.0, 1e-9);
  EXPECT_LT(primary.p_holm, kAlpha);
  EXPECT_GE(primary.p_holm, primary.p) << "Holm never lowers a p-value";
  EXPECT_EQ(Verdict(primary), "better");
  // The A/A row: the two controller arms made the same runs.
  const TestResult& aa = tests[kBestDistance][kAA][0];
  ASSERT_TRUE(aa.tested);
  EXPECT_EQ(aa.a12, 0.5);
  EXPECT_EQ(Verdict(aa), "no difference detected");
  // No ablation runs: those rows are not tested, and say so.
  EXPECT_FALSE(tests[kBestDistance][kFirstAblation][0].tested);
  EXPECT_EQ(Verdict(tests[kBestDistance][kFirstAblation][0]), "-");
}

TEST(StudyTables, AnArmReadAtAnotherArmsBudgetIsItsBestSoFarThenAndOnlyForTheBestDistance) {
  const StudyOptions o = Worm5();
  // Co-evolution's runs are as good as the controllers' after the controllers' budget (their first
  // generation) and better only at their end.
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 8)};
  const std::optional<std::vector<double>> early =
      MeasureOf(o, results[0].arms[kCoevolution], kCoevolution, kControllers, kBestDistance);
  ASSERT_TRUE(early.has_value());
  ASSERT_EQ(early->size(), 8u);
  EXPECT_EQ((*early)[0], 10.0);
  const StudyTests tests = RunTests(o, results);
  EXPECT_EQ(Verdict(tests[kBestDistance][kCoevolutionEarly][0]), "no difference detected");
  EXPECT_FALSE(tests[kCheckDistance][kCoevolutionEarly][0].testable) << "no best pair is kept part way";
  EXPECT_TRUE(absl::StrContains(TestsTable(o, results, tests[kCheckDistance]), "no best pair kept part way"));
}

TEST(StudyTables, ABestPairLocomotesWhenItsSecondHalfCoversAQuarterOfItsDistance) {
  auto measured = [](std::optional<double> net, std::optional<double> second_half) {
    RunMeasures m;
    m.net_cm = net;
    m.second_half_cm = second_half;
    return m;
  };
  EXPECT_EQ(Locomotes(measured(10.0, 2.5)), std::optional<bool>(true));
  EXPECT_EQ(Locomotes(measured(10.0, 2.4)), std::optional<bool>(false)) << "a fold at the start";
  EXPECT_EQ(Locomotes(measured(0.0, 0.0)), std::optional<bool>(false));
  EXPECT_EQ(Locomotes(measured(10.0, std::nullopt)), std::nullopt) << "a run from before the measure";
}

// A difference that rests on the axes of the friction model is not found with the robot turned: the
// turned distances are tested as the others are, and the verdicts table has a column per measure.
TEST(StudyTables, TheBestPairsTurnedAreTestedAndTheVerdictsHaveAColumnForThem) {
  const StudyOptions o = Worm5();
  RobotResult r = Robot(o, 20, 10, 8);
  // Turned, co-evolution's best pairs keep nothing of their lead: the same distances as the controllers'.
  for (size_t a : {kCoevolution, kControllers, kControllersEqual}) {
    for (int k = 0; k < 8; ++k) r.arms[a].measures[k].turned_cm = 10 + 0.1 * k;
  }
  const std::vector<RobotResult> results = {r};
  const StudyTests tests = RunTests(o, results);
  EXPECT_EQ(Verdict(tests[kBestDistance][kPrimary][0]), "better");
  const TestResult& turned = tests[kTurned][kPrimary][0];
  ASSERT_TRUE(turned.tested);
  EXPECT_EQ(turned.a12, 0.5);
  EXPECT_EQ(Verdict(turned), "no difference detected");
  const std::string section = PaperSection(o, results, tests, "study/g2-p10", "study");
  EXPECT_THAT(section, testing::HasSubstr("#### Tests with the robot turned 45°"));
  EXPECT_THAT(section, testing::HasSubstr("| the best distance | at the check physics | over the second half | "
                                          "in the second engine | turned 45° |\n|---|---|---|---|---|---|---|\n"));
  // The turned columns are the turned distances': co-evolution's median there is 10.35 cm (its best
  // distances' 20.35), just before its wall time and rate; its eighth run's 10.70 (best 20.70).
  EXPECT_THAT(section, testing::HasSubstr("| 20.35 [20.18, 20.52] | 54.48 |"));
  EXPECT_THAT(section, testing::HasSubstr("| - | 10.35 [10.17, 10.53] | 80 | 4.0 |"));
  EXPECT_THAT(RunsTable(results), testing::HasSubstr("| co-evolution | 0 | 20.70 | 0 | - | - | - | - | 10.70 | 40 |"));
}

// How a measure agrees with the best distances: Spearman's rho over every arm's best pairs and the
// median share kept; a run without the measure is left out.
TEST(StudyTables, TheAgreementTableRanksEveryArmsBestPairsAndGivesTheMedianShareKept) {
  const StudyOptions o = Worm5();
  RobotResult r = Robot(o, 20, 10, 4);
  for (size_t a : {kCoevolution, kControllers, kControllersEqual}) {
    for (int k = 0; k < 4; ++k) {
      // Each pair turned keeps half its distance but for co-evolution's first, which keeps none.
      r.arms[a].measures[k].turned_cm = (a == kCoevolution && k == 0) ? 0.0 : 0.5 * r.arms[a].runs[k].summary.best_distance_cm();
    }
  }
  r.arms[kControllers].measures[3].turned_cm.reset();  // not measured: left out
  const std::string table = AgreementTable({r}, &RunMeasures::turned_cm, "turned");
  EXPECT_THAT(table, testing::HasSubstr("| robot | best pairs | Spearman rho | median distance turned / at the run's physics |"));
  // 11 pairs: the 10 halves rank as their distances do, the one at 0 is last where its distance (20) ranks above
  // most; the median share is a half.
  std::vector<double> here, there;
  for (size_t a : {kCoevolution, kControllers, kControllersEqual}) {
    for (int k = 0; k < 4; ++k) {
      if (!r.arms[a].measures[k].turned_cm) continue;
      here.push_back(r.arms[a].runs[k].summary.best_distance_cm());
      there.push_back(*r.arms[a].measures[k].turned_cm);
    }
  }
  ASSERT_EQ(here.size(), 11u);
  const double rho = api::SpearmanRho(here, there);
  EXPECT_LT(rho, 1.0);
  EXPECT_THAT(table, testing::HasSubstr(absl::StrCat("| worm5 | 11 | ", Format(rho, "%.2f"), " | 0.50 |")));
}

TEST(StudyTables, TheTestsTableHasARowPerComparisonOfTheStudyAndRobot) {
  const StudyOptions o = Worm5();
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 4)};
  const std::string table = TestsTable(o, results, RunTests(o, results)[kBestDistance]);
  size_t table_lines = 0;
  for (absl::string_view line : absl::StrSplit(table, '\n', absl::SkipEmpty())) table_lines += absl::StartsWith(line, "|");
  EXPECT_EQ(table_lines, 2 + static_cast<size_t>(kFirstAblation)) << table;  // header, rule, a row each
}

TEST(StudyTables, TheTestsTableNamesTheSizeOfHolmsFamilyOverEveryRobot) {
  StudyOptions o = Worm5();
  o.ablations = true;  // the ablation arms have no runs: no p-value, not in the family
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 4), Robot(o, 30, 12, 4)};
  const StudyTests tests = RunTests(o, results);
  const std::string table = TestsTable(o, results, tests[kBestDistance]);
  const size_t family = 2 * static_cast<size_t>(kFirstAblation);
  EXPECT_TRUE(absl::StrContains(
      table, absl::StrCat("\nHolm's family in this table: ", family, " comparisons (every row with a p-value).\n")))
      << table;
  // The family named is the one Holm's correction used: the smallest p is multiplied by its size.
  const TestResult* smallest = nullptr;
  for (const auto& row : tests[kBestDistance]) {
    for (const TestResult& t : row) {
      if (t.tested && (smallest == nullptr || t.p < smallest->p)) smallest = &t;
    }
  }
  ASSERT_NE(smallest, nullptr);
  EXPECT_DOUBLE_EQ(smallest->p_holm, std::min(1.0, static_cast<double>(family) * smallest->p));
}

TEST(StudyTables, TheTestsTableSaysWhichEffectsItsSampleSizesCanDetect) {
  const StudyOptions o = Worm5();
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 10)};
  const std::string table = TestsTable(o, results, RunTests(o, results)[kBestDistance]);
  const size_t family = kFirstAblation;
  // 10 runs against 10: U of 77 of 100 reaches 0.05 (p 0.043), 84 reaches 0.05 / 5 (p 0.0089; SciPy 1.10).
  ASSERT_EQ(family, 5u);
  EXPECT_TRUE(absl::StrContains(table,
                                "the normal approximation above): with 10 runs against 10, 0.770 (0.230 or less) before "
                                "Holm's correction and 0.840 (0.160 or less) at alpha / 5, its strictest step.\n"))
      << table;
}

// The controllers from the co-evolved pose of seed index k: 10 k + 0.55 cm, its seed the arm's.
RunCurve PoseRun(const StudyOptions& o, int k) {
  RunCurve run = study::Run(10.0 * k + 0.55, 10.0 * k, 2 * o.population);
  run.summary.set_seed(ArmSeed(kCoevolvedPose, k));
  return run;
}

TEST(StudyTables, APairedRowSaysWhichPairedEffectsItsPairsCanDetect) {
  StudyOptions o = Worm5();
  o.ablations = true;
  std::vector<RobotResult> results = {Robot(o, 20, 10, 10)};
  ArmRuns& coevolution = results[0].arms[kCoevolution];
  ArmRuns& pose = results[0].arms[kCoevolvedPose];
  for (int k = 1; k <= 10; ++k) {
    coevolution.runs[k - 1].summary.set_seed(ArmSeed(kCoevolution, k));
    pose.runs.push_back(PoseRun(o, k));
    pose.measures.push_back({});
  }
  const StudyTests tests = RunTests(o, results);
  ASSERT_TRUE(tests[kBestDistance][kFirstAblation][0].paired);
  const std::string table = TestsTable(o, results, tests[kBestDistance]);
  // 10 pairs: W+ 47 of 55 reaches 0.05 (p 0.0488, SciPy 1.10).
  EXPECT_TRUE(absl::StrContains(
      table, "; a paired row of 10 pairs (the signed-rank test, its paired effect), 0.855 (0.145 or less) before and "))
      << table;
}

TEST(StudyTables, AComparisonWithNoRunInOneOfItsArmsIsCountedAfterTheTableNotShown) {
  StudyOptions o = Worm5();
  o.ablations = true;  // the ablation arms have no runs here
  const std::vector<RobotResult> results = {Robot(o, 20, 10, 4)};
  const std::string table = TestsTable(o, results, RunTests(o, results)[kBestDistance]);
  std::vector<std::string> rows;
  for (absl::string_view line : absl::StrSplit(table, '\n', absl::SkipEmpty())) {
    if (absl::StartsWith(line, "| worm5 |")) rows.emplace_back(line);
  }
  EXPECT_EQ(rows.size(), static_cast<size_t>(kFirstAblation)) << table;
  EXPECT_TRUE(absl::StrContains(table, absl::StrCat("\n\nNot shown, for want of a run in one of their arms: ",
                                                    ComparisonCount(o) - kFirstAblation, " comparisons of worm5.\n")))
      << table;
}

TEST(StudyTables, CoevolutionAgainstControllersFromItsOwnPoseIsTestedPairBySeedIndex) {
  StudyOptions o = Worm5();
  o.ablations = true;
  std::vector<RobotResult> results = {Robot(o, 20, 10, 10)};
  ArmRuns& coevolution = results[0].arms[kCoevolution];
  ArmRuns& pose = results[0].arms[kCoevolvedPose];
  // Seed index k: the controllers from the pose make 10 k + 0.55 cm and its co-evolution 1 + 0.01 k
  // more: each co-evolution beats its own pose's controllers, yet the two arms overlap as samples.
  for (int k = 1; k <= 10; ++k) {
    coevolution.runs[k - 1] = study::Run(10.0 * k + 1.55 + 0.01 * k, 10.0 * k, 2 * o.population);
    coevolution.runs[k - 1].summary.set_seed(ArmSeed(kCoevolution, k));
  }
  for (int k = 1; k <= 10; ++k) coevolution.measures[k - 1].second_half_cm = 5.0 * k + 1;
  for (int k = 10; k >= 1; --k) {  // the pairs are made by seed index, not by the order runs are read
    if (k == 4) continue;            // a seed index with no run in one arm is left out
    pose.runs.push_back(PoseRun(o, k));
    RunMeasures m;
    if (k > 5) m.second_half_cm = 5.0 * k;  // the others recorded no second half: their pairs drop out there
    pose.measures.push_back(m);
  }
  const StudyTests tests = RunTests(o, results);
  const TestResult& t = tests[kBestDistance][kFirstAblation][0];
  ASSERT_TRUE(t.tested);
  EXPECT_TRUE(t.paired);
  EXPECT_EQ(t.n_first, 9u);
  EXPECT_EQ(t.n_second, 9u);
  EXPECT_DOUBLE_EQ(t.statistic, 45) << "W+: every pair won";
  EXPECT_NEAR(t.p, 2.0 / 512, 1e-15);
  EXPECT_TRUE(t.first_ahead);
  EXPECT_EQ(t.method, "signed-rank, exact, paired by seed");
  EXPECT_DOUBLE_EQ(t.a12, 1) << "the paired effect: W+ at its maximum";
  EXPECT_NEAR(t.median_difference, 1.06, 1e-9) << "the median of the pairs' differences, 1 + 0.01 k, k 1-3 and 5-10";
  EXPECT_GE(t.ci.low, 1.0);
  EXPECT_LE(t.ci.high, 1.1) << "an interval of the pairs' differences, not of two overlapping samples";
  EXPECT_EQ(Verdict(t), "better");
  EXPECT_EQ(tests[kBestDistance][kFirstAblation][0].n_first, 9u);
  EXPECT_EQ(tests[kSecondHalf][kFirstAblation][0].n_first, 5u) << "seed indices 6-10 have both second halves";
  EXPECT_EQ(tests[kSecondHalf][kFirstAblation][0].statistic, 15);
  EXPECT_GT(api::MannWhitneyU(coevolution.Finals(), pose.Finals()).p, 0.5) << "as two samples, nothing to see";
  // The other ablation rows stay two-sample tests.
  const TestResult& base = tests[kBestDistance][kFirstAblation + 2][0];
  EXPECT_FALSE(base.paired);
  EXPECT_EQ(base.method, "exact");
  EXPECT_TRUE(absl::StrContains(TestsTable(o, results, tests[kBestDistance]),
                                "| worm5 | ablation: co-evolution against controllers from its own best pose | 9 / 9 | 45 | "))
      << TestsTable(o, results, tests[kBestDistance]);
}

TEST(StudyTables, AnArmsRateIsTheMedianOfItsRunsSoARunSlowedByOtherWorkDoesNotSetIt) {
  const StudyOptions o = Worm5();
  std::vector<RobotResult> results = {Robot(o, 20, 10, 4)};
  results[0].physics = sim::ResolveParams({});
  // The controllers' runs make 20 evaluations in 10 s (2 a second); one of them waited 1000 s on other work.
  results[0].arms[kControllers].runs[3].summary.set_wall_s(1000);
  results[0].arms[kControllers].missing = 2;
  const std::string papers = PaperSection(o, results, RunTests(o, results), "study/g2-p10", "study");
  bool row_found = false;
  for (absl::string_view line : absl::StrSplit(papers, '\n')) {
    if (!absl::StartsWith(line, "| worm5 | controllers | ")) continue;
    row_found = true;
    EXPECT_TRUE(absl::EndsWith(line, " | 1030 | 2.0 |")) << "summed wall, median rate (not 80 / 1030 s): " << line;
  }
  EXPECT_TRUE(row_found) << papers;
  EXPECT_TRUE(absl::StrContains(RemainingWork(o, results),
                                "They would make 40 evaluations more: about 20 seconds at the median evaluations"))
      << RemainingWork(o, results);
}

TEST(StudyTables, NumbersPrintAsTheTablesShowThem) {
  EXPECT_EQ(Format(-0.001, "%.2f"), "0.00") << "no minus zero";
  EXPECT_EQ(Format(std::nan(""), "%.2f"), "-");
  EXPECT_EQ(MedianIqr({}), "-");
  EXPECT_EQ(MedianIqr({1, 2, 3, 4, 5}), "3.00 [2.00, 4.00]");
}

class StudyMarkdown : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/coevo-study-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  std::string Read(const std::string& path) {
    std::string text;
    EXPECT_TRUE(io::ReadFile(path, &text).ok());
    return text;
  }
  std::string dir_;
};

TEST_F(StudyMarkdown, ASectionIsWrittenBetweenItsMarkersAndReplacedThereLeavingTheRest) {
  const std::string path = dir_ + "/RESULTS.md";
  ASSERT_TRUE(WriteMarkdownSection(path, "g2-p10", "first\n").ok()) << "a missing file is created";
  ASSERT_TRUE(io::WriteFileAtomically(path, "# Results\n\n" + Read(path) + "\nMore prose.\n").ok());
  ASSERT_TRUE(WriteMarkdownSection(path, "g2-p10", "second\n").ok());
  const std::string text = Read(path);
  EXPECT_TRUE(absl::StartsWith(text, "# Results\n\n<!-- coevo paper g2-p10: begin")) << text;
  EXPECT_TRUE(absl::StrContains(text, "-->\nsecond\n<!-- coevo paper g2-p10: end -->\n")) << text;
  EXPECT_FALSE(absl::StrContains(text, "first")) << text;
  EXPECT_TRUE(absl::EndsWith(text, "\nMore prose.\n")) << text;
  // Another study's section is appended beside it.
  ASSERT_TRUE(WriteMarkdownSection(path, "g3-p6", "third\n").ok());
  EXPECT_TRUE(absl::StrContains(Read(path), "second\n<!-- coevo paper g2-p10: end -->"));
  EXPECT_TRUE(absl::StrContains(Read(path), "third\n<!-- coevo paper g3-p6: end -->\n"));
}

TEST(StudyText, ThePhysicsLineNamesTheFitnessWhenItIsNotThePapers) {
  v1::SimulationParams physics = sim::ResolveParams({});
  EXPECT_FALSE(absl::StrContains(PhysicsLine(physics), "fitness")) << "the paper's goes unsaid";
  physics.set_distance_from_step(50);
  EXPECT_TRUE(absl::StrContains(PhysicsLine(physics), "fitness: the distance from the end of control step 50 to the end"))
      << PhysicsLine(physics);
}

TEST(StudyText, ThePhysicsLineNamesATurnedRobotAndAnotherFrictionCone) {
  v1::SimulationParams physics = sim::ResolveParams({});
  EXPECT_FALSE(absl::StrContains(PhysicsLine(physics), "turned")) << PhysicsLine(physics);
  EXPECT_FALSE(absl::StrContains(PhysicsLine(physics), "elliptic")) << PhysicsLine(physics);
  physics.set_heading_deg(45);
  physics.mutable_mujoco()->set_cone(v1::MUJOCO_CONE_ELLIPTIC);
  EXPECT_TRUE(absl::StrContains(PhysicsLine(physics), "engine mujoco newton elliptic, the robot turned 45 deg"))
      << PhysicsLine(physics);
}

TEST(StudyTables, AStudyUnderAnotherFitnessIsNotSetBesideThePapersDistances) {
  const StudyOptions o = Worm5();
  std::vector<RobotResult> results = {Robot(o, 20, 10, 8)};
  results[0].physics = sim::ResolveParams({});
  const std::string papers = PaperSection(o, results, RunTests(o, results), "study/g2-p10", "study");
  EXPECT_TRUE(absl::StrContains(papers, "| 20.96 / 54.48: co-evolution better |"));
  EXPECT_TRUE(absl::StrContains(papers, "the final best distance (the paper's fitness)"));
  results[0].physics.set_distance_from_step(50);
  const std::string other = PaperSection(o, results, RunTests(o, results), "study/g2-p10", "study");
  EXPECT_FALSE(absl::StrContains(other, "20.96")) << "neither in the final bests nor beside the verdicts";
  EXPECT_TRUE(absl::StrContains(other, "the final best distance (the runs' own fitness"));
  EXPECT_TRUE(absl::StrContains(other, "is not set beside them"));
}

}  // namespace
}  // namespace coevo::study
