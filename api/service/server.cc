#include "api/service/server.h"

#include <chrono>
#include <memory>
#include <vector>

#include <grpcpp/health_check_service_interface.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "api/service/undecodable_request.h"

namespace coevo::api {

namespace {

// HOST:PORT (a name, an IPv4 address or a bracketed IPv6 one; any host, ":PORT") with a port in
// 0..65535; gRPC's other schemes ("unix:PATH") pass as they are.
absl::Status CheckListenShape(const std::string& listen) {
  if (absl::StartsWith(listen, "unix:") || absl::StartsWith(listen, "unix-abstract:")) return absl::OkStatus();
  const std::size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos || !absl::SimpleAtoi(listen.substr(colon + 1), &port) || port < 0 || port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("--listen ", listen, ": not HOST:PORT with a port in 0..65535 (e.g. 127.0.0.1:50051)"));
  }
  return absl::OkStatus();
}

// TLS when its files are given (checked), else plaintext on a loopback address only.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const ServeOptions& options) {
  if (absl::Status shape = CheckListenShape(options.listen); !shape.ok()) return shape;
  if (!options.tls.enabled()) {
    if (!IsLoopbackListen(options.listen)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--listen ", options.listen,
          ": plaintext is served on a loopback address only (127.0.0.0/8, ::1, localhost): give "
          "--tls-cert and --tls-key to serve on a network (docs/SERVICE.md, \"Security\")"));
    }
    return grpc::InsecureServerCredentials();
  }
  auto tls = ReadServerTls(options.tls);
  if (!tls.ok()) return tls.status();
  grpc::SslServerCredentialsOptions ssl(tls->client_ca.empty()
                                            ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                            : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  ssl.pem_key_cert_pairs.push_back({tls->private_key, tls->cert_chain});
  ssl.pem_root_certs = tls->client_ca;
  return grpc::SslServerCredentials(ssl);
}

}  // namespace

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServeOptions& options) {
  if (!options.stores) return absl::InvalidArgumentError("stores: no store factory given");
  // Transport and tokens first: a bad file is refused before the store is opened.
  auto credentials = Credentials(options);
  if (!credentials.ok()) return credentials.status();
  std::shared_ptr<const TokenTable> tokens;
  if (!options.tokens_file.empty()) {
    auto table = TokenTable::Read(options.tokens_file);
    if (!table.ok()) return table.status();
    tokens = std::make_shared<const TokenTable>(*std::move(table));
  }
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
  s->service_ = std::make_unique<CoevoService>(s->registry_.get(), limits, std::move(tokens));
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, *credentials, &s->port_);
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
