// The service against a corpus of malformed and hostile requests (tests/api/service/hostile/corpus.txt,
// every RPC and every finding of issue 14): each is answered with its documented code and a
// message naming the field, and the health service answers SERVING after each. How long each
// took is printed, not asserted (docs/SERVICE.md quotes a run; timings belong to measurements).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/text_format.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/strip.h"
#include "api/service/service_test_support.h"
#include "coevo/v1/service.grpc.pb.h"

#ifndef COEVO_HOSTILE_CORPUS
#error "COEVO_HOSTILE_CORPUS must name the corpus file"
#endif

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

struct Case {
  int line = 0;
  std::map<std::string, std::string> fields;  // finding, rpc, request | raw, deadline_s, code, message
  std::string Get(const std::string& key) const {
    auto it = fields.find(key);
    return it == fields.end() ? "" : it->second;
  }
};

std::vector<Case> ReadCorpus(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<Case> cases;
  Case current;
  std::string line;
  int number = 0;
  auto flush = [&] {
    if (!current.fields.empty()) cases.push_back(current);
    current = Case{};
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) {
      flush();
      continue;
    }
    if (line[0] == '#') continue;
    const auto colon = line.find(": ");
    EXPECT_NE(colon, std::string::npos) << path << ":" << number << ": not `field: value`";
    if (colon == std::string::npos) continue;
    if (current.fields.empty()) current.line = number;
    current.fields[line.substr(0, colon)] = line.substr(colon + 2);
  }
  flush();
  return cases;
}

// $LONG(N): N letters.
std::string ExpandLong(std::string text) {
  for (auto at = text.find("$LONG("); at != std::string::npos; at = text.find("$LONG(")) {
    const auto end = text.find(')', at);
    std::size_t n = 0;
    EXPECT_TRUE(absl::SimpleAtoi(text.substr(at + 6, end - at - 6), &n)) << text.substr(at, 20);
    text.replace(at, end - at + 1, std::string(n, 'x'));
  }
  return text;
}

grpc::StatusCode CodeNamed(const std::string& name) {
  static const std::map<std::string, grpc::StatusCode> codes = {
      {"INVALID_ARGUMENT", grpc::StatusCode::INVALID_ARGUMENT},
      {"NOT_FOUND", grpc::StatusCode::NOT_FOUND},
      {"FAILED_PRECONDITION", grpc::StatusCode::FAILED_PRECONDITION},
      {"RESOURCE_EXHAUSTED", grpc::StatusCode::RESOURCE_EXHAUSTED},
      {"DEADLINE_EXCEEDED", grpc::StatusCode::DEADLINE_EXCEEDED},
      {"PERMISSION_DENIED", grpc::StatusCode::PERMISSION_DENIED},
      {"UNAUTHENTICATED", grpc::StatusCode::UNAUTHENTICATED},
  };
  auto it = codes.find(name);
  EXPECT_NE(it, codes.end()) << "unknown code " << name;
  return it == codes.end() ? grpc::StatusCode::UNKNOWN : it->second;
}

std::string CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    default: return absl::StrCat("code ", static_cast<int>(code));
  }
}

// Sends `bytes` as the request of `method` and reads whatever comes back (one reply, or a
// stream) until the call ends: one generic call for unary and streaming methods alike.
grpc::Status Call(grpc::GenericStub& stub, const std::string& method, const std::string& bytes, double deadline_s) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(deadline_s * 1000)));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(&context, method, &cq);
  void* tag = nullptr;
  bool ok = false;
  auto step = [&](void* want) {
    EXPECT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(tag, want);
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  grpc::Status status;
  if (step(reinterpret_cast<void*>(1))) {
    grpc::Slice slice(bytes);
    grpc::ByteBuffer request(&slice, 1);
    call->WriteLast(request, grpc::WriteOptions(), reinterpret_cast<void*>(2));
    step(reinterpret_cast<void*>(2));
    grpc::ByteBuffer reply;
    for (;;) {
      call->Read(&reply, reinterpret_cast<void*>(3));
      if (!step(reinterpret_cast<void*>(3))) break;
    }
  }
  call->Finish(&status, reinterpret_cast<void*>(4));
  step(reinterpret_cast<void*>(4));
  return status;
}

bool Serving(grpc::GenericStub& stub) {
  grpc::Status status = Call(stub, "/grpc.health.v1.Health/Check", "", 5);
  return status.ok();
}

TEST(HostileCorpus, EveryRequestGetsItsDocumentedCodeAndFieldAndTheServerStaysServing) {
  TestServer t;
  // The state the corpus refers to.
  const auto created = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(created.ok()) << created.status();
  const auto running = t.client->CreateExperiment(SmallSpec());
  const auto other = t.client->CreateExperiment(SmallSpec());
  ASSERT_TRUE(running.ok() && other.ok());
  v1::AskRequest ask;
  ask.set_experiment_id(running->id());
  ask.set_count(2);
  ask.set_client_key("corpus");
  auto asked = t.client->AskPairs(ask);
  ASSERT_TRUE(asked.ok()) << asked.status();
  ASSERT_EQ(asked->tasks_size(), 2);
  ask.set_count(1);
  const std::uint64_t asked_id = asked->tasks(0).id();
  v1::PairFitness told;
  told.set_id(asked_id);
  told.set_distance_cm(1.0);
  ASSERT_TRUE(t.client->Tell(running->id(), {told}).ok());
  ask.set_experiment_id(other->id());
  ask.set_client_key("someone");
  ASSERT_TRUE(t.client->AskPairs(ask).ok());  // other is RUNNING too, its first pair with someone
  v1::ExperimentSpec external_spec = SmallSpec();
  external_spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  const auto external = t.client->CreateExperiment(external_spec);
  ASSERT_TRUE(external.ok()) << external.status();
  const std::map<std::string, std::string> names = {
      {"$EXP", created->id()},           {"$RUNNING", running->id()},
      {"$OTHER", other->id()},           {"$ASKED", absl::StrCat(asked_id)},
      {"$EXTERNAL", external->id()},
      {"$LEARNED", absl::StrCat(asked->tasks(1).id())}, {"$UNASKED", absl::StrCat(asked->tasks(1).id() + 1)},
  };

  auto channel = grpc::CreateCustomChannel(t.target(), grpc::InsecureChannelCredentials(), [] {
    grpc::ChannelArguments args;
    args.SetMaxSendMessageSize(64 << 20);
    args.SetMaxReceiveMessageSize(64 << 20);
    return args;
  }());
  grpc::GenericStub stub(channel);
  const auto* service =
      google::protobuf::DescriptorPool::generated_pool()->FindServiceByName("coevo.v1.CoevoService");
  ASSERT_NE(service, nullptr);
  const auto cases = ReadCorpus(COEVO_HOSTILE_CORPUS);
  ASSERT_GE(cases.size(), 40u);
  std::vector<std::pair<double, std::string>> timings;
  std::map<std::string, int> per_rpc;
  for (const Case& c : cases) {
    const std::string where = absl::StrCat("corpus.txt:", c.line, " (", c.Get("finding"), ")");
    const auto* method = service->FindMethodByName(c.Get("rpc"));
    ASSERT_NE(method, nullptr) << where << ": no rpc " << c.Get("rpc");
    ++per_rpc[method->name()];
    std::string bytes;
    if (!c.Get("raw").empty()) {
      bytes = absl::HexStringToBytes(c.Get("raw"));
    } else {
      std::unique_ptr<google::protobuf::Message> request(
          google::protobuf::MessageFactory::generated_factory()->GetPrototype(method->input_type())->New());
      const std::string text = ExpandLong(absl::StrReplaceAll(c.Get("request"), names));
      ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(text, request.get()))
          << where << ": the request does not parse as " << method->input_type()->full_name();
      bytes = request->SerializeAsString();
    }
    double deadline_s = 10;
    if (!c.Get("deadline_s").empty()) {
      ASSERT_TRUE(absl::SimpleAtod(c.Get("deadline_s"), &deadline_s)) << where;
    }
    const std::string path = absl::StrCat("/", service->full_name(), "/", method->name());
    const auto start = std::chrono::steady_clock::now();
    const grpc::Status status = Call(stub, path, bytes, deadline_s);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    timings.emplace_back(seconds, where);
    EXPECT_EQ(CodeName(status.error_code()), c.Get("code")) << where << ": " << status.error_message();
    EXPECT_EQ(status.error_code(), CodeNamed(c.Get("code"))) << where;
    EXPECT_THAT(status.error_message(), HasSubstr(c.Get("message"))) << where;
    EXPECT_LE(status.error_message().size(), 1024u) << where << ": a message that long echoes the request";
    EXPECT_TRUE(Serving(stub)) << "after " << where;
  }
  // Every RPC of the service has at least one case.
  for (int i = 0; i < service->method_count(); ++i) {
    EXPECT_GT(per_rpc[service->method(i)->name()], 0) << "no case for " << service->method(i)->name();
  }
  std::sort(timings.rbegin(), timings.rend());
  std::printf("hostile corpus: %zu requests, slowest %.3f s (%s), median %.4f s\n", timings.size(),
              timings.front().first, timings.front().second.c_str(), timings[timings.size() / 2].first);
  for (std::size_t i = 0; i < std::min<std::size_t>(5, timings.size()); ++i) {
    std::printf("  %.3f s  %s\n", timings[i].first, timings[i].second.c_str());
  }
}

}  // namespace
}  // namespace coevo::api
