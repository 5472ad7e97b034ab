// The C++ client of the coevo service: one method per RPC, absl::Status errors (the server's
// codes and messages, unchanged), streams delivered to a callback. It reaches the server in
// plaintext (a server on a loopback address) or over TLS, and sends a bearer token with every
// call when given one (docs/SERVICE.md, "Security").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "coevo/v1/service.grpc.pb.h"

namespace coevo::client {

// How a client reaches its server and who it says it is.
struct Connection {
  bool tls = false;               // TLS; else plaintext, which a server takes on loopback only
  std::string root_certificates;  // PEM: the CA that signed the server's certificate; empty: the system's
  std::string certificate_chain;  // PEM: this client's certificate, for a server that asks (mTLS)
  std::string private_key;        // PEM: its key
  std::string token;              // sent as "authorization: Bearer TOKEN" with every call; empty: none
};

// The files a client is given, as the CLI's flags name them: --tls-ca (TLS, trusting that CA),
// --tls (TLS, trusting the system's CAs), --tls-cert and --tls-key (a client certificate, with
// TLS), --token-file (the token alone, on one line). Errors name the flag and the file.
struct ConnectionFiles {
  bool tls = false;
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string token_file;
  // How the program's flags name the client certificate and key, for messages (`coevo dashboard`
  // serves with --tls-cert and --tls-key of its own, and names the client's --client-cert).
  std::string cert_flag = "--tls-cert";
  std::string key_flag = "--tls-key";
};
absl::StatusOr<Connection> ReadConnection(const ConnectionFiles& files);

class Client {
 public:
  // `target` as gRPC takes it: "127.0.0.1:50051", "dns:///host:port".
  explicit Client(const std::string& target, double timeout_s = 30);
  Client(const std::string& target, const Connection& connection, double timeout_s = 30);

  absl::StatusOr<v1::Experiment> CreateExperiment(const v1::ExperimentSpec& spec);
  absl::StatusOr<v1::Experiment> GetExperiment(const std::string& id, bool include_history = false);
  // Every experiment, oldest first, page after page.
  absl::StatusOr<std::vector<v1::Experiment>> ListExperiments();
  // One page (page_size, page_token; next_page_token says where the next one starts).
  absl::StatusOr<v1::ListExperimentsResponse> ListExperimentsPage(const v1::ListExperimentsRequest& request);
  absl::StatusOr<v1::Experiment> CancelExperiment(const std::string& id);
  absl::Status DeleteExperiment(const std::string& id);
  absl::StatusOr<std::vector<v1::PairTask>> Ask(const std::string& id, v1::Population population, int count,
                                                const std::string& client_key = "");
  absl::StatusOr<std::vector<v1::PairTask>> AskPairs(const std::string& id, int count,
                                                     const std::string& client_key = "");
  // The whole reply, with the experiment's state: no task and a RUNNING state means the
  // generation awaits others' results; a final state, that the experiment has ended.
  absl::StatusOr<v1::AskResponse> AskPairs(const v1::AskRequest& request);
  absl::StatusOr<v1::TellResponse> Tell(const std::string& id, const std::vector<v1::PairFitness>& results);
  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const v1::EvaluateRequest& request);
  absl::StatusOr<v1::GetBestResponse> GetBest(const std::string& id);
  // External populations (docs/SERVICE.md, "External populations"). Propose: genomes[i] becomes
  // individual first_index + i of `generation`; idempotent, so a repeat after a lost reply is
  // answered as duplicates.
  absl::StatusOr<v1::ProposeResponse> Propose(const std::string& id, v1::Population population, int generation,
                                              const std::vector<v1::Genome>& genomes, int first_index = 0);
  absl::StatusOr<v1::GetProposalResultsResponse> GetProposalResults(const std::string& id, v1::Population population,
                                                                    int generation);
  // Asks GetProposalResults every `poll_s` until the generation's results are complete or the
  // experiment has ended (its `state`); DEADLINE_EXCEEDED after `timeout_s` (0: no limit).
  absl::StatusOr<v1::GetProposalResultsResponse> AwaitProposalResults(const std::string& id, v1::Population population,
                                                                      int generation, double poll_s = 0.05,
                                                                      double timeout_s = 0);
  // Starts the server-driven run and streams its progress until it ends or `on_progress`
  // returns false (the run goes on on the server).
  absl::Status Run(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress);
  // `min_interval` > 0 asks the server for batches at most that often (WatchRequest.min_interval_s):
  // every row still comes, the experiment only on the last row of each batch.
  absl::Status Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress,
                     absl::Duration min_interval = absl::ZeroDuration());
  // Ends every Run and Watch stream of this client, now and from now on (each returns
  // CANCELLED): how a program that watches from its own threads stops them.
  void CancelStreams();

 private:
  // A unary RPC is named by its member of the async stub, &Async::Tell (the overload that takes
  // a callback; the one that takes a reactor does not match), a stream by its member of the stub.
  using Async = v1::CoevoService::StubInterface::async_interface;
  template <typename Request, typename Response>
  using UnaryMethod = void (Async::*)(grpc::ClientContext*, const Request*, Response*,
                                      std::function<void(grpc::Status)>);
  template <typename Request>
  using StreamMethod = std::unique_ptr<grpc::ClientReaderInterface<v1::Progress>> (
      v1::CoevoService::StubInterface::*)(grpc::ClientContext*, const Request&);

  std::unique_ptr<grpc::ClientContext> Context(bool streaming = false) const;
  // FromGrpc, with a hint where a connection failed for want of the right TLS settings.
  absl::Status Explained(const grpc::Status& status) const;
  // Every unary RPC: calls `method` with the client's deadline (none if `deadline` is false),
  // waits for it, and returns the response or the server's status (Explained).
  template <typename Request, typename Response>
  absl::StatusOr<Response> Unary(UnaryMethod<Request, Response> method, const Request& request, bool deadline = true);
  // Run and Watch: no deadline; hands each Progress to `on_progress` until it returns false
  // (the call is cancelled, OK) or the stream ends (its status).
  template <typename Request>
  absl::Status Stream(StreamMethod<Request> method, const Request& request,
                      const std::function<bool(const v1::Progress&)>& on_progress);

  std::mutex streams_mu_;
  std::set<grpc::ClientContext*> streams_;  // guarded by streams_mu_
  bool streams_cancelled_ = false;          // guarded by streams_mu_

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CoevoService::Stub> stub_;
  double timeout_s_;
  std::string authorization_;  // "Bearer TOKEN", or empty
  bool tls_ = false;
  bool client_certificate_ = false;  // shown to a server that asks for one (mutual TLS)
  std::string target_;  // the server's address, for the messages
};

absl::Status FromGrpc(const grpc::Status& status);

// The generations an experiment has done: those before the one being asked, and once it has
// completed, that one too (Experiment.generation is the one being asked and told).
std::uint32_t GenerationsDone(const v1::Experiment& e);

}  // namespace coevo::client
