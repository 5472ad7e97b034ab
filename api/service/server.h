// `coevo serve`: the registry over a store, the service, the gRPC health service, limits, and a
// graceful shutdown.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "api/service/auth.h"
#include "api/service/registry.h"
#include "api/service/service.h"
#include "api/service/tls.h"
#include "api/store/sqlite_store.h"
#include "api/store/store.h"
#include "eval/local_evaluator.h"

namespace coevo::api {

// The registry's options with the default back end (DefaultEvaluatorFactory()): a server is where
// the back ends are wired, the registry and the service link none.
inline ServerOptions DefaultServerOptions() {
  ServerOptions options;
  options.evaluators = eval::DefaultEvaluatorFactory();
  return options;
}

struct ServeOptions {
  // Loopback only unless told otherwise; another address needs TLS (IsLoopbackListen).
  std::string listen = "127.0.0.1:50051";
  TlsOptions tls;           // none: plaintext, on a loopback address only
  std::string tokens_file;  // --tokens: `NAME TOKEN` lines (TokenTable); empty: no authentication
  std::string db = "coevo.db";               // where the store keeps the experiments
  StoreFactory stores = DefaultStoreFactory();  // the store back end (SQLite)
  int max_message_bytes = 16 << 20;
  int max_stored_experiments = 1000;  // every stored experiment, whatever its state
  ServerOptions server = DefaultServerOptions();
};

class Server {
 public:
  static absl::StatusOr<std::unique_ptr<Server>> Start(const ServeOptions& options);
  ~Server();
  int port() const { return port_; }  // the bound port (useful with port 0)
  // Stops accepting, lets in-flight calls finish (up to `grace_s`), stops the drivers.
  void Shutdown(double grace_s = 5.0);
  void Wait();

 private:
  Server() = default;
  std::unique_ptr<ExperimentStore> store_;
  std::unique_ptr<Registry> registry_;
  std::unique_ptr<CoevoService> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace coevo::api
