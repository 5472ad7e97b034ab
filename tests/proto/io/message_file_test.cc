#include "io/message_file.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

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
