// The gRPC face of the registry: each handler converts, calls the registry, maps the status with
// ToGrpc, and lets no exception out.
//
// The calls that wait for neither a commit nor a simulation (Ask, AskPairs, GetExperiment,
// ListExperiments, GetBest, GetProposalResults) and Tell use gRPC's callback API: they run on gRPC's own threads and
// Tell hands its reply to the registry's committer, which finishes it once durable, so no thread
// is parked per call in flight (8 clients on 2 cores: see docs/PERFORMANCE.md). Two rare cases
// do touch the disk on such a thread: the first Ask of an experiment commits its RUNNING state,
// and the first call after a failed commit reads the experiment back from the store. The calls that do
// wait (Create, Cancel, Delete and Propose commit; Evaluate simulates; Run and Watch stream) stay synchronous,
// on the sync server's own thread pool.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "api/service/auth.h"
#include "api/service/registry.h"
#include "coevo/v1/service.grpc.pb.h"

namespace coevo::api {

// absl codes are the google.rpc codes, so the cast is exact.
grpc::Status ToGrpc(const absl::Status& status);

using CoevoServiceBase = v1::CoevoService::WithCallbackMethod_GetExperiment<
    v1::CoevoService::WithCallbackMethod_ListExperiments<v1::CoevoService::WithCallbackMethod_Ask<
        v1::CoevoService::WithCallbackMethod_AskPairs<v1::CoevoService::WithCallbackMethod_Tell<
            v1::CoevoService::WithCallbackMethod_GetBest<
                v1::CoevoService::WithCallbackMethod_GetProposalResults<v1::CoevoService::Service>>>>>>>;

// What the service checks itself, before the registry sees a request (docs/SERVICE.md, "Limits").
struct ServiceLimits {
  int max_pairs_per_request = 4096;   // Ask count: the registry's limit, here with the value sent
  int max_stored_experiments = 1000;  // every stored experiment, whatever its state
  int max_message_bytes = 16 << 20;   // a ListExperiments reply stays under it (and under 4 MiB)
  int max_page_size = 1000;           // experiments per ListExperiments page
  std::size_t max_id_bytes = 64;      // an experiment id longer than this names none
  std::size_t max_client_key_bytes = 256;
};

// Who may do what (docs/SERVICE.md, "Security"). With `tokens`, every call must carry one of them
// (UNAUTHENTICATED); an experiment is owned by the token that created it, and only its owner may
// Ask, AskPairs, Tell, Propose, Run, cancel or delete it (PERMISSION_DENIED); reads (Get, List,
// Watch, GetBest, GetProposalResults, Evaluate) are shared among the tokens. An experiment without an owner (created while
// the server had no tokens) is anyone's. Without tokens, nobody is asked who they are. The gRPC
// health service is not this service's: it answers everyone.
class CoevoService final : public CoevoServiceBase {
 public:
  explicit CoevoService(Registry* registry, const ServiceLimits& limits = {},
                        std::shared_ptr<const TokenTable> tokens = nullptr)
      : registry_(registry), limits_(limits), tokens_(std::move(tokens)) {}

  grpc::Status CreateExperiment(grpc::ServerContext*, const v1::CreateExperimentRequest*, v1::Experiment*) override;
  grpc::ServerUnaryReactor* GetExperiment(grpc::CallbackServerContext*, const v1::GetExperimentRequest*,
                                          v1::Experiment*) override;
  grpc::ServerUnaryReactor* ListExperiments(grpc::CallbackServerContext*, const v1::ListExperimentsRequest*,
                                            v1::ListExperimentsResponse*) override;
  grpc::Status CancelExperiment(grpc::ServerContext*, const v1::CancelExperimentRequest*, v1::Experiment*) override;
  grpc::Status DeleteExperiment(grpc::ServerContext*, const v1::DeleteExperimentRequest*,
                                v1::DeleteExperimentResponse*) override;
  grpc::ServerUnaryReactor* Ask(grpc::CallbackServerContext*, const v1::AskRequest*, v1::AskResponse*) override;
  grpc::ServerUnaryReactor* AskPairs(grpc::CallbackServerContext*, const v1::AskRequest*, v1::AskResponse*) override;
  grpc::ServerUnaryReactor* Tell(grpc::CallbackServerContext*, const v1::TellRequest*, v1::TellResponse*) override;
  grpc::Status Evaluate(grpc::ServerContext*, const v1::EvaluateRequest*, v1::EvaluateResponse*) override;
  grpc::Status Run(grpc::ServerContext*, const v1::RunRequest*, grpc::ServerWriter<v1::Progress>*) override;
  grpc::Status Watch(grpc::ServerContext*, const v1::WatchRequest*, grpc::ServerWriter<v1::Progress>*) override;
  grpc::ServerUnaryReactor* GetBest(grpc::CallbackServerContext*, const v1::GetBestRequest*,
                                    v1::GetBestResponse*) override;
  grpc::Status Propose(grpc::ServerContext*, const v1::ProposeRequest*, v1::ProposeResponse*) override;
  grpc::ServerUnaryReactor* GetProposalResults(grpc::CallbackServerContext*, const v1::GetProposalResultsRequest*,
                                               v1::GetProposalResultsResponse*) override;

 private:
  grpc::Status Stream(grpc::ServerContext* context, const std::string& id, grpc::ServerWriter<v1::Progress>* writer,
                      absl::Duration min_interval = absl::ZeroDuration());
  // NOT_FOUND for an id longer than any this server gives, quoted short.
  absl::Status CheckId(const std::string& id) const;
  absl::StatusOr<v1::ListExperimentsResponse> List(const v1::ListExperimentsRequest& request) const;
  // Who the call is from: the owner of its token; "" when this server has no tokens.
  absl::StatusOr<std::string> Caller(const grpc::ServerContextBase& context) const;
  // OK if the call's token is good (or this server has none) and `id` may be an experiment's:
  // the opening of every call that reads one experiment.
  absl::Status MayRead(const grpc::ServerContextBase& context, const std::string& id) const;
  // OK if `caller` may change experiment `id` (`what`: "tell it", "cancel it", ...): `id` may be an
  // experiment's (CheckId) and it owns it, nobody does, or this server has no tokens.
  // PERMISSION_DENIED if another owns it, NOT_FOUND if there is no such experiment.
  absl::Status MayChange(const std::string& caller, const std::string& id, const char* what) const;
  Registry* registry_;
  ServiceLimits limits_;
  std::shared_ptr<const TokenTable> tokens_;  // null: no authentication
  absl::Mutex create_mu_;  // a Create counts the stored experiments and adds one, alone
};

}  // namespace coevo::api
