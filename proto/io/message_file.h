// Reading and writing protobuf messages as files: JSON (".json") or text format (anything else),
// with protobuf's own parsers. Writes are atomic: a temporary file renamed over the target, so a
// reader never sees a half-written file.
#pragma once

#include <cstdint>
#include <string>

#include <google/protobuf/message.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace coevo::io {

enum class FileFormat { kJson, kText };

// ".json" -> JSON, everything else -> text format.
FileFormat FormatForPath(const std::string& path);

// Parses `path` into `message`. Errors name the file and the parser's reason.
absl::Status ReadMessageFile(const std::string& path, google::protobuf::Message* message);
absl::Status ParseMessage(const std::string& text, FileFormat format, const std::string& origin,
                          google::protobuf::Message* message);

// JSON with every field printed, one object on one line unless `pretty`.
std::string ToJson(const google::protobuf::Message& message, bool pretty = false);

absl::Status WriteMessageFile(const std::string& path, const google::protobuf::Message& message);
// Writes `contents` to `path` through a temporary file beside it (TemporaryPathBeside) and a rename.
absl::Status WriteFileAtomically(const std::string& path, const std::string& contents);
// A name beside `path` for a file written, then renamed onto it: "PATH.PID-N.tmp", unique to this
// process and call, so that processes replacing the same file (shards of a study sharing a
// directory, each writing its paper.md) never write into each other's temporary file.
std::string TemporaryPathBeside(const std::string& path);
// Removes the temporary files beside `path` ("PATH.PID-N.tmp") that a writer killed mid-write
// left: those of a process that no longer runs on this machine (a running writer's are kept, and
// so is one whose PID another process has taken since). Returns how many; NOT_FOUND when the
// directory is not there.
absl::StatusOr<int> RemoveStaleTemporariesBeside(const std::string& path);
// Reads a whole regular file or pipe of at most kMaxReadFileBytes: a directory or a device is
// refused (a directory would read as empty, a device might never end), as is a failed read.
inline constexpr std::uint64_t kMaxReadFileBytes = std::uint64_t{1} << 30;
absl::Status ReadFile(const std::string& path, std::string* contents);

}  // namespace coevo::io
