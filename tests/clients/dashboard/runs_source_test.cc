// Run directories as the dashboard reads them: every directory with a spec.json below the root,
// a run still being written, a finished one, a study directory, and bad files named.
#include "dashboard/runs_source.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "absl/strings/str_split.h"
#include "api/experiments/local_run.h"
#include "api/small_spec.h"
#include "io/message_file.h"

namespace coevo::dashboard {
namespace {

namespace fs = std::filesystem;

std::string TempDir() {
  char tmpl[] = "/tmp/coevo-dashboard-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

void Write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

// A finished run, written by the same code as `coevo run`.
std::string FinishedRun(const std::string& dir) {
  api::LocalRunOptions options;
  options.out_dir = dir;
  options.threads = 1;
  auto run = api::RunLocally(api::SmallSpec(), options);
  EXPECT_TRUE(run.ok()) << run.status();
  return dir;
}

TEST(RunsSource, ListsEveryRunDirectoryBelowTheRootWithItsResults) {
  const std::string root = TempDir();
  FinishedRun(root + "/study/a");
  FinishedRun(root + "/b");
  Write(root + "/study/paper.md", "# A study\n\n| a | b |\n|---|---|\n| 1 | 2 |\n");
  Write(root + "/study/a-box.png", "not really a PNG");
  Write(root + "/empty/notes.txt", "no run here");
  auto source = RunsSource::Open(root);
  ASSERT_TRUE(source.ok()) << source.status();
  auto rows = (*source)->List();
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 2u);
  std::set<std::string> ids;
  for (const auto& r : *rows) {
    ids.insert(r.id());
    EXPECT_EQ(r.source(), "runs");
    EXPECT_EQ(r.state(), "completed");
    EXPECT_EQ(r.robot(), "worm5");
    EXPECT_EQ(r.generation(), 3u);
    EXPECT_GT(r.best_distance_cm(), 0);
    EXPECT_TRUE(r.has_kept_fraction()) << "best.json holds the check once the run ended";
  }
  EXPECT_EQ(ids, (std::set<std::string>{"run:b", "run:study/a"}));

  auto studies = (*source)->Studies();
  ASSERT_TRUE(studies.ok());
  EXPECT_EQ(*studies, (std::vector<std::string>{"study"}));
  auto study = (*source)->ReadStudy("study");
  ASSERT_TRUE(study.ok()) << study.status();
  EXPECT_NE(study->markdown().find("# A study"), std::string::npos);
  ASSERT_EQ(study->images_size(), 1);
  EXPECT_EQ(study->images(0), "a-box.png");
  ASSERT_EQ(study->runs_size(), 1);
  EXPECT_EQ(study->runs(0), "run:study/a");
  EXPECT_EQ(*(*source)->StudyImage("study", "a-box.png"), "not really a PNG");
  EXPECT_EQ((*source)->StudyImage("study", "../b/spec.json").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ((*source)->ReadStudy("..").status().code(), absl::StatusCode::kNotFound);
}

TEST(RunsSource, TheHistoryIsTheRunsOwnRowsAfterTheCursor) {
  const std::string root = TempDir();
  const std::string dir = FinishedRun(root + "/r");
  auto source = RunsSource::Open(root);
  ASSERT_TRUE(source.ok());
  auto page = (*source)->History("run:r", 0, absl::ZeroDuration());
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->next(), 6u);  // 3 generations of 2 populations
  EXPECT_TRUE(page->done());
  std::string csv;
  ASSERT_TRUE(io::ReadFile(dir + "/history.csv", &csv).ok());
  EXPECT_EQ(*(*source)->HistoryCsv("run:r"), csv);
  auto later = (*source)->History("run:r", 4, absl::ZeroDuration());
  ASSERT_TRUE(later.ok());
  ASSERT_EQ(later->series_size(), 2);
  EXPECT_EQ(later->series(0).generation_size(), 1);
  EXPECT_EQ(later->series(0).generation(0), 2u);
  auto best = (*source)->Best("run:r");
  ASSERT_TRUE(best.ok()) << best.status();
  EXPECT_TRUE(best->best.has_pair());
  EXPECT_EQ((*source)->Detail("run:nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ((*source)->Cancel("run:r").code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ((*source)->Delete("run:r").code(), absl::StatusCode::kFailedPrecondition);
}

TEST(RunsSource, ARunStillBeingWrittenRunsAndAWaitingHistoryReturnsItsNextGeneration) {
  const std::string root = TempDir();
  const std::string done = FinishedRun(root + "/done");
  const std::string live = root + "/live";
  fs::create_directories(live);
  fs::copy_file(done + "/spec.json", live + "/spec.json");
  std::string csv;
  ASSERT_TRUE(io::ReadFile(done + "/history.csv", &csv).ok());
  const std::vector<std::string> lines = absl::StrSplit(csv, '\n', absl::SkipEmpty());
  auto rewrite = [&](int rows) {
    std::string text;
    for (int i = 0; i <= rows; ++i) text += lines[i] + "\n";
    ASSERT_TRUE(io::WriteFileAtomically(live + "/history.csv", text).ok());
  };
  rewrite(2);
  RunsSourceOptions options;
  options.rescan_s = 0;
  options.poll_s = 0.01;
  auto source = RunsSource::Open(root, options);
  ASSERT_TRUE(source.ok());
  auto row = (*source)->Detail("run:live");
  ASSERT_TRUE(row.ok()) << row.status();
  EXPECT_EQ(row->row().state(), "running");
  EXPECT_EQ(row->row().generation(), 1u);

  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    rewrite(4);
  });
  auto page = (*source)->History("run:live", 2, absl::Seconds(20));
  writer.join();
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->next(), 4u);
  EXPECT_FALSE(page->done());
  EXPECT_EQ(page->experiment().generation(), 2u);
}

TEST(RunsSource, AStaleRunWithoutAStopReasonIsStoppedAndResumable) {
  const std::string root = TempDir();
  const std::string done = FinishedRun(root + "/done");
  fs::create_directories(root + "/old");
  fs::copy_file(done + "/spec.json", root + "/old/spec.json");
  RunsSourceOptions options;
  options.running_s = 0;  // every file is older than that
  auto source = RunsSource::Open(root, options);
  ASSERT_TRUE(source.ok());
  auto detail = (*source)->Detail("run:old");
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->row().state(), "stopped");
  EXPECT_NE(detail->row().status_message().find("--resume"), std::string::npos);
}

TEST(RunsSource, ABadHistoryIsRefusedNamingTheFileLineAndField) {
  const std::string root = TempDir();
  const std::string run = FinishedRun(root + "/r");
  Write(run + "/history.csv", "population,generation,evaluations,individuals,failed,best,mean,stddev,best_so_far\n"
                              "controllers,0,40,20,0,nan,1,1,1\n");
  auto source = RunsSource::Open(root);
  ASSERT_TRUE(source.ok()) << source.status();
  auto rows = (*source)->List();
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 1u);
  auto history = (*source)->History(rows->at(0).id(), 0, absl::ZeroDuration());
  EXPECT_EQ(history.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(history.status().message().find("r/history.csv: line 2: best"), std::string::npos) << history.status();
  EXPECT_EQ(RunsSource::Open("/nonexistent/dir").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace coevo::dashboard
