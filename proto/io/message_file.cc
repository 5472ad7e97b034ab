#include "io/message_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include "absl/strings/str_cat.h"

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
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open file"));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  *contents = buffer.str();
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

absl::Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = TemporaryPathBeside(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot create file"));
    out << contents;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      return absl::DataLossError(absl::StrCat(path, ": write failed"));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return absl::PermissionDeniedError(absl::StrCat(path, ": cannot replace file"));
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
