// Helpers shared by the model-layer tests: text-format fixtures, a status matcher, and the
// small robots that several suites use.
#pragma once

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "model/robot.h"

namespace coevo::model::testing {

// Parses a text-format message; on failure the result carries the parser's own reasons.
template <typename Message>
::testing::AssertionResult ParseText(const std::string& text, Message* out) {
  class Collector : public google::protobuf::io::ErrorCollector {
   public:
    void AddError(int line, google::protobuf::io::ColumnNumber column,
                  const std::string& message) override {
      errors += "line " + std::to_string(line + 1) + ", column " + std::to_string(column + 1) +
                ": " + message + "\n";
    }
    std::string errors;
  };
  Collector collector;
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  if (parser.ParseFromString(text, out)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "text-format " << out->GetTypeName()
                                       << " does not parse:\n"
                                       << collector.errors << "in:\n"
                                       << text;
}

// Parses a text-format Configuration, failing the current test (non-fatally) if it does not.
inline v1::Configuration Parse(const std::string& text) {
  v1::Configuration config;
  EXPECT_TRUE(ParseText(text, &config));
  return config;
}

// Declares `const Robot robot` from a text-format Configuration, asserting that it parses and
// that RobotFromProto accepts it.
#define ASSERT_ROBOT_FROM_TEXT(robot, text)                                  \
  ::coevo::v1::Configuration robot##_config;                                 \
  ASSERT_TRUE(::coevo::model::testing::ParseText(text, &robot##_config));    \
  auto robot##_or = ::coevo::model::RobotFromProto(robot##_config);          \
  ASSERT_TRUE(robot##_or.ok()) << robot##_or.status();                       \
  const ::coevo::model::Robot robot = *std::move(robot##_or)

// Sets one module's seven joint angles in a Configuration (index 0 internal, f face f).
inline void SetJoints(v1::Configuration* config, int module, const JointAngles& degrees) {
  auto* joints = config->mutable_modules(module)->mutable_joint_deg();
  joints->Clear();
  for (double a : degrees) joints->Add(a);
}

inline const absl::Status& StatusOf(const absl::Status& status) { return status; }
template <typename T>
const absl::Status& StatusOf(const absl::StatusOr<T>& status_or) {
  return status_or.status();
}

// Matches an absl::Status or absl::StatusOr whose code is `code` and whose message matches
// `message_matcher`.
MATCHER_P2(StatusIs, code, message_matcher,
           std::string(negation ? "is not" : "is") + " a status with code " +
               absl::StatusCodeToString(code) + " and a message that " +
               ::testing::DescribeMatcher<std::string>(message_matcher)) {
  const absl::Status& status = StatusOf(arg);
  *result_listener << "the status is " << status;
  return status.code() == code &&
         ::testing::Matches(message_matcher)(std::string(status.message()));
}

// Four modules in a closed 2 x 2 square in the z = 0 plane: 0 at (0,0), 1 at (2,0), 2 at
// (2,2), 3 at (0,2) (cm, in module 0's frame). Breadth-first from module 0 the spanning tree
// is connections 0, 1 and 3; connections[2] (2-3) closes the loop.
inline constexpr char kSquareText[] = R"pb(
  name: "square4"
  modules { id: 0 }
  modules { id: 1 }
  modules { id: 2 }
  modules { id: 3 }
  connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }  # 0 +X to 1 -X
  connections { module_a: 1 face_a: 2 module_b: 2 face_b: 5 }  # 1 +Y to 2 -Y
  connections { module_a: 2 face_a: 4 module_b: 3 face_b: 1 }  # 2 -X to 3 +X
  connections { module_a: 3 face_a: 5 module_b: 0 face_b: 2 }  # 3 -Y to 0 +Y
)pb";

// The same square with the 3-0 edge missing: a U whose ends (module 3's -Y face and module
// 0's +Y face) touch face to face without being connected.
inline constexpr char kOpenSquareText[] = R"pb(
  name: "open_square4"
  modules { id: 0 }
  modules { id: 1 }
  modules { id: 2 }
  modules { id: 3 }
  connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
  connections { module_a: 1 face_a: 2 module_b: 2 face_b: 5 }
  connections { module_a: 2 face_a: 4 module_b: 3 face_b: 1 }
)pb";

// Three modules in a straight chain along +X.
inline constexpr char kChain3Text[] = R"pb(
  name: "chain3"
  modules { id: 0 }
  modules { id: 1 }
  modules { id: 2 }
  connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
  connections { module_a: 1 face_a: 1 module_b: 2 face_b: 4 }
)pb";

}  // namespace coevo::model::testing
