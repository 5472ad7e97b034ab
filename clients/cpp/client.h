// The C++ client of the coevo service: one method per RPC, absl::Status errors (the server's
// codes and messages, unchanged), streams delivered to a callback.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/service.grpc.pb.h"

namespace coevo::client {

class Client {
 public:
  // `target` as gRPC takes it: "127.0.0.1:50051", "dns:///host:port".
  explicit Client(const std::string& target, double timeout_s = 30);

  absl::StatusOr<v1::Experiment> CreateExperiment(const v1::ExperimentSpec& spec);
  absl::StatusOr<v1::Experiment> GetExperiment(const std::string& id, bool include_history = false);
  absl::StatusOr<std::vector<v1::Experiment>> ListExperiments();
  absl::StatusOr<v1::Experiment> CancelExperiment(const std::string& id);
  absl::Status DeleteExperiment(const std::string& id);
  absl::StatusOr<std::vector<v1::PairTask>> Ask(const std::string& id, v1::Population population, int count,
                                                const std::string& client_key = "");
  absl::StatusOr<std::vector<v1::PairTask>> AskPairs(const std::string& id, int count,
                                                     const std::string& client_key = "");
  absl::StatusOr<v1::TellResponse> Tell(const std::string& id, const std::vector<v1::PairFitness>& results);
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request);
  absl::StatusOr<v1::GetBestResponse> GetBest(const std::string& id);
  // Starts the server-driven run and streams its progress until it ends or `on_progress`
  // returns false (the run goes on on the server).
  absl::Status Run(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress);
  absl::Status Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress);

 private:
  std::unique_ptr<grpc::ClientContext> Context(bool streaming = false) const;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CoevoService::Stub> stub_;
  double timeout_s_;
};

absl::Status FromGrpc(const grpc::Status& status);

}  // namespace coevo::client
