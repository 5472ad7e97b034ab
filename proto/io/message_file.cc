#include "io/message_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <utility>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace coevo::io {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Collects the text-format parser's messages instead of letting it log them to stderr.
class CollectingErrors : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (first_.empty()) first_ = absl::StrCat("line ", line + 1, " column ", column + 1, ": ", message);
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};

}  // namespace

FileFormat FormatForPath(const std::string& path) {
  return EndsWith(path, ".json") ? FileFormat::kJson : FileFormat::kText;
}

absl::Status ReadFile(const std::string& path, std::string* contents) {
  // The file opened is the one examined and read (fstat on its descriptor): a file replaced by a
  // rename meanwhile is read whole, old or new. A directory opens and reads as nothing, and a
  // device may never end: only a regular file or a pipe (`--spec <(...)`) is read, to its end,
  // and at most kMaxReadFileBytes of it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return absl::NotFoundError(absl::StrCat(path, ": cannot open file"));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !(S_ISREG(info.st_mode) || S_ISFIFO(info.st_mode))) {
    ::close(fd);
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a regular file"));
  }
  std::string text;
  if (S_ISREG(info.st_mode)) text.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(info.st_size, kMaxReadFileBytes)));
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      return absl::DataLossError(absl::StrCat(path, ": read error after ", text.size(), " bytes: ", std::strerror(error)));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > kMaxReadFileBytes) {
      ::close(fd);
      return absl::InvalidArgumentError(absl::StrCat(path, ": larger than the ", kMaxReadFileBytes, " bytes read"));
    }
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  *contents = std::move(text);
  return absl::OkStatus();
}

absl::Status ParseMessage(const std::string& text, FileFormat format, const std::string& origin,
                          google::protobuf::Message* message) {
  message->Clear();
  if (format == FileFormat::kJson) {
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    auto status = google::protobuf::util::JsonStringToMessage(text, message, options);
    if (!status.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(origin, ": not a valid ", message->GetTypeName(), " in JSON: ",
                       std::string(status.message())));
    }
    return absl::OkStatus();
  }
  google::protobuf::TextFormat::Parser parser;
  CollectingErrors errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, message)) {
    return absl::InvalidArgumentError(absl::StrCat(origin, ": not a valid ", message->GetTypeName(),
                                                   " in text format: ", errors.first()));
  }
  return absl::OkStatus();
}

absl::Status ReadMessageFile(const std::string& path, google::protobuf::Message* message) {
  std::string text;
  if (auto s = ReadFile(path, &text); !s.ok()) return s;
  return ParseMessage(text, FormatForPath(path), path, message);
}

std::string ToJson(const google::protobuf::Message& message, bool pretty) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  options.add_whitespace = pretty;
  std::string out;
  // Printing a valid in-memory message cannot fail.
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

std::string TemporaryPathBeside(const std::string& path) {
  static std::atomic<std::uint64_t> calls{0};
  return absl::StrCat(path, ".", ::getpid(), "-", calls.fetch_add(1, std::memory_order_relaxed), ".tmp");
}

absl::StatusOr<int> RemoveStaleTemporariesBeside(const std::string& path) {
  const std::filesystem::path file(path);
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  const std::string prefix = file.filename().string() + ".";
  constexpr absl::string_view kSuffix = ".tmp";
  std::error_code error;
  std::filesystem::directory_iterator entries(dir, error);
  if (error) {
    const std::string why = absl::StrCat(dir.string(), ": cannot list: ", error.message());
    return error == std::errc::no_such_file_or_directory ? absl::NotFoundError(why) : absl::PermissionDeniedError(why);
  }
  int removed = 0;
  for (const auto& entry : entries) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + kSuffix.size() || !absl::StartsWith(name, prefix) ||
        !absl::EndsWith(name, kSuffix)) {
      continue;
    }
    // "PID-N" between the prefix and ".tmp", both decimal digits only.
    const absl::string_view middle =
        absl::string_view(name).substr(prefix.size(), name.size() - prefix.size() - kSuffix.size());
    const std::size_t dash = middle.find('-');
    std::int64_t pid = 0, call = 0;
    if (dash == absl::string_view::npos || middle.find_first_not_of("0123456789-") != absl::string_view::npos ||
        !absl::SimpleAtoi(middle.substr(0, dash), &pid) || !absl::SimpleAtoi(middle.substr(dash + 1), &call) ||
        pid <= 0 || pid > std::numeric_limits<pid_t>::max()) {
      continue;
    }
    // A writer that still runs (or one this process may not signal) keeps its file. Only this
    // machine's processes are seen: a directory shared with another host's live writer is not
    // for this (a run directory has one writer).
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (std::filesystem::remove(entry.path(), error)) {
      ++removed;
    } else if (error && error != std::errc::no_such_file_or_directory) {  // gone already: another resumer's
      return absl::PermissionDeniedError(absl::StrCat(entry.path().string(), ": cannot remove: ", error.message()));
    }
  }
  return removed;
}

absl::Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = TemporaryPathBeside(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);  // less the umask
  if (fd < 0) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot create file: ", std::strerror(errno)));
  // Every byte written, then synced and closed with each result checked: a full disk or a quota
  // that reports only at fsync or close must not rename a short file over a good one, and a crash
  // after the rename must not leave an empty file (the data reaches the disk before the name).
  const char* data = contents.data();
  std::size_t left = contents.size();
  int error = 0;  // the first failure's errno; 0 while all went well
  while (left > 0 && error == 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : EIO;
    } else {
      data += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  // A file system that cannot sync (EINVAL, ENOTSUP) still holds what was written.
  if (error == 0 && ::fsync(fd) != 0 && errno != EINVAL && errno != ENOTSUP) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error != 0) {
    std::remove(tmp.c_str());
    return absl::DataLossError(absl::StrCat(path, ": write failed: ", std::strerror(error)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int rename_error = errno;
    std::remove(tmp.c_str());
    return absl::PermissionDeniedError(absl::StrCat(path, ": cannot replace file: ", std::strerror(rename_error)));
  }
  // The new name itself is durable once the directory holding it is synced.
  const std::string::size_type slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir_fd >= 0) {
    (void)::fsync(dir_fd);  // best effort: some file systems refuse fsync on a directory
    ::close(dir_fd);
  }
  return absl::OkStatus();
}

absl::Status WriteMessageFile(const std::string& path, const google::protobuf::Message& message) {
  std::string text;
  if (FormatForPath(path) == FileFormat::kJson) {
    text = ToJson(message, /*pretty=*/true) + "\n";
  } else {
    google::protobuf::TextFormat::PrintToString(message, &text);
  }
  return WriteFileAtomically(path, text);
}

}  // namespace coevo::io
