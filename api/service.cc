#include "api/service.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "api/quote.h"
#include "eval/evaluator.h"

namespace coevo::api {
namespace {

// Every message capped (api/quote.h): gRPC sends it in a header.
grpc::Status CappedStatus(const grpc::Status& status) {
  if (status.error_message().size() <= kMaxMessageBytes) return status;
  return grpc::Status(status.error_code(), Capped(status.error_message()));
}

// Runs `body`, turning any escaped exception into INTERNAL instead of gRPC's UNKNOWN.
template <typename F>
grpc::Status Guarded(F body) {
  try {
    return CappedStatus(body());
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL, Capped(absl::StrCat("internal error: ", e.what())));
  } catch (...) {
    return grpc::Status(grpc::StatusCode::INTERNAL, "internal error");
  }
}

// A callback-API call answered at once: runs `body` like Guarded and finishes the call with it.
template <typename F>
grpc::ServerUnaryReactor* FinishNow(grpc::CallbackServerContext* context, F body) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(Guarded(body));
  return reactor;
}

template <typename T, typename Out>
grpc::Status Reply(absl::StatusOr<T> result, Out* out) {
  if (!result.ok()) return ToGrpc(result.status());
  *out = *std::move(result);
  return grpc::Status::OK;
}

// Checks what Ask and AskPairs share before the registry sees them: the count against the limit
// with the value sent (the registry takes an int).
absl::Status CheckAsk(const v1::AskRequest& request, const ServiceLimits& limits) {
  if (request.count() > static_cast<std::uint32_t>(limits.max_pairs_per_request)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("count: ", request.count(), " is more than the limit of ", limits.max_pairs_per_request));
  }
  return absl::OkStatus();
}

}  // namespace

grpc::Status ToGrpc(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), Capped(status.message()));
}

absl::Status CoevoService::CheckId(const std::string& id) const {
  if (id.size() <= limits_.max_id_bytes) return absl::OkStatus();
  return absl::NotFoundError(absl::StrCat("experiment_id: no experiment ", Quoted(id)));
}

grpc::Status CoevoService::CreateExperiment(grpc::ServerContext*, const v1::CreateExperimentRequest* request,
                                            v1::Experiment* response) {
  return Guarded([&] { return Reply(registry_->Create(request->spec()), response); });
}

grpc::ServerUnaryReactor* CoevoService::GetExperiment(grpc::CallbackServerContext* context,
                                                      const v1::GetExperimentRequest* request,
                                                      v1::Experiment* response) {
  return FinishNow(context, [&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Get(request->experiment_id(), request->include_history()), response);
  });
}

grpc::ServerUnaryReactor* CoevoService::ListExperiments(grpc::CallbackServerContext* context,
                                                        const v1::ListExperimentsRequest*,
                                                        v1::ListExperimentsResponse* response) {
  return FinishNow(context, [&] {
    for (auto& e : registry_->List()) *response->add_experiments() = std::move(e);
    return grpc::Status::OK;
  });
}

grpc::Status CoevoService::CancelExperiment(grpc::ServerContext*, const v1::CancelExperimentRequest* request,
                                            v1::Experiment* response) {
  return Guarded([&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Cancel(request->experiment_id()), response);
  });
}

grpc::Status CoevoService::DeleteExperiment(grpc::ServerContext*, const v1::DeleteExperimentRequest* request,
                                            v1::DeleteExperimentResponse*) {
  return Guarded([&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return ToGrpc(registry_->Delete(request->experiment_id()));
  });
}

grpc::ServerUnaryReactor* CoevoService::Ask(grpc::CallbackServerContext* context, const v1::AskRequest* request,
                                            v1::AskResponse* response) {
  return FinishNow(context, [&] {
    if (request->population() == v1::POPULATION_UNSPECIFIED) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "population: Ask needs POPULATION_CONFIGURATION or POPULATION_CONTROLLERS (or use AskPairs)");
    }
    if (auto s = CheckAsk(*request, limits_); !s.ok()) return ToGrpc(s);
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Ask(request->experiment_id(), request->population(), static_cast<int>(request->count()),
                                request->client_key()),
                 response);
  });
}

grpc::ServerUnaryReactor* CoevoService::AskPairs(grpc::CallbackServerContext* context, const v1::AskRequest* request,
                                                 v1::AskResponse* response) {
  return FinishNow(context, [&] {
    if (auto s = CheckAsk(*request, limits_); !s.ok()) return ToGrpc(s);
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Ask(request->experiment_id(), v1::POPULATION_UNSPECIFIED,
                                static_cast<int>(request->count()), request->client_key()),
                 response);
  });
}

grpc::ServerUnaryReactor* CoevoService::Tell(grpc::CallbackServerContext* context, const v1::TellRequest* request,
                                             v1::TellResponse* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  // The registry calls `done` exactly once, here or on its committer once the tell is durable.
  auto done = [reactor, response](absl::StatusOr<v1::TellResponse> told) {
    reactor->Finish(Guarded([&] { return Reply(std::move(told), response); }));
  };
  if (auto s = CheckId(request->experiment_id()); !s.ok()) {
    reactor->Finish(ToGrpc(s));
    return reactor;
  }
  // A distance beyond the physical bound is refused like a non-finite one (which the registry
  // refuses): no module robot covers 10 km, and a generation's statistics stay finite.
  for (int i = 0; i < request->results_size(); ++i) {
    const v1::PairFitness& r = request->results(i);
    if (!r.failed() && std::isfinite(r.distance_cm()) && std::abs(r.distance_cm()) > eval::kMaxDistanceCm) {
      reactor->Finish(ToGrpc(absl::InvalidArgumentError(
          absl::StrCat("results[", i, "].distance_cm: ", r.distance_cm(), " is beyond the bound of +-",
                       eval::kMaxDistanceCm, " cm (10 km; mark a broken simulation failed)"))));
      return reactor;
    }
  }
  std::vector<v1::PairFitness> results;
  try {
    results.assign(request->results().begin(), request->results().end());
  } catch (const std::exception& e) {  // out of memory: the registry has not seen the call
    reactor->Finish(grpc::Status(grpc::StatusCode::INTERNAL, absl::StrCat("internal error: ", e.what())));
    return reactor;
  }
  registry_->TellAsync(request->experiment_id(), results, std::move(done));  // answers exactly once
  return reactor;
}

grpc::Status CoevoService::Evaluate(grpc::ServerContext*, const v1::EvaluateRequest* request,
                                    v1::EvaluateResponse* response) {
  return Guarded([&] {
    if (!request->experiment_id().empty()) {
      if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    }
    auto evaluations = registry_->Evaluate(*request);
    if (!evaluations.ok()) return ToGrpc(evaluations.status());
    for (auto& e : *evaluations) *response->add_evaluations() = std::move(e);
    return grpc::Status::OK;
  });
}

grpc::Status CoevoService::Stream(grpc::ServerContext* context, const std::string& id,
                                  grpc::ServerWriter<v1::Progress>* writer) {
  return ToGrpc(registry_->Watch(
      id, [&](const v1::Progress& p) { return writer->Write(p); }, [&] { return context->IsCancelled(); }));
}

grpc::Status CoevoService::Run(grpc::ServerContext* context, const v1::RunRequest* request,
                               grpc::ServerWriter<v1::Progress>* writer) {
  return Guarded([&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    if (auto s = registry_->StartRun(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Stream(context, request->experiment_id(), writer);
  });
}

grpc::Status CoevoService::Watch(grpc::ServerContext* context, const v1::WatchRequest* request,
                                 grpc::ServerWriter<v1::Progress>* writer) {
  return Guarded([&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Stream(context, request->experiment_id(), writer);
  });
}

grpc::ServerUnaryReactor* CoevoService::GetBest(grpc::CallbackServerContext* context,
                                                const v1::GetBestRequest* request, v1::GetBestResponse* response) {
  return FinishNow(context, [&] {
    if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->GetBest(request->experiment_id()), response);
  });
}

}  // namespace coevo::api
