// What the service's end-to-end tests share: a server on port 0 over a fresh database, a real
// client, a small spec and a fitness any client computes the same.
#pragma once

#include <unistd.h>

#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <grpcpp/generic/generic_stub.h>

#include "api/service/server.h"
#include "api/small_spec.h"
#include "cpp/client.h"

namespace coevo::api {

inline std::string TempDir() {
  char tmpl[] = "/tmp/coevo-service-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

// A unary call of `method` with `bytes` as its request, whatever message it expects, over a plain
// channel with no credentials: its status, and the reply's bytes in `response`.
inline grpc::Status RawUnaryCall(const std::string& target, const std::string& method, const std::string& bytes,
                                 std::string* response) {
  grpc::GenericStub stub(grpc::CreateChannel(target, grpc::InsecureChannelCredentials()));
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request(&slice, 1), reply;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, method, grpc::StubOptions(), &request, &reply,
                 [&done](grpc::Status status) { done.set_value(std::move(status)); });
  const grpc::Status status = done.get_future().get();
  response->clear();
  std::vector<grpc::Slice> slices;
  if (status.ok() && reply.Dump(&slices).ok()) {
    for (const auto& s : slices) response->append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  return status;
}

// gRPC's standard health check of the whole server (grpc.health.v1.Health/Check, empty request).
inline grpc::Status CheckHealth(const std::string& target, std::string* response) {
  return RawUnaryCall(target, "/grpc.health.v1.Health/Check", "", response);
}

// A fitness that depends only on the pair, so any client computes the same one.
inline double FakeDistance(const v1::EvaluationPair& pair) {
  double s = 0;
  for (double w : pair.controller().weights()) s += w * w;
  return 10.0 / (1.0 + s) + 0.1 * pair.motions().actions_size();
}

// What a client tells for `tasks`: FakeDistance of each pair, under its id.
inline std::vector<v1::PairFitness> FakeResults(const std::vector<v1::PairTask>& tasks) {
  std::vector<v1::PairFitness> results;
  for (const auto& t : tasks) {
    v1::PairFitness r;
    r.set_id(t.id());
    r.set_distance_cm(FakeDistance(t.pair()));
    results.push_back(r);
  }
  return results;
}

// Asks and tells with FakeDistance until the experiment ends; returns the number of tells.
inline int DriveWithFakeFitness(client::Client& c, const std::string& id, const std::string& key, int count) {
  int told = 0;
  for (int rounds = 0; rounds < 100000; ++rounds) {
    auto tasks = c.AskPairs(id, count, key);
    EXPECT_TRUE(tasks.ok()) << tasks.status();
    if (!tasks.ok()) return told;
    if (tasks->empty()) {
      auto e = c.GetExperiment(id);
      if (!e.ok() || e->state() == v1::COMPLETED || e->state() == v1::CANCELLED) return told;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    const std::vector<v1::PairFitness> results = FakeResults(*tasks);
    auto response = c.Tell(id, results);
    EXPECT_TRUE(response.ok()) << response.status();
    told += static_cast<int>(results.size());
  }
  return told;
}

struct TestServer {
  explicit TestServer(ServeOptions options = {}) {
    options.listen = "127.0.0.1:0";
    if (options.db == "coevo.db") options.db = TempDir() + "/coevo.db";
    db = options.db;
    auto s = Server::Start(options);
    EXPECT_TRUE(s.ok()) << s.status();
    server = *std::move(s);
    client = std::make_unique<client::Client>(target());
  }
  std::string target() const { return "127.0.0.1:" + std::to_string(server->port()); }
  std::string db;
  std::unique_ptr<Server> server;
  std::unique_ptr<client::Client> client;
};

}  // namespace coevo::api
