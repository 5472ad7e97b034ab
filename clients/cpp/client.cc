#include "cpp/client.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace coevo::client {
namespace {

// A PEM or token file of at most 1 MiB; errors "FLAG PATH: ...".
absl::StatusOr<std::string> ReadFile(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(flag, " ", path, ": cannot read: ", std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad() || text.str().size() > (1u << 20)) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " ", path, ": cannot read it (or more than 1 MiB)"));
  }
  return text.str();
}

absl::StatusOr<std::string> ReadPem(const std::string& flag, const std::string& path, absl::string_view marker,
                                    const char* what) {
  auto pem = ReadFile(flag, path);
  if (!pem.ok()) return pem.status();
  if (!absl::StrContains(*pem, marker)) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " ", path, ": holds no PEM ", what));
  }
  return pem;
}

// A unary call made through the stub's callback interface and waited for here. The blocking stub
// builds and polls a completion queue of its own for every call; this one leaves the transport to
// gRPC's threads and only waits to be woken (8 clients on 2 cores: an Ask took 0.37-0.62 ms
// blocking and 0.27-0.35 ms this way, docs/PERFORMANCE.md).
template <typename Start>
grpc::Status Await(Start start) {
  std::promise<grpc::Status> done;
  std::future<grpc::Status> status = done.get_future();
  start([&done](grpc::Status s) { done.set_value(std::move(s)); });
  return status.get();
}

}  // namespace

std::uint32_t GenerationsDone(const v1::Experiment& e) {
  return e.generation() + (e.state() == v1::COMPLETED ? 1 : 0);
}

absl::Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

absl::StatusOr<Connection> ReadConnection(const ConnectionFiles& files) {
  Connection c;
  if (files.tls_cert.empty() != files.tls_key.empty()) {
    return absl::InvalidArgumentError(files.tls_cert.empty() ? absl::StrCat(files.cert_flag, ": needed with ", files.key_flag)
                                                             : absl::StrCat(files.key_flag, ": needed with ", files.cert_flag));
  }
  c.tls = files.tls || !files.tls_ca.empty() || !files.tls_cert.empty();
  if (!files.tls_ca.empty()) {
    auto ca = ReadPem("--tls-ca", files.tls_ca, "-----BEGIN CERTIFICATE-----", "certificate");
    if (!ca.ok()) return ca.status();
    c.root_certificates = *std::move(ca);
  }
  if (!files.tls_cert.empty()) {
    auto cert = ReadPem(files.cert_flag, files.tls_cert, "-----BEGIN CERTIFICATE-----", "certificate");
    if (!cert.ok()) return cert.status();
    auto key = ReadPem(files.key_flag, files.tls_key, "PRIVATE KEY-----", "private key");
    if (!key.ok()) return key.status();
    c.certificate_chain = *std::move(cert);
    c.private_key = *std::move(key);
  }
  if (!files.token_file.empty()) {
    auto text = ReadFile("--token-file", files.token_file);
    if (!text.ok()) return text.status();
    const absl::string_view token = absl::StripAsciiWhitespace(*text);
    if (token.empty()) return absl::InvalidArgumentError(absl::StrCat("--token-file ", files.token_file, ": empty"));
    if (std::any_of(token.begin(), token.end(), [](char ch) { return absl::ascii_isspace(ch) || !absl::ascii_isprint(ch); })) {
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file ", files.token_file, ": holds more than a token (the token alone, on one line)"));
    }
    c.token = std::string(token);
  }
  return c;
}

namespace {

std::shared_ptr<grpc::ChannelCredentials> ChannelCredentials(const Connection& c) {
  if (!c.tls) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = c.root_certificates;
  ssl.pem_cert_chain = c.certificate_chain;
  ssl.pem_private_key = c.private_key;
  return grpc::SslCredentials(ssl);
}

}  // namespace

Client::Client(const std::string& target, double timeout_s) : Client(target, Connection{}, timeout_s) {}

absl::Status Client::Explained(const grpc::Status& status) const {
  absl::Status s = FromGrpc(status);
  if (s.code() != absl::StatusCode::kUnavailable) return s;
  // gRPC says what failed, not what to do about it.
  const absl::string_view message = s.message();
  if (tls_ && absl::StrContains(message, "andshake failed")) {
    return absl::UnavailableError(absl::StrCat(
        message, " (TLS: the server's certificate was not accepted; give the CA that signed it, --tls-ca, and "
                 "connect by a name or address the certificate holds)"));
  }
  if (tls_ && absl::StrContains(message, "Socket closed")) {
    // A server that asks for client certificates closes the handshake of one without a good one.
    return absl::UnavailableError(absl::StrCat(
        message, client_certificate_
                     ? " (TLS: the server closed the connection; if it asks for client certificates, this one's "
                       "was not signed by its CA)"
                     : " (TLS: the server closed the connection; if it asks for client certificates, connect with "
                       "--tls-cert and --tls-key)"));
  }
  if (!tls_ && absl::StrContains(message, "Socket closed")) {
    return absl::UnavailableError(absl::StrCat(message, " (if the server serves TLS, connect with --tls-ca)"));
  }
  if (absl::StrContains(message, "failed to connect") || absl::StrContains(message, "Connection refused")) {
    return absl::UnavailableError(absl::StrCat(message, " (no coevo server answers at ", target_,
                                               ": start one, coevo serve --listen ", target_,
                                               ", or name its address with --server)"));
  }
  return s;
}

Client::Client(const std::string& target, const Connection& connection, double timeout_s)
    : channel_(grpc::CreateChannel(target, ChannelCredentials(connection))),
      stub_(v1::CoevoService::NewStub(channel_)),
      timeout_s_(timeout_s),
      authorization_(connection.token.empty() ? "" : absl::StrCat("Bearer ", connection.token)),
      tls_(connection.tls),
      client_certificate_(!connection.certificate_chain.empty()),
      target_(target) {}

std::unique_ptr<grpc::ClientContext> Client::Context(bool streaming) const {
  auto context = std::make_unique<grpc::ClientContext>();
  // Per call, not as call credentials: gRPC sends those over TLS only, and a loopback server in
  // plaintext wants the token too.
  if (!authorization_.empty()) context->AddMetadata("authorization", authorization_);
  if (!streaming) {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::milliseconds(static_cast<long>(timeout_s_ * 1000)));
  }
  return context;
}

// Defined here, not in the header: only this file instantiates them.
template <typename Request, typename Response>
absl::StatusOr<Response> Client::Unary(UnaryMethod<Request, Response> method, const Request& request, bool deadline) {
  Response response;
  auto context = Context(/*streaming=*/!deadline);
  Async* async = stub_->async();
  const grpc::Status status =
      Await([&](auto done) { (async->*method)(context.get(), &request, &response, std::move(done)); });
  if (auto s = Explained(status); !s.ok()) return s;
  return response;
}

template <typename Request>
absl::Status Client::Stream(StreamMethod<Request> method, const Request& request,
                            const std::function<bool(const v1::Progress&)>& on_progress) {
  auto context = Context(/*streaming=*/true);
  {
    std::lock_guard<std::mutex> lock(streams_mu_);
    if (streams_cancelled_) return absl::CancelledError("the client's streams were cancelled");
    streams_.insert(context.get());
  }
  auto reader = (stub_.get()->*method)(context.get(), request);
  v1::Progress progress;
  absl::Status status = absl::OkStatus();
  bool stopped = false;
  while (!stopped && reader->Read(&progress)) {
    if (!on_progress(progress)) {
      context->TryCancel();
      (void)reader->Finish();
      stopped = true;
    }
  }
  if (!stopped) status = Explained(reader->Finish());
  std::lock_guard<std::mutex> lock(streams_mu_);
  streams_.erase(context.get());
  return status;
}

void Client::CancelStreams() {
  std::lock_guard<std::mutex> lock(streams_mu_);
  streams_cancelled_ = true;
  for (grpc::ClientContext* context : streams_) context->TryCancel();
}

absl::StatusOr<v1::Experiment> Client::CreateExperiment(const v1::ExperimentSpec& spec) {
  v1::CreateExperimentRequest request;
  *request.mutable_spec() = spec;
  return Unary(&Async::CreateExperiment, request);
}

absl::StatusOr<v1::Experiment> Client::GetExperiment(const std::string& id, bool include_history) {
  v1::GetExperimentRequest request;
  request.set_experiment_id(id);
  request.set_include_history(include_history);
  return Unary(&Async::GetExperiment, request);
}

absl::StatusOr<std::vector<v1::Experiment>> Client::ListExperiments() {
  std::vector<v1::Experiment> all;
  v1::ListExperimentsRequest request;
  do {
    auto response = ListExperimentsPage(request);
    if (!response.ok()) return response.status();
    for (auto& e : *response->mutable_experiments()) all.push_back(std::move(e));
    // A server that returned no experiment yet a token would loop forever: stop instead.
    if (response->experiments_size() == 0 || response->next_page_token() == request.page_token()) break;
    request.set_page_token(response->next_page_token());
  } while (!request.page_token().empty());
  return all;
}

absl::StatusOr<v1::ListExperimentsResponse> Client::ListExperimentsPage(const v1::ListExperimentsRequest& request) {
  return Unary(&Async::ListExperiments, request);
}

absl::StatusOr<v1::Experiment> Client::CancelExperiment(const std::string& id) {
  v1::CancelExperimentRequest request;
  request.set_experiment_id(id);
  return Unary(&Async::CancelExperiment, request);
}

absl::Status Client::DeleteExperiment(const std::string& id) {
  v1::DeleteExperimentRequest request;
  request.set_experiment_id(id);
  return Unary(&Async::DeleteExperiment, request).status();
}

absl::StatusOr<std::vector<v1::PairTask>> Client::Ask(const std::string& id, v1::Population population, int count,
                                                      const std::string& client_key) {
  v1::AskRequest request;
  request.set_experiment_id(id);
  request.set_population(population);
  request.set_count(count);
  request.set_client_key(client_key);
  auto response = Unary(&Async::Ask, request);
  if (!response.ok()) return response.status();
  return std::vector<v1::PairTask>(response->tasks().begin(), response->tasks().end());
}

absl::StatusOr<std::vector<v1::PairTask>> Client::AskPairs(const std::string& id, int count,
                                                           const std::string& client_key) {
  v1::AskRequest request;
  request.set_experiment_id(id);
  request.set_count(count);
  request.set_client_key(client_key);
  auto response = AskPairs(request);
  if (!response.ok()) return response.status();
  return std::vector<v1::PairTask>(response->tasks().begin(), response->tasks().end());
}

absl::StatusOr<v1::AskResponse> Client::AskPairs(const v1::AskRequest& request) {
  return Unary(&Async::AskPairs, request);
}

absl::StatusOr<v1::TellResponse> Client::Tell(const std::string& id, const std::vector<v1::PairFitness>& results) {
  v1::TellRequest request;
  request.set_experiment_id(id);
  for (const auto& r : results) *request.add_results() = r;
  return Unary(&Async::Tell, request);
}

absl::StatusOr<std::vector<v1::Evaluation>> Client::Evaluate(const v1::EvaluateRequest& request) {
  // No deadline: simulations take as long as they take.
  auto response = Unary(&Async::Evaluate, request, /*deadline=*/false);
  if (!response.ok()) return response.status();
  return std::vector<v1::Evaluation>(response->evaluations().begin(), response->evaluations().end());
}

absl::StatusOr<v1::GetBestResponse> Client::GetBest(const std::string& id) {
  v1::GetBestRequest request;
  request.set_experiment_id(id);
  return Unary(&Async::GetBest, request);
}

absl::StatusOr<v1::ProposeResponse> Client::Propose(const std::string& id, v1::Population population, int generation,
                                                    const std::vector<v1::Genome>& genomes, int first_index) {
  v1::ProposeRequest request;
  request.set_experiment_id(id);
  request.set_population(population);
  request.set_generation(static_cast<std::uint32_t>(generation));
  request.set_first_index(static_cast<std::uint32_t>(first_index));
  for (const auto& g : genomes) *request.add_genomes() = g;
  return Unary(&Async::Propose, request);
}

absl::StatusOr<v1::GetProposalResultsResponse> Client::GetProposalResults(const std::string& id,
                                                                          v1::Population population, int generation) {
  v1::GetProposalResultsRequest request;
  request.set_experiment_id(id);
  request.set_population(population);
  request.set_generation(static_cast<std::uint32_t>(generation));
  return Unary(&Async::GetProposalResults, request);
}

absl::StatusOr<v1::GetProposalResultsResponse> Client::AwaitProposalResults(const std::string& id,
                                                                            v1::Population population, int generation,
                                                                            double poll_s, double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    auto results = GetProposalResults(id, population, generation);
    if (!results.ok()) return results.status();
    const v1::ExperimentState s = results->state();
    if (results->complete() || s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED) return results;
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (timeout_s > 0 && waited >= timeout_s) {
      return absl::DeadlineExceededError(absl::StrCat("generation ", generation, ": results not complete after ",
                                                      timeout_s, " s"));
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
  }
}

absl::Status Client::Run(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress) {
  v1::RunRequest request;
  request.set_experiment_id(id);
  return Stream(&v1::CoevoService::StubInterface::Run, request, on_progress);
}

absl::Status Client::Watch(const std::string& id, const std::function<bool(const v1::Progress&)>& on_progress,
                           absl::Duration min_interval) {
  v1::WatchRequest request;
  request.set_experiment_id(id);
  request.set_min_interval_s(absl::ToDoubleSeconds(min_interval));
  return Stream(&v1::CoevoService::StubInterface::Watch, request, on_progress);
}

}  // namespace coevo::client
