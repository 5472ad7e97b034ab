// Decoded service requests driven through the handlers: a sequence of calls (service_input.h),
// each request parsed as gRPC parses it and handed to api::CoevoService in-process, on a fresh
// Registry over an in-memory SQLite store per input (so that an input is a whole story: create,
// ask, tell, cancel, ...; nothing carries over to the next input). The callback handlers are
// driven through gRPC's DefaultReactorTestPeer, the synchronous ones with a plain ServerContext.
// Then the registry is closed and opened again over the same store, as a restarted server.
//
// The limits are small (fuzz_limits.h, 16 pairs a request) so that an input stays fast, and an
// Evaluate that would simulate more than kMaxEvaluateSteps physics steps is not sent: how long an
// evaluation may be is sim::ValidateParams' to bound (the params target), not a fuzzer's to sit
// through.
//
// Checks: no crash, leak or undefined behaviour; every reply is OK or a documented code (never
// UNKNOWN or INTERNAL) with a message naming something, at most 1 KiB and its length; no double in
// any reply is NaN or infinite (nothing stored is); a restarted registry holds every experiment
// exactly as it was (state, counts, best, history).
#include <grpc/grpc.h>
#include <grpcpp/test/default_reactor_test_peer.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <google/protobuf/util/message_differencer.h>

#include "absl/strings/numbers.h"
#include "api/experiments/quote.h"
#include "api/service/registry.h"
#include "api/service/server.h"
#include "api/service/service.h"
#include "api/store/sqlite_store.h"
#include "fuzz_limits.h"
#include "fuzz_support.h"
#include "service_input.h"
#include "sim/params.h"

namespace coevo::fuzz {
namespace {

constexpr double kMaxEvaluateSteps = 4000;  // physics steps of all the pairs of one Evaluate

api::ServerOptions FuzzServerOptions() {
  api::ServerOptions options = api::DefaultServerOptions();
  options.max_experiments = 4;
  options.max_pairs_per_request = 16;
  options.threads = 1;
  options.engine_workers = 1;
  options.limits = FuzzLimits();
  return options;
}

api::ServiceLimits FuzzServiceLimits() {
  api::ServiceLimits limits;
  limits.max_pairs_per_request = 16;
  limits.max_stored_experiments = 6;
  limits.max_message_bytes = 1 << 20;
  return limits;
}

template <typename Request, typename = void>
struct HasExperimentId : std::false_type {};
template <typename Request>
struct HasExperimentId<Request, std::void_t<decltype(std::declval<Request>().experiment_id())>> : std::true_type {};

// A reply as a client sees it: a documented code and a short message naming something.
void CheckReply(const grpc::Status& status, const google::protobuf::Message& response, Rpc rpc) {
  const std::string where = "rpc " + std::to_string(static_cast<int>(rpc));
  if (status.ok()) {
    CheckFinite(response, where + " reply");
    return;
  }
  CheckError(absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message()), where);
  Check(status.error_message().size() <= api::kMaxMessageBytes + 32,
        where + ": a message of " + std::to_string(status.error_message().size()) + " bytes");
}

class Session {
 public:
  explicit Session(api::ExperimentStore* store) : store_(store) { Open(); }

  void Open() {
    auto registry = api::Registry::Open(store_, FuzzServerOptions());
    Check(registry.ok(), "Registry::Open: " + registry.status().ToString());
    registry_ = *std::move(registry);
    service_ = std::make_unique<api::CoevoService>(registry_.get(), FuzzServiceLimits());
  }

  void Close() {
    service_.reset();
    registry_.reset();
  }

  api::Registry& registry() { return *registry_; }
  const std::vector<std::string>& created() const { return created_; }

  void Run(const Call& call) {
    switch (call.rpc) {
      case Rpc::kCreateExperiment: {
        v1::Experiment reply;
        if (Sync<v1::CreateExperimentRequest>(call, &api::CoevoService::CreateExperiment, &reply)) {
          created_.push_back(reply.id());
        }
        break;
      }
      case Rpc::kGetExperiment: Callback<v1::GetExperimentRequest, v1::Experiment>(call, &api::CoevoService::GetExperiment); break;
      case Rpc::kListExperiments:
        Callback<v1::ListExperimentsRequest, v1::ListExperimentsResponse>(call, &api::CoevoService::ListExperiments);
        break;
      case Rpc::kCancelExperiment: {
        v1::Experiment reply;
        Sync<v1::CancelExperimentRequest>(call, &api::CoevoService::CancelExperiment, &reply);
        break;
      }
      case Rpc::kDeleteExperiment: {
        v1::DeleteExperimentResponse reply;
        Sync<v1::DeleteExperimentRequest>(call, &api::CoevoService::DeleteExperiment, &reply);
        break;
      }
      case Rpc::kAsk: Callback<v1::AskRequest, v1::AskResponse>(call, &api::CoevoService::Ask); break;
      case Rpc::kAskPairs: Callback<v1::AskRequest, v1::AskResponse>(call, &api::CoevoService::AskPairs); break;
      case Rpc::kTell: Callback<v1::TellRequest, v1::TellResponse>(call, &api::CoevoService::Tell); break;
      case Rpc::kEvaluate: {
        v1::EvaluateResponse reply;
        Sync<v1::EvaluateRequest>(call, &api::CoevoService::Evaluate, &reply);
        break;
      }
      case Rpc::kGetBest: Callback<v1::GetBestRequest, v1::GetBestResponse>(call, &api::CoevoService::GetBest); break;
      case Rpc::kPropose: {
        v1::ProposeResponse reply;
        Sync<v1::ProposeRequest>(call, &api::CoevoService::Propose, &reply);
        break;
      }
      case Rpc::kGetProposalResults:
        Callback<v1::GetProposalResultsRequest, v1::GetProposalResultsResponse>(call,
                                                                                &api::CoevoService::GetProposalResults);
        break;
      case Rpc::kCount: break;
    }
  }

 private:
  // The request as gRPC would hand it over, or false if gRPC would not (bytes that are no such
  // message never reach a handler), with "@N" ids mapped to this input's experiments.
  template <typename Request>
  bool Decode(const Call& call, Request* request) {
    if (!request->ParseFromString(call.request)) return false;
    if constexpr (HasExperimentId<Request>::value) {
      const std::string& id = request->experiment_id();
      std::uint64_t n = 0;
      if (!created_.empty() && id.size() > 1 && id[0] == '@' && absl::SimpleAtoi(id.substr(1), &n)) {
        request->set_experiment_id(created_[n % created_.size()]);
      }
    }
    return true;
  }

  // How many physics steps the request would simulate (an Evaluate on an unknown experiment or
  // under invalid physics is refused before any).
  double EvaluateSteps(const v1::EvaluateRequest& request) {
    v1::SimulationParams physics = sim::ResolveParams(request.physics());
    if (!request.experiment_id().empty()) {
      auto e = registry_->Get(request.experiment_id(), false);
      if (!e.ok()) return 0;
      physics = e->spec().physics();
    }
    if (!sim::ValidateParams(physics).ok()) return 0;
    const double shortest =
        physics.timestep_s() * (physics.robust_samples() > 1 ? 1 - physics.robust_timestep_spread() : 1);
    return request.pairs_size() * physics.robust_samples() *
           (physics.settle_time_s() + physics.control_steps() * physics.control_period_s()) / shortest;
  }

  template <typename Request, typename Response>
  bool Sync(const Call& call, grpc::Status (api::CoevoService::*method)(grpc::ServerContext*, const Request*, Response*),
            Response* reply) {
    Request request;
    if (!Decode(call, &request)) return false;
    if constexpr (std::is_same_v<Request, v1::EvaluateRequest>) {
      if (EvaluateSteps(request) > kMaxEvaluateSteps) return false;
    }
    grpc::ServerContext context;
    const grpc::Status status = (service_.get()->*method)(&context, &request, reply);
    CheckReply(status, *reply, call.rpc);
    return status.ok();
  }

  template <typename Request, typename Response>
  void Callback(const Call& call, grpc::ServerUnaryReactor* (api::CoevoService::*method)(grpc::CallbackServerContext*,
                                                                                       const Request*, Response*)) {
    Request request;
    if (!Decode(call, &request)) return;
    Response reply;
    grpc::CallbackServerContext context;
    std::promise<grpc::Status> finished;
    grpc::testing::DefaultReactorTestPeer peer(&context, [&](grpc::Status s) { finished.set_value(std::move(s)); });
    (service_.get()->*method)(&context, &request, &reply);
    // Tell finishes on the registry's committer once durable: wait for it, and for the test
    // reactor to be done with the context (it marks its status set after calling back).
    const grpc::Status status = finished.get_future().get();
    while (!peer.test_status_set()) std::this_thread::yield();
    CheckReply(status, reply, call.rpc);
  }

  api::ExperimentStore* store_;
  std::unique_ptr<api::Registry> registry_;
  std::unique_ptr<api::CoevoService> service_;
  std::vector<std::string> created_;
};

// Every experiment of the registry, with its history.
std::vector<v1::Experiment> Snapshot(api::Registry& registry) {
  std::vector<v1::Experiment> out;
  for (const api::Registry::Listed& listed : registry.List()) {
    auto e = registry.Get(listed.experiment.id(), /*include_history=*/true);
    Check(e.ok(), "a listed experiment cannot be read: " + e.status().ToString());
    CheckFinite(*e, "experiment");
    out.push_back(*std::move(e));
  }
  return out;
}

}  // namespace
}  // namespace coevo::fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  grpc_init();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  const std::vector<fuzz::Call> calls = fuzz::SplitCalls(data, size);
  if (calls.empty()) return 0;
  auto store = api::SqliteStore::Open(":memory:");
  fuzz::Check(store.ok(), "SqliteStore::Open: " + store.status().ToString());
  fuzz::Session session(store->get());
  for (const fuzz::Call& call : calls) session.Run(call);

  // A restarted server holds every experiment as it was: every acknowledged change is stored.
  const std::vector<v1::Experiment> before = fuzz::Snapshot(session.registry());
  session.Close();
  session.Open();
  const std::vector<v1::Experiment> after = fuzz::Snapshot(session.registry());
  fuzz::Check(before.size() == after.size(), "a restarted registry holds another number of experiments");
  for (std::size_t i = 0; i < before.size(); ++i) {
    std::string difference;
    google::protobuf::util::MessageDifferencer differ;
    differ.ReportDifferencesToString(&difference);
    // Leases are held in memory by design: a restart forgets them and the pairs go out again.
    differ.IgnoreField(v1::Experiment::descriptor()->FindFieldByName("leases"));
    fuzz::Check(differ.Compare(before[i], after[i]), "experiment " + before[i].id() +
                                                         " is not the same after a restart: " + difference);
  }
  session.Close();
  return 0;
}
