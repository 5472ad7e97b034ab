// What the libFuzzer targets of tests/fuzz share: how an input encodes a message, and the checks
// that every target makes of what the code under test returns (docs/TESTING.md).
//
// A message input is one format byte then the message: byte % 3 == 0 JSON, 1 text format (the two
// file formats, read by io::ParseMessage as `coevo` reads files), 2 the binary wire format (what
// the service receives). The seed corpora (make_corpus.cc) write every seed in all three.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/reflection.h>
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/field_comparator.h>
#include <google/protobuf/util/message_differencer.h>

#include "absl/status/status.h"
#include "io/message_file.h"

namespace coevo::fuzz {

enum class Encoding { kJson = 0, kText = 1, kBinary = 2 };

// Fails the run: libFuzzer saves the input as a crash (abort is what it watches for).
[[noreturn]] inline void Fail(const std::string& what) {
  std::fprintf(stderr, "fuzz check failed: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void Check(bool ok, const std::string& what) {
  if (!ok) Fail(what);
}

// The parsers' complaints about the input are the input's, not news: protobuf logs them to stderr
// unless told otherwise.
inline const bool kProtobufQuiet = (google::protobuf::SetLogHandler(nullptr), true);

// The same message, field by field; a NaN equals a NaN (the message holds what it was given).
inline bool SameMessage(const google::protobuf::Message& a, const google::protobuf::Message& b) {
  google::protobuf::util::DefaultFieldComparator comparator;
  comparator.set_treat_nan_as_equal(true);
  google::protobuf::util::MessageDifferencer differ;
  differ.set_field_comparator(&comparator);
  return differ.Compare(a, b);
}

// Parses an input of the form above into `message`; false if it is not one (nothing to test).
inline bool ParseInput(const std::uint8_t* data, std::size_t size, google::protobuf::Message* message) {
  if (size == 0) return false;
  const auto encoding = static_cast<Encoding>(data[0] % 3);
  const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (encoding == Encoding::kBinary) {
    message->Clear();
    return message->ParseFromString(body);
  }
  return io::ParseMessage(body, encoding == Encoding::kJson ? io::FileFormat::kJson : io::FileFormat::kText,
                          "input", message)
      .ok();
}

// The input that ParseInput reads back as `message` in `encoding` (make_corpus.cc).
inline std::string EncodeInput(const google::protobuf::Message& message, Encoding encoding) {
  std::string out(1, static_cast<char>(encoding));
  switch (encoding) {
    case Encoding::kJson: out += io::ToJson(message, /*pretty=*/true); break;
    case Encoding::kText: {
      std::string text;
      google::protobuf::TextFormat::PrintToString(message, &text);
      out += text;
      break;
    }
    case Encoding::kBinary: out += message.SerializeAsString(); break;
  }
  return out;
}

// An error that a caller is shown: a code other than OK, UNKNOWN and INTERNAL (an exception or a
// broken invariant), and a message that names something.
inline void CheckError(const absl::Status& status, const std::string& where) {
  if (status.ok()) return;
  Check(status.code() != absl::StatusCode::kUnknown && status.code() != absl::StatusCode::kInternal,
        where + ": " + status.ToString());
  Check(!status.message().empty(), where + ": an error with no message, code " +
                                       std::string(absl::StatusCodeToString(status.code())));
}

// Every double and float in `message`, nested messages and repeated fields included, is finite:
// nothing the code computes or stores is ever NaN or infinite (docs/TESTING.md). `path` names the field
// for the report.
inline void CheckFinite(const google::protobuf::Message& message, const std::string& path) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    const std::string name = path + "." + field->name();
    const int count = field->is_repeated() ? reflection->FieldSize(message, field) : 1;
    for (int i = 0; i < count; ++i) {
      const std::string at = field->is_repeated() ? name + "[" + std::to_string(i) + "]" : name;
      switch (field->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE: {
          const double v = field->is_repeated() ? reflection->GetRepeatedDouble(message, field, i)
                                                : reflection->GetDouble(message, field);
          Check(std::isfinite(v), at + " is " + std::to_string(v));
          break;
        }
        case FieldDescriptor::CPPTYPE_FLOAT: {
          const float v = field->is_repeated() ? reflection->GetRepeatedFloat(message, field, i)
                                               : reflection->GetFloat(message, field);
          Check(std::isfinite(v), at + " is " + std::to_string(v));
          break;
        }
        case FieldDescriptor::CPPTYPE_MESSAGE:
          CheckFinite(field->is_repeated() ? reflection->GetRepeatedMessage(message, field, i)
                                           : reflection->GetMessage(message, field),
                      at);
          break;
        default: break;
      }
    }
  }
}

}  // namespace coevo::fuzz
