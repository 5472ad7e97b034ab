#include "io/message_file.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"

namespace coevo::io {
namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/coevo-message-file-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

// A directory opens as a stream that reads nothing: read as a spec, it was an empty message,
// and `coevo run --spec DIR` ran the default experiment. A device (a character file) may never end.
TEST(ReadFile, ReadsAWholeRegularFileOrPipeAndRefusesADirectoryOrADevice) {
  const std::string dir = TempDir();
  const std::string path = dir + "/spec.txt";
  const std::string contents(100000, 'x');
  ASSERT_TRUE(WriteFileAtomically(path, contents).ok());
  std::string text;
  ASSERT_TRUE(ReadFile(path, &text).ok());
  EXPECT_EQ(text, contents);

  text = "unchanged";
  absl::Status status = ReadFile(dir, &text);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(status.message()), dir + ": not a regular file");
  EXPECT_EQ(text, "unchanged");

  status = ReadFile("/dev/zero", &text);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(status.message()), "/dev/zero: not a regular file");

  // A pipe (`coevo run --spec <(...)`) is read to its end.
  int ends[2];
  ASSERT_EQ(::pipe(ends), 0);
  ASSERT_EQ(::write(ends[1], "robot: \"worm5\"", 14), 14);
  ::close(ends[1]);
  ASSERT_TRUE(ReadFile("/proc/self/fd/" + std::to_string(ends[0]), &text).ok());
  EXPECT_EQ(text, "robot: \"worm5\"");
  ::close(ends[0]);

  status = ReadFile(dir + "/missing.txt", &text);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(std::string(status.message()), dir + "/missing.txt: cannot open file");
  std::filesystem::remove_all(dir);
}

TEST(WriteFileAtomically, ReplacesTheFileAndLeavesNoTemporaryFileBehind) {
  const std::string dir = TempDir();
  const std::string path = dir + "/paper.md";
  ASSERT_TRUE(WriteFileAtomically(path, "first").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "second").ok());
  std::string text;
  ASSERT_TRUE(ReadFile(path, &text).ok());
  EXPECT_EQ(text, "second");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"paper.md"});
  std::filesystem::remove_all(dir);
}

// A writer killed between its write and its rename leaves "PATH.PID-N.tmp"; a resumed run clears
// those of processes that are gone, and never a running writer's or another file's.
TEST(RemoveStaleTemporariesBeside, RemovesThoseOfAProcessThatIsGoneAndKeepsARunningWritersAndOtherFiles) {
  const std::string dir = TempDir();
  // No process has the largest PID a pid_t holds (the kernel's limit is far below it); process 1
  // and this one run.
  const pid_t gone = std::numeric_limits<pid_t>::max();
  const std::string path = dir + "/summary.json";
  const std::string stale = absl::StrCat(path, ".", gone, "-3.tmp");
  const std::string running = absl::StrCat(path, ".", ::getpid(), "-7.tmp");
  const std::string init = absl::StrCat(path, ".1-0.tmp");
  const std::string other_file = absl::StrCat(dir, "/best.json.", gone, "-0.tmp");
  const std::string not_a_temporary = absl::StrCat(path, ".", gone, ".tmp");
  const std::string signed_pid = absl::StrCat(path, ".+", gone, "-1.tmp");
  for (const auto& f : {path, stale, running, init, other_file, not_a_temporary, signed_pid}) {
    ASSERT_TRUE(WriteFileAtomically(f, "x").ok());
  }
  ASSERT_TRUE(WriteFileAtomically(path + ".tmp", "x").ok());  // too short to hold a PID

  auto removed = RemoveStaleTemporariesBeside(path);
  ASSERT_TRUE(removed.ok()) << removed.status();
  EXPECT_EQ(*removed, 1);
  std::vector<std::string> left = Entries(dir);
  std::sort(left.begin(), left.end());
  std::vector<std::string> expected;
  for (const auto& f : {path, running, init, other_file, not_a_temporary, signed_pid, path + ".tmp"}) {
    expected.push_back(std::filesystem::path(f).filename().string());
  }
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(left, expected);
  EXPECT_EQ(RemoveStaleTemporariesBeside(dir + "/missing/summary.json").status().code(), absl::StatusCode::kNotFound);
}

TEST(WriteFileAtomically, ATemporaryNameIsNeverHandedOutTwiceSoConcurrentWritersDoNotShareOne) {
  // Handed out from 4 threads at once, as the writers of a study's shards and tables ask for them.
  std::vector<std::vector<std::string>> drawn(4);
  std::vector<std::thread> threads;
  for (auto& mine : drawn) {
    threads.emplace_back([&mine] {
      for (int i = 0; i < 1000; ++i) mine.push_back(TemporaryPathBeside("/x/paper.md"));
    });
  }
  for (auto& t : threads) t.join();
  std::set<std::string> names;
  for (const auto& mine : drawn) names.insert(mine.begin(), mine.end());
  EXPECT_EQ(names.size(), 4000u);
  for (const auto& name : names) {
    EXPECT_EQ(name.rfind("/x/paper.md.", 0), 0u) << name << ": beside the file, so that the rename stays on its disk";
    EXPECT_EQ(name.substr(name.size() - 4), ".tmp") << name;
  }
}

TEST(WriteFileAtomically, WritersReplacingOneFileAtOnceAllSucceedAndItHoldsOneWholeVersion) {
  const std::string dir = TempDir();
  const std::string path = dir + "/paper.md";
  std::vector<std::string> versions;
  for (int t = 0; t < 4; ++t) versions.push_back(std::string(200000, static_cast<char>('a' + t)));
  std::vector<std::thread> writers;
  std::vector<int> failures(versions.size(), 0);
  for (size_t t = 0; t < versions.size(); ++t) {
    writers.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) failures[t] += !WriteFileAtomically(path, versions[t]).ok();
    });
  }
  for (auto& w : writers) w.join();
  for (size_t t = 0; t < versions.size(); ++t) EXPECT_EQ(failures[t], 0) << "writer " << t;
  std::string text;
  ASSERT_TRUE(ReadFile(path, &text).ok());
  EXPECT_NE(std::find(versions.begin(), versions.end(), text), versions.end()) << "a mixture of versions";
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"paper.md"});
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace coevo::io
