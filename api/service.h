// The gRPC face of the registry: each handler converts, calls the registry, maps the status with
// ToGrpc, and lets no exception out.
#pragma once

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "api/registry.h"
#include "coevo/v1/service.grpc.pb.h"

namespace coevo::api {

// absl codes are the google.rpc codes, so the cast is exact.
grpc::Status ToGrpc(const absl::Status& status);

class CoevoService final : public v1::CoevoService::Service {
 public:
  explicit CoevoService(Registry* registry) : registry_(registry) {}

  grpc::Status CreateExperiment(grpc::ServerContext*, const v1::CreateExperimentRequest*, v1::Experiment*) override;
  grpc::Status GetExperiment(grpc::ServerContext*, const v1::GetExperimentRequest*, v1::Experiment*) override;
  grpc::Status ListExperiments(grpc::ServerContext*, const v1::ListExperimentsRequest*,
                               v1::ListExperimentsResponse*) override;
  grpc::Status CancelExperiment(grpc::ServerContext*, const v1::CancelExperimentRequest*, v1::Experiment*) override;
  grpc::Status DeleteExperiment(grpc::ServerContext*, const v1::DeleteExperimentRequest*,
                                v1::DeleteExperimentResponse*) override;
  grpc::Status Ask(grpc::ServerContext*, const v1::AskRequest*, v1::AskResponse*) override;
  grpc::Status AskPairs(grpc::ServerContext*, const v1::AskRequest*, v1::AskResponse*) override;
  grpc::Status Tell(grpc::ServerContext*, const v1::TellRequest*, v1::TellResponse*) override;
  grpc::Status Evaluate(grpc::ServerContext*, const v1::EvaluateRequest*, v1::EvaluateResponse*) override;
  grpc::Status Run(grpc::ServerContext*, const v1::RunRequest*, grpc::ServerWriter<v1::Progress>*) override;
  grpc::Status Watch(grpc::ServerContext*, const v1::WatchRequest*, grpc::ServerWriter<v1::Progress>*) override;
  grpc::Status GetBest(grpc::ServerContext*, const v1::GetBestRequest*, v1::GetBestResponse*) override;

 private:
  grpc::Status Stream(grpc::ServerContext* context, const std::string& id, grpc::ServerWriter<v1::Progress>* writer);
  Registry* registry_;
};

}  // namespace coevo::api
