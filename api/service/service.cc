#include "api/service/service.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "api/experiments/quote.h"
#include "eval/evaluator.h"

namespace coevo::api {
namespace {

// Every message capped (api/experiments/quote.h): gRPC sends it in a header.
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

// What a gRPC client receives at most unless told otherwise (GRPC_DEFAULT_MAX_RECV_MESSAGE_LENGTH).
constexpr std::size_t kClientReceiveBytes = 4 << 20;

// A ListExperiments page token: "after:N", N the creation number (store.h) of the previous page's
// last experiment. Ids are random, so the page after one goes by creation numbers, which keep
// their order whatever is deleted.
constexpr absl::string_view kPageTokenPrefix = "after:";

// The longest WatchRequest.min_interval_s a watcher may ask for: its rows wait at most this long.
constexpr double kMaxWatchIntervalS = 60;

// Only the form this server writes: the prefix and decimal digits without a sign, space or
// leading zero (absl::SimpleAtoi alone would take "+1", " 1" and "1\n").
std::optional<std::int64_t> PageTokenCreated(absl::string_view token) {
  std::int64_t n = 0;
  if (!absl::ConsumePrefix(&token, kPageTokenPrefix) || token.empty() || (token.size() > 1 && token[0] == '0') ||
      !std::all_of(token.begin(), token.end(), [](char c) { return absl::ascii_isdigit(static_cast<unsigned char>(c)); }) ||
      !absl::SimpleAtoi(token, &n)) {
    return std::nullopt;
  }
  return n;
}

// Checks what Ask and AskPairs share before the registry sees them: the count against the limit
// with the value sent (the registry takes an int), the id and the client key's size.
absl::Status CheckAsk(const v1::AskRequest& request, const ServiceLimits& limits) {
  if (request.count() > static_cast<std::uint32_t>(limits.max_pairs_per_request)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("count: ", request.count(), " is more than the limit of ", limits.max_pairs_per_request));
  }
  if (request.client_key().size() > limits.max_client_key_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("client_key: ", request.client_key().size(),
                                                     " bytes is more than the limit of ", limits.max_client_key_bytes,
                                                     " bytes"));
  }
  return absl::OkStatus();
}

// The largest AskResponse for `request`: what the client says it takes (gRPC's default when it
// says nothing), within what this server sends.
std::size_t ReplyBytes(const v1::AskRequest& request, const ServiceLimits& limits) {
  const std::size_t wanted = request.max_reply_bytes() > 0 ? request.max_reply_bytes() : kClientReceiveBytes;
  return std::min<std::size_t>(wanted, static_cast<std::size_t>(limits.max_message_bytes));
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

absl::StatusOr<std::string> CoevoService::Caller(const grpc::ServerContextBase& context) const {
  if (!tokens_) return std::string();
  std::vector<absl::string_view> values;
  const auto range = context.client_metadata().equal_range("authorization");
  for (auto it = range.first; it != range.second; ++it) values.emplace_back(it->second.data(), it->second.size());
  return tokens_->Authenticate(values);
}

absl::Status CoevoService::MayRead(const grpc::ServerContextBase& context, const std::string& id) const {
  if (auto caller = Caller(context); !caller.ok()) return caller.status();
  return CheckId(id);
}

absl::Status CoevoService::MayChange(const std::string& caller, const std::string& id, const char* what) const {
  if (auto s = CheckId(id); !s.ok()) return s;
  if (!tokens_) return absl::OkStatus();
  auto owner = registry_->Owner(id);
  if (!owner.ok()) return owner.status();
  if (owner->empty() || *owner == caller) return absl::OkStatus();
  return absl::PermissionDeniedError(
      absl::StrCat("experiment_id: experiment ", id, " is owned by ", *owner, ": only its owner may ", what));
}

grpc::Status CoevoService::CreateExperiment(grpc::ServerContext* context, const v1::CreateExperimentRequest* request,
                                            v1::Experiment* response) {
  return Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    // Counted and created under one lock, so that concurrent Creates cannot pass the limit together;
    // counting asks no experiment (one busy with a large generation would hold every Create up).
    absl::MutexLock lock(&create_mu_);
    const std::size_t stored = registry_->size();
    if (stored >= static_cast<std::size_t>(limits_.max_stored_experiments)) {
      return ToGrpc(absl::ResourceExhaustedError(absl::StrCat(
          "experiments: ", stored, " are stored, the limit of this server (", limits_.max_stored_experiments,
          "); delete finished ones (DeleteExperiment) to create more")));
    }
    return Reply(registry_->Create(request->spec(), *caller), response);
  });
}

grpc::ServerUnaryReactor* CoevoService::GetExperiment(grpc::CallbackServerContext* context,
                                                      const v1::GetExperimentRequest* request,
                                                      v1::Experiment* response) {
  return FinishNow(context, [&] {
    if (auto s = MayRead(*context, request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Get(request->experiment_id(), request->include_history()), response);
  });
}

absl::StatusOr<v1::ListExperimentsResponse> CoevoService::List(const v1::ListExperimentsRequest& request) const {
  std::vector<Registry::Listed> all = registry_->List();  // oldest first
  std::size_t start = 0;
  const std::string& token = request.page_token();
  if (!token.empty()) {
    // The page starts after the previous page's last experiment, or after where it was if it was
    // deleted since.
    const auto after = PageTokenCreated(token);
    if (!after) {
      return absl::InvalidArgumentError(
          absl::StrCat("page_token: ", Quoted(token), " is not a next_page_token of this server"));
    }
    start = static_cast<std::size_t>(
        std::upper_bound(all.begin(), all.end(), *after,
                         [](std::int64_t created, const Registry::Listed& e) { return created < e.created; }) -
        all.begin());
  }
  const std::size_t page_size =
      request.page_size() == 0 ? static_cast<std::size_t>(limits_.max_page_size)
                               : std::min<std::size_t>(request.page_size(), static_cast<std::size_t>(limits_.max_page_size));
  // What fits: the reply's bytes under the message limit, and under what a client takes by
  // default (gRPC's 4 MiB), less room for the token and framing.
  const std::size_t limit = std::min<std::size_t>(static_cast<std::size_t>(limits_.max_message_bytes), kClientReceiveBytes);
  const std::size_t budget = limit - std::min<std::size_t>(limit / 2, 4096);
  v1::ListExperimentsResponse response;
  std::size_t bytes = 0;
  std::size_t i = start;
  for (; i < all.size() && static_cast<std::size_t>(response.experiments_size()) < page_size; ++i) {
    const std::size_t size = all[i].experiment.ByteSizeLong() + 8;  // the field's tag and length
    if (response.experiments_size() > 0 && bytes + size > budget) break;
    bytes += size;
    *response.add_experiments() = std::move(all[i].experiment);
  }
  if (i < all.size() && response.experiments_size() > 0) {
    response.set_next_page_token(absl::StrCat(kPageTokenPrefix, all[i - 1].created));
  }
  return response;
}

grpc::ServerUnaryReactor* CoevoService::ListExperiments(grpc::CallbackServerContext* context,
                                                        const v1::ListExperimentsRequest* request,
                                                        v1::ListExperimentsResponse* response) {
  return FinishNow(context, [&] {
    if (auto caller = Caller(*context); !caller.ok()) return ToGrpc(caller.status());
    return Reply(List(*request), response);
  });
}

grpc::Status CoevoService::CancelExperiment(grpc::ServerContext* context, const v1::CancelExperimentRequest* request,
                                            v1::Experiment* response) {
  return Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (auto s = MayChange(*caller, request->experiment_id(), "cancel it"); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Cancel(request->experiment_id()), response);
  });
}

grpc::Status CoevoService::DeleteExperiment(grpc::ServerContext* context, const v1::DeleteExperimentRequest* request,
                                            v1::DeleteExperimentResponse*) {
  return Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (auto s = MayChange(*caller, request->experiment_id(), "delete it"); !s.ok()) return ToGrpc(s);
    return ToGrpc(registry_->Delete(request->experiment_id()));
  });
}

grpc::ServerUnaryReactor* CoevoService::Ask(grpc::CallbackServerContext* context, const v1::AskRequest* request,
                                            v1::AskResponse* response) {
  return FinishNow(context, [&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (request->population() == v1::POPULATION_UNSPECIFIED) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "population: Ask needs POPULATION_CONFIGURATION or POPULATION_CONTROLLERS (or use AskPairs)");
    }
    if (auto s = CheckAsk(*request, limits_); !s.ok()) return ToGrpc(s);
    // Its pairs are leased to the asker: a worker acts for the owner, with the owner's token.
    if (auto s = MayChange(*caller, request->experiment_id(), "ask for its pairs"); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Ask(request->experiment_id(), request->population(), static_cast<int>(request->count()),
                                request->client_key(), ReplyBytes(*request, limits_)),
                 response);
  });
}

grpc::ServerUnaryReactor* CoevoService::AskPairs(grpc::CallbackServerContext* context, const v1::AskRequest* request,
                                                 v1::AskResponse* response) {
  return FinishNow(context, [&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (auto s = CheckAsk(*request, limits_); !s.ok()) return ToGrpc(s);
    if (auto s = MayChange(*caller, request->experiment_id(), "ask for its pairs"); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Ask(request->experiment_id(), v1::POPULATION_UNSPECIFIED,
                                static_cast<int>(request->count()), request->client_key(),
                                ReplyBytes(*request, limits_)),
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
  // Who asks, and whether it may tell this experiment.
  const grpc::Status allowed = Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    return ToGrpc(MayChange(*caller, request->experiment_id(), "tell it"));
  });
  if (!allowed.ok()) {
    reactor->Finish(allowed);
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

grpc::Status CoevoService::Evaluate(grpc::ServerContext* context, const v1::EvaluateRequest* request,
                                    v1::EvaluateResponse* response) {
  return Guarded([&] {
    if (auto caller = Caller(*context); !caller.ok()) return ToGrpc(caller.status());
    if (!request->experiment_id().empty()) {
      if (auto s = CheckId(request->experiment_id()); !s.ok()) return ToGrpc(s);
    }
    // The simulations stop once the caller cancels or its deadline passes (or the server's
    // shutdown grace ends, which cancels the call).
    auto evaluations = registry_->Evaluate(*request, [context] { return context->IsCancelled(); });
    if (!evaluations.ok()) return ToGrpc(evaluations.status());
    for (auto& e : *evaluations) *response->add_evaluations() = std::move(e);
    return grpc::Status::OK;
  });
}

grpc::Status CoevoService::Stream(grpc::ServerContext* context, const std::string& id,
                                  grpc::ServerWriter<v1::Progress>* writer, absl::Duration min_interval) {
  return ToGrpc(registry_->Watch(
      id, [&](const v1::Progress& p) { return writer->Write(p); }, [&] { return context->IsCancelled(); },
      min_interval));
}

grpc::Status CoevoService::Run(grpc::ServerContext* context, const v1::RunRequest* request,
                               grpc::ServerWriter<v1::Progress>* writer) {
  return Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (auto s = MayChange(*caller, request->experiment_id(), "run it"); !s.ok()) return ToGrpc(s);
    if (auto s = registry_->StartRun(request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Stream(context, request->experiment_id(), writer);
  });
}

grpc::Status CoevoService::Watch(grpc::ServerContext* context, const v1::WatchRequest* request,
                                 grpc::ServerWriter<v1::Progress>* writer) {
  return Guarded([&] {
    if (auto s = MayRead(*context, request->experiment_id()); !s.ok()) return ToGrpc(s);
    const double interval = request->min_interval_s();
    if (!(interval >= 0 && interval <= kMaxWatchIntervalS)) {
      return ToGrpc(absl::InvalidArgumentError(absl::StrCat("min_interval_s: ", interval, " is not between 0 and ",
                                                            kMaxWatchIntervalS, " seconds")));
    }
    return Stream(context, request->experiment_id(), writer, absl::Seconds(interval));
  });
}

grpc::ServerUnaryReactor* CoevoService::GetBest(grpc::CallbackServerContext* context,
                                                const v1::GetBestRequest* request, v1::GetBestResponse* response) {
  return FinishNow(context, [&] {
    if (auto s = MayRead(*context, request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->GetBest(request->experiment_id()), response);
  });
}

grpc::Status CoevoService::Propose(grpc::ServerContext* context, const v1::ProposeRequest* request,
                                   v1::ProposeResponse* response) {
  return Guarded([&] {
    auto caller = Caller(*context);
    if (!caller.ok()) return ToGrpc(caller.status());
    if (auto s = MayChange(*caller, request->experiment_id(), "propose its genomes"); !s.ok()) return ToGrpc(s);
    return Reply(registry_->Propose(*request), response);
  });
}

grpc::ServerUnaryReactor* CoevoService::GetProposalResults(grpc::CallbackServerContext* context,
                                                           const v1::GetProposalResultsRequest* request,
                                                           v1::GetProposalResultsResponse* response) {
  return FinishNow(context, [&] {
    if (auto s = MayRead(*context, request->experiment_id()); !s.ok()) return ToGrpc(s);
    return Reply(registry_->ProposalResults(*request), response);
  });
}

}  // namespace coevo::api
