// Local runs: the run directory, determinism across thread counts, a run that will not overwrite.
#include "api/experiments/local_run.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "eval/local_evaluator.h"
#include "io/message_file.h"
#include "model/builtin_robots.h"
#include "sim/engines.h"
#include "io/history_csv.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string TempDir() {
  char tmpl[] = "/tmp/coevo-local-run-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

v1::ExperimentSpec Small() {
  v1::ExperimentSpec spec;
  spec.set_robot("worm5");
  spec.set_generations(2);
  spec.mutable_configuration_ga()->set_population_size(4);
  spec.mutable_controller_ga()->set_population_size(4);
  spec.mutable_physics()->set_control_steps(10);
  spec.set_seed(5);
  return spec;
}

std::string Read(const std::string& path) {
  std::string text;
  EXPECT_TRUE(io::ReadFile(path, &text).ok()) << path;
  return text;
}

TEST(RunLocally, WritesTheRunDirectory) {
  const std::string dir = TempDir() + "/run";
  auto result = RunLocally(Small(), {dir, 1, nullptr, nullptr});
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_THAT(Read(dir + "/history.csv"), StartsWith(std::string(io::kHistoryCsvHeader) + "\nconfiguration,0,8,"));
  v1::ExperimentSpec spec;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/spec.json", &spec).ok());
  EXPECT_EQ(spec.SerializeAsString(), ResolveSpec(Small()).SerializeAsString());
  v1::RunBest best;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/best.json", &best).ok());
  EXPECT_DOUBLE_EQ(best.evaluation().distance_cm(), result->summary.best_distance_cm());
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  EXPECT_EQ(summary.stop_reason(), "generation_budget");
  EXPECT_EQ(summary.generations(), 2u);
  EXPECT_EQ(summary.evaluations(), 16u);
  EXPECT_LE(summary.evaluator_s(), summary.wall_s());
}

TEST(RunLocally, ChecksTheBestPairAtTheFinerPhysicsWhenTheRunEnds) {
  const std::string dir = TempDir() + "/checked";
  auto result = RunLocally(Small(), {dir, 1, nullptr, nullptr});
  ASSERT_TRUE(result.ok()) << result.status();
  v1::RunBest best;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/best.json", &best).ok());
  ASSERT_TRUE(best.has_check());
  const auto& physics = result->spec.physics();
  EXPECT_DOUBLE_EQ(best.check().params().timestep_s(), physics.timestep_s() / 2);
  EXPECT_EQ(best.check().params().solver_iterations(), 3 * physics.solver_iterations());
  // The check is the same pair simulated again, independently of the run.
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto again = eval::EvaluatePair(*robot, best.pair(), best.check().params());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(best.check().distance_cm(), again->distance_cm());
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  EXPECT_EQ(summary.best_check_distance_cm(), best.check().distance_cm());
  EXPECT_EQ(summary.best_peak_contact_impulse(), best.evaluation().peak_contact_impulse());
  if (best.evaluation().distance_cm() > 0) {
    EXPECT_DOUBLE_EQ(summary.best_kept_fraction(), best.check().distance_cm() / best.evaluation().distance_cm());
    EXPECT_DOUBLE_EQ(best.kept_fraction(), summary.best_kept_fraction());
  }
}

// summary.json as a run killed before its best pair's check leaves it: without the check's fields.
void ClearCheckFromSummary(const std::string& dir) {
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  summary.clear_best_check_distance_cm();
  summary.clear_best_kept_fraction();
  summary.clear_best_second_half_distance_cm();
  summary.clear_best_check_second_half_distance_cm();
  ASSERT_TRUE(io::WriteMessageFile(dir + "/summary.json", summary).ok());
}

TEST(CheckEndedRun, ARunKilledBeforeItsCheckGetsTheCheckAnUninterruptedRunWrites) {
  const std::string dir = TempDir() + "/checked";
  ASSERT_TRUE(RunLocally(Small(), {dir, 1, nullptr, nullptr}).ok());
  const std::string best_whole = Read(dir + "/best.json"), summary_whole = Read(dir + "/summary.json");
  // As the run left them when killed after its last summary: no check in either file.
  v1::RunBest best;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/best.json", &best).ok());
  best.clear_check();
  best.clear_kept_fraction();
  ASSERT_TRUE(io::WriteMessageFile(dir + "/best.json", best).ok());
  ASSERT_NO_FATAL_FAILURE(ClearCheckFromSummary(dir));

  auto checked = CheckEndedRun(Small(), dir);
  ASSERT_TRUE(checked.ok()) << checked.status();
  EXPECT_TRUE(*checked);
  EXPECT_EQ(Read(dir + "/best.json"), best_whole);
  EXPECT_EQ(Read(dir + "/summary.json"), summary_whole);
  // Checked once: nothing more to do.
  checked = CheckEndedRun(Small(), dir);
  ASSERT_TRUE(checked.ok()) << checked.status();
  EXPECT_FALSE(*checked);
  EXPECT_EQ(Read(dir + "/summary.json"), summary_whole);
}

TEST(CheckEndedRun, ASummaryBehindABestJsonThatHoldsItsCheckIsCompletedFromIt) {
  const std::string dir = TempDir() + "/checked";
  ASSERT_TRUE(RunLocally(Small(), {dir, 1, nullptr, nullptr}).ok());
  const std::string summary_whole = Read(dir + "/summary.json");
  ASSERT_NO_FATAL_FAILURE(ClearCheckFromSummary(dir));
  // An evaluator factory that fails: the check is read from best.json, not simulated.
  eval::EvaluatorFactory none = [](const model::Robot&, const v1::SimulationParams&, const eval::EvaluatorOptions&)
      -> absl::StatusOr<std::unique_ptr<eval::Evaluator>> { return absl::InternalError("no simulation here"); };
  auto checked = CheckEndedRun(Small(), dir, none);
  ASSERT_TRUE(checked.ok()) << checked.status();
  EXPECT_TRUE(*checked);
  EXPECT_EQ(Read(dir + "/summary.json"), summary_whole);
}

TEST(CheckEndedRun, ARunThatHasNotEndedIsRefusedAndLeftAsItIs) {
  const std::string dir = TempDir() + "/running";
  std::atomic<bool> cancel{false};
  LocalRunOptions options{dir, 1, nullptr, &cancel};
  options.on_row = [&](const opt::GenerationStats&, const v1::RunSummary&) { cancel.store(true); };
  auto spec = Small();
  spec.set_generations(50);
  ASSERT_TRUE(RunLocally(spec, options).ok());
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  for (const char* reason : {"cancelled", "running"}) {
    summary.set_stop_reason(reason);
    ASSERT_TRUE(io::WriteMessageFile(dir + "/summary.json", summary).ok());
    const std::string before = Read(dir + "/summary.json");
    auto checked = CheckEndedRun(spec, dir);
    EXPECT_EQ(checked.status().code(), absl::StatusCode::kFailedPrecondition) << reason;
    EXPECT_THAT(checked.status().message(), HasSubstr(absl::StrCat("has not ended (", reason, ")")));
    EXPECT_EQ(Read(dir + "/summary.json"), before);
  }
}

TEST(CheckEndedRun, RefusesAnotherSpecThanTheRunsAndABestDistanceWithoutItsBestJson) {
  const std::string dir = TempDir() + "/checked";
  ASSERT_TRUE(RunLocally(Small(), {dir, 1, nullptr, nullptr}).ok());
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  ASSERT_GT(summary.best_distance_cm(), 0);
  summary.clear_best_check_distance_cm();
  ASSERT_TRUE(io::WriteMessageFile(dir + "/summary.json", summary).ok());
  const std::string before = Read(dir + "/summary.json");

  v1::ExperimentSpec other = Small();
  other.mutable_physics()->set_control_steps(20);
  auto checked = CheckEndedRun(other, dir);
  EXPECT_EQ(checked.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(checked.status().message(), HasSubstr("the spec differs from the one the run was made with"));

  ASSERT_EQ(std::remove((dir + "/best.json").c_str()), 0);
  checked = CheckEndedRun(Small(), dir);
  EXPECT_EQ(checked.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(checked.status().message(), HasSubstr("best.json: missing, though summary.json records a best distance"));
  EXPECT_EQ(Read(dir + "/summary.json"), before);
}

TEST(RunLocally, GivesTheSameCsvByteForByteWithOneAndTwoThreads) {
  const std::string base = TempDir();
  ASSERT_TRUE(RunLocally(Small(), {base + "/one", 1, nullptr, nullptr}).ok());
  ASSERT_TRUE(RunLocally(Small(), {base + "/two", 2, nullptr, nullptr}).ok());
  EXPECT_EQ(Read(base + "/one/history.csv"), Read(base + "/two/history.csv"));
  EXPECT_EQ(Read(base + "/one/best.json"), Read(base + "/two/best.json"));
}

TEST(RunLocally, RefusesADirectoryThatAlreadyHoldsARun) {
  const std::string dir = TempDir() + "/run";
  ASSERT_TRUE(RunLocally(Small(), {dir, 1, nullptr, nullptr}).ok());
  const std::string before = Read(dir + "/history.csv");
  auto again = RunLocally(Small(), {dir, 1, nullptr, nullptr});
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(Read(dir + "/history.csv"), before);
}

TEST(RunLocally, ACancelledRunStopsWithConsistentFiles) {
  const std::string dir = TempDir() + "/run";
  std::atomic<bool> cancel{false};
  LocalRunOptions options{dir, 1, nullptr, &cancel};
  options.on_row = [&](const opt::GenerationStats& row, const v1::RunSummary&) {
    if (row.generation == 0) cancel.store(true);
  };
  auto spec = Small();
  spec.set_generations(50);
  auto result = RunLocally(spec, options);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->summary.stop_reason(), "cancelled");
  EXPECT_LT(result->summary.generations(), 50u);
  v1::RunSummary summary;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  EXPECT_EQ(summary.stop_reason(), "cancelled");
}

TEST(HistoryCsv, HasARowPerGenerationAndPopulation) {
  opt::GenerationStats row;
  row.population = v1::POPULATION_CONTROLLERS;
  row.generation = 3;
  row.evaluations = 240;
  row.individuals = 60;
  row.failed = 1;
  row.best = 12.5;
  row.mean = 4.25;
  row.stddev = 1.5;
  row.best_so_far = 13;
  EXPECT_EQ(HistoryCsv({row}), std::string(io::kHistoryCsvHeader) + "\ncontrollers,3,240,60,1,12.5,4.25,1.5,13\n");
}

// summary.json without its timings, which differ from run to run.
std::string SummaryWithoutTimings(const std::string& dir) {
  v1::RunSummary summary;
  EXPECT_TRUE(io::ReadMessageFile(dir + "/summary.json", &summary).ok());
  summary.clear_wall_s();
  summary.clear_evaluator_s();
  summary.clear_evaluations_per_s();
  return summary.SerializeAsString();
}

// Resuming rests on every engine's bits being the same after a restart from the checkpoint.
class RunLocallyInEveryEngine : public ::testing::TestWithParam<v1::Engine> {};

TEST_P(RunLocallyInEveryEngine, AnInterruptedRunResumesToTheFilesOfAnUninterruptedOne) {
  const std::string base = TempDir();
  v1::ExperimentSpec spec = Small();
  spec.set_generations(4);
  spec.mutable_physics()->set_engine(GetParam());
  ASSERT_TRUE(RunLocally(spec, {base + "/whole", 1, nullptr, nullptr}).ok());

  // Interrupted after generation 1's rows, as a Ctrl-C would (the last checkpoint is generation 1's).
  std::atomic<bool> stop{false};
  LocalRunOptions interrupted{base + "/resumed", 2, nullptr, &stop};
  interrupted.on_row = [&](const opt::GenerationStats& row, const v1::RunSummary&) {
    if (row.generation == 1 && row.population == v1::POPULATION_CONTROLLERS) stop.store(true);
  };
  ASSERT_TRUE(RunLocally(spec, interrupted).ok());
  v1::RunSummary cut;
  ASSERT_TRUE(io::ReadMessageFile(base + "/resumed/summary.json", &cut).ok());
  ASSERT_EQ(cut.stop_reason(), "cancelled");
  ASSERT_NE(Read(base + "/resumed/history.csv"), Read(base + "/whole/history.csv"));

  LocalRunOptions resume{base + "/resumed", 2, nullptr, nullptr};
  resume.resume = true;
  auto resumed = RunLocally(spec, resume);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  for (const char* file : {"/spec.json", "/history.csv", "/best.json", "/checkpoint.binpb"}) {
    EXPECT_EQ(Read(base + "/resumed" + file), Read(base + "/whole" + file)) << file;
  }
  EXPECT_EQ(SummaryWithoutTimings(base + "/resumed"), SummaryWithoutTimings(base + "/whole"));
}

INSTANTIATE_TEST_SUITE_P(Engines, RunLocallyInEveryEngine,
                         ::testing::Values(v1::ENGINE_MUJOCO, v1::ENGINE_BULLET_HINGE, v1::ENGINE_BULLET_MULTIBODY),
                         [](const ::testing::TestParamInfo<v1::Engine>& info) {
                           return std::string(sim::FindEngine(info.param)->name);
                         });

TEST(RunLocally, AResumedRunsTimesGoOnFromThoseItsEarlierProcessRecorded) {
  const std::string dir = TempDir() + "/run";
  v1::ExperimentSpec spec = Small();
  spec.set_generations(3);
  std::atomic<bool> stop{false};
  LocalRunOptions interrupted{dir, 1, nullptr, &stop};
  interrupted.on_row = [&](const opt::GenerationStats& row, const v1::RunSummary&) {
    if (row.generation == 0 && row.population == v1::POPULATION_CONTROLLERS) stop.store(true);
  };
  ASSERT_TRUE(RunLocally(spec, interrupted).ok());
  // As if the first process had run for 1000 s, 900 of them in the evaluator.
  v1::RunSummary earlier;
  ASSERT_TRUE(io::ReadMessageFile(dir + "/summary.json", &earlier).ok());
  earlier.set_wall_s(1000);
  earlier.set_evaluator_s(900);
  ASSERT_TRUE(io::WriteMessageFile(dir + "/summary.json", earlier).ok());

  LocalRunOptions resume{dir, 1, nullptr, nullptr};
  resume.resume = true;
  auto resumed = RunLocally(spec, resume);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_GT(resumed->summary.wall_s(), 1000);
  EXPECT_GT(resumed->summary.evaluator_s(), 900);
  EXPECT_LT(resumed->summary.evaluations_per_s(), resumed->summary.evaluations() / 1000.0);
}

TEST(RunLocally, AResumedRunClearsTheTemporaryFilesAKilledWriterLeftBesideItsFiles) {
  const std::string dir = TempDir() + "/run";
  v1::ExperimentSpec spec = Small();
  spec.set_generations(3);
  std::atomic<bool> stop{false};
  LocalRunOptions interrupted{dir, 1, nullptr, &stop};
  interrupted.on_row = [&](const opt::GenerationStats& row, const v1::RunSummary&) {
    if (row.generation == 0) stop.store(true);
  };
  ASSERT_TRUE(RunLocally(spec, interrupted).ok());
  // As a SIGKILL between a write and its rename leaves them: of a process that is gone (no
  // process has the largest PID a pid_t holds).
  const pid_t gone = std::numeric_limits<pid_t>::max();
  for (const char* file : {"summary.json", kCheckpointFile}) {
    ASSERT_TRUE(io::WriteFileAtomically(absl::StrCat(dir, "/", file, ".", gone, "-4.tmp"), "half").ok());
  }
  LocalRunOptions resume{dir, 1, nullptr, nullptr};
  resume.resume = true;
  ASSERT_TRUE(RunLocally(spec, resume).ok());
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
  }
}

TEST(RunLocally, RefusesToResumeWithAnotherSpec) {
  const std::string dir = TempDir() + "/run";
  ASSERT_TRUE(RunLocally(Small(), {dir, 1, nullptr, nullptr}).ok());
  v1::ExperimentSpec other = Small();
  other.set_seed(6);
  LocalRunOptions resume{dir, 1, nullptr, nullptr};
  resume.resume = true;
  EXPECT_THAT(std::string(RunLocally(other, resume).status().message()),
              HasSubstr("the spec differs from the one the run was started with"));
}

TEST(RunLocally, RefusesAnExternalPopulationNamingTheFieldAndWritesNothing) {
  const std::string dir = TempDir() + "/run";
  v1::ExperimentSpec spec = Small();
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  auto run = RunLocally(spec, {dir, 1, nullptr, nullptr});
  EXPECT_EQ(run.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(run.status().message()), HasSubstr("spec.controller_optimizer: CONTROLLER_OPTIMIZER_EXTERNAL"));
  spec = Small();
  spec.set_configuration_optimizer(v1::CONFIGURATION_OPTIMIZER_EXTERNAL);
  run = RunLocally(spec, {dir, 1, nullptr, nullptr});
  EXPECT_THAT(std::string(run.status().message()), HasSubstr("spec.configuration_optimizer: CONFIGURATION_OPTIMIZER_EXTERNAL"));
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
}  // namespace coevo::api
