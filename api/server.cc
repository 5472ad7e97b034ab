#include "api/server.h"

#include <chrono>
#include <memory>
#include <vector>

#include <grpcpp/health_check_service_interface.h>

#include "absl/strings/str_cat.h"
#include "api/undecodable_request.h"

namespace coevo::api {

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServeOptions& options) {
  if (!options.stores) return absl::InvalidArgumentError("stores: no store factory given");
  std::unique_ptr<Server> s(new Server());
  auto store = options.stores(options.db);
  if (!store.ok()) return store.status();
  s->store_ = *std::move(store);
  auto registry = Registry::Open(s->store_.get(), options.server);
  if (!registry.ok()) return registry.status();
  s->registry_ = *std::move(registry);
  ServiceLimits limits;
  limits.max_pairs_per_request = options.server.max_pairs_per_request;
  limits.max_stored_experiments = options.max_stored_experiments;
  limits.max_message_bytes = options.max_message_bytes;
  s->service_ = std::make_unique<CoevoService>(s->registry_.get(), limits);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &s->port_);
  builder.RegisterService(s->service_.get());
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(UndecodableRequestInterceptor());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  // The synchronous methods (those that commit, simulate or stream; service.h) run on the thread
  // that picked the call up: two threads always polling (gRPC's default is one) so that a call
  // arriving while one of them waits needs no thread woken or started first. Measured when Tell
  // was synchronous: 1 client 0.78 -> 0.68 ms per Ask + Tell; with Tell on the callback API one
  // poller or two make no difference beyond the noise.
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::MIN_POLLERS, 2);
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::MAX_POLLERS, 4);
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return absl::UnavailableError(absl::StrCat("--listen ", options.listen, ": cannot listen there"));
  }
  if (auto* health = s->server_->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus("coevo.v1.CoevoService", true);
  }
  return s;
}

Server::~Server() { Shutdown(); }

void Server::Shutdown(double grace_s) {
  if (!server_) return;
  if (auto* health = server_->GetHealthCheckService()) health->SetServingStatus(false);
  // Watch streams end once the registry stops; unary calls finish within the grace period.
  registry_->Shutdown();
  server_->Shutdown(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<long>(grace_s * 1000)));
  server_->Wait();
  server_.reset();
  registry_.reset();  // joins the drivers
  store_.reset();
}

void Server::Wait() {
  if (server_) server_->Wait();
}

}  // namespace coevo::api
