#include "cpp/worker.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "api/experiments/experiment_spec.h"
#include "cpp/client.h"
#include "optimizers/coevolution.h"

namespace coevo::client {
namespace {

using Clock = std::chrono::steady_clock;

bool Terminal(v1::ExperimentState s) { return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED; }

// Worth calling again: the server is down, restarting, or did not answer in time. Everything
// else (a refused request, an unknown experiment) fails the same way every time.
bool Retryable(const absl::Status& s) {
  return s.code() == absl::StatusCode::kUnavailable || s.code() == absl::StatusCode::kDeadlineExceeded;
}

std::string DefaultKey() {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  return absl::StrCat("worker-", host[0] != '\0' ? host : "host", "-", getpid());
}

// Any spec a server accepted: the worker only needs its robot and physics, and the server's limits
// may be wider than the defaults.
api::SpecLimits NoLimits() {
  api::SpecLimits l;
  l.max_population = l.max_generations = l.max_hidden_size = l.max_control_steps = l.max_modules =
      std::numeric_limits<int>::max();
  return l;
}

class Worker {
 public:
  explicit Worker(const WorkerOptions& options)
      : options_(options), client_(options.server, options.connection, options.timeout_s) {}

  absl::StatusOr<WorkerStats> Run();

 private:
  struct Experiment {
    std::string id;
    std::shared_ptr<eval::Evaluator> evaluator;  // made at the first pairs
    bool ended = false;
    bool seen = false;  // the server has answered an ask for it
    bool named = false;  // given in WorkerOptions::experiments
  };

  bool Stopped() const { return options_.stop && options_.stop(); }
  void Log(const std::string& line) const {
    if (options_.log) options_.log(line);
  }
  // Sleeps `seconds` in short slices, returning early once stopped.
  void Sleep(double seconds) const {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    while (!Stopped() && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // `call` until it succeeds or fails for a reason retrying cannot mend; while the server is
  // unreachable, waits 0.05 s, 0.1 s, ... up to max_backoff_s between tries.
  template <typename Call>
  auto Retry(const char* what, Call call) -> decltype(call());
  absl::Status Prepare(Experiment& e);
  // One batch of `e`: asked, simulated, told. False: nothing to do now.
  absl::StatusOr<bool> Serve(Experiment& e);
  // Tells `results`; a batch refused because some pair is no longer pending (another worker told
  // it after this one's lease ran out) is told pair by pair so the others still count.
  absl::Status Tell(const Experiment& e, const std::vector<v1::PairFitness>& results);
  absl::Status Discover();

  WorkerOptions options_;
  Client client_;
  std::string key_;
  int batch_ = 0;
  std::map<std::string, Experiment> experiments_;  // in id order
  WorkerStats stats_;
};

template <typename Call>
auto Worker::Retry(const char* what, Call call) -> decltype(call()) {
  double wait_s = 0.05;
  const auto since = Clock::now();
  for (;;) {
    auto result = call();
    if (result.ok() || !Retryable(result.status())) return result;
    const double down_s = std::chrono::duration<double>(Clock::now() - since).count();
    if (options_.give_up_s > 0 && down_s >= options_.give_up_s) {
      return absl::UnavailableError(absl::StrCat("the server ", options_.server, " has been unreachable for ",
                                                 std::lround(down_s), " s (", what, ": ", result.status().message(),
                                                 ")"));
    }
    if (Stopped()) return absl::CancelledError("stopped");
    ++stats_.retries;
    Log(absl::StrCat(what, ": ", result.status().message(), "; retrying in ", wait_s, " s"));
    Sleep(wait_s);
    wait_s = std::min(wait_s * 2, options_.max_backoff_s);
  }
}

absl::Status Worker::Discover() {
  auto listed = Retry("ListExperiments", [&] { return client_.ListExperiments(); });
  if (!listed.ok()) return listed.status();
  for (const v1::Experiment& e : *listed) {
    if (Terminal(e.state())) {
      experiments_.erase(e.id());
    } else if (!experiments_.count(e.id())) {
      experiments_[e.id()].id = e.id();
    }
  }
  return absl::OkStatus();
}

absl::Status Worker::Prepare(Experiment& e) {
  auto got = Retry("GetExperiment", [&] { return client_.GetExperiment(e.id); });
  if (!got.ok()) return got.status();
  auto prepared = api::PrepareExperiment(got->spec(), NoLimits());
  if (!prepared.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("experiment ", e.id, ": this worker cannot evaluate its spec: ", prepared.status().message()));
  }
  eval::EvaluatorOptions evaluator_options;
  evaluator_options.max_threads = options_.threads;
  auto evaluator = eval::MakeEvaluator(options_.evaluators, prepared->robot, prepared->spec.physics(), evaluator_options);
  if (!evaluator.ok()) return evaluator.status();
  e.evaluator = *std::move(evaluator);
  return absl::OkStatus();
}

absl::Status Worker::Tell(const Experiment& e, const std::vector<v1::PairFitness>& results) {
  auto told = Retry("Tell", [&] { return client_.Tell(e.id, results); });
  if (told.ok()) {
    stats_.accepted += told->accepted();
    stats_.dropped += results.size() - told->accepted() - told->duplicates();
    return absl::OkStatus();
  }
  if (told.status().code() == absl::StatusCode::kNotFound && results.size() > 1) {
    for (const v1::PairFitness& one : results) {
      if (auto s = Tell(e, {one}); !s.ok()) return s;
    }
    return absl::OkStatus();
  }
  if (told.status().code() == absl::StatusCode::kNotFound ||
      told.status().code() == absl::StatusCode::kFailedPrecondition) {
    // Not pending any more (told by another, or the experiment ended), or a different value than
    // one told before, which only an engine of another version gives: the server keeps the first.
    stats_.dropped += results.size();
    Log(absl::StrCat("experiment ", e.id, ": ", results.size(), " result(s) not recorded: ", told.status().message()));
    return absl::OkStatus();
  }
  return told.status();
}

absl::StatusOr<bool> Worker::Serve(Experiment& e) {
  v1::AskRequest request;
  request.set_experiment_id(e.id);
  request.set_count(static_cast<std::uint32_t>(batch_));
  request.set_client_key(key_);
  auto asked = Retry("AskPairs", [&] { return client_.AskPairs(request); });
  // An experiment named on the command line that the server never had is a mistake worth an error;
  // one deleted while it was being worked on is simply left.
  if (asked.status().code() == absl::StatusCode::kNotFound && e.seen) {
    Log(absl::StrCat("experiment ", e.id, ": ", asked.status().message(), "; leaving it"));
    e.ended = true;
    return false;
  }
  // Another's experiment, found by listing them all: not this worker's to work on. One named on
  // the command line is an error.
  if (asked.status().code() == absl::StatusCode::kPermissionDenied && !e.named) {
    Log(absl::StrCat("experiment ", e.id, ": ", asked.status().message(), "; leaving it"));
    e.ended = true;
    return false;
  }
  if (!asked.ok()) return asked.status();
  e.seen = true;
  if (asked->tasks().empty()) {
    if (Terminal(asked->state())) e.ended = true;
    return false;  // the generation awaits others' results
  }
  if (!e.evaluator) {
    if (auto s = Prepare(e); !s.ok()) return s;
  }
  std::vector<opt::PairCandidate> batch;
  batch.reserve(asked->tasks_size());
  for (const v1::PairTask& t : asked->tasks()) {
    opt::PairCandidate c;
    c.id = t.id();
    c.generation = static_cast<int>(t.generation());
    c.population = t.population();
    c.index = static_cast<int>(t.index());
    c.pair = t.pair();
    batch.push_back(std::move(c));
  }
  const auto start = Clock::now();
  auto evaluated = opt::EvaluateCandidates(*e.evaluator, batch);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (!evaluated.ok()) return evaluated.status();
  stats_.evaluate_s += seconds;
  stats_.evaluations += evaluated->size();
  ++stats_.batches;
  std::vector<v1::PairFitness> results;
  results.reserve(evaluated->size());
  for (const opt::PairResult& r : *evaluated) {
    v1::PairFitness f;
    f.set_id(r.id);
    f.set_distance_cm(r.evaluation.distance_cm());
    f.set_failed(r.evaluation.failed());
    results.push_back(f);
  }
  const std::uint64_t accepted_before = stats_.accepted;
  if (auto s = Tell(e, results); !s.ok()) return s;
  Log(absl::StrCat("experiment ", e.id, " generation ", batch.front().generation, ": ", batch.size(),
                   " pairs in ", absl::StrFormat("%.2f", seconds), " s, ", stats_.accepted - accepted_before,
                   " recorded"));
  return true;
}

absl::StatusOr<WorkerStats> Worker::Run() {
  if (options_.server.empty()) return absl::InvalidArgumentError("server: must not be empty");
  if (options_.threads < 0) return absl::InvalidArgumentError(absl::StrCat("threads: ", options_.threads, " must be >= 0"));
  if (options_.batch < 0) return absl::InvalidArgumentError(absl::StrCat("batch: ", options_.batch, " must be >= 0"));
  if (!(options_.timeout_s > 0) || !std::isfinite(options_.timeout_s)) {
    return absl::InvalidArgumentError(absl::StrCat("timeout_s: ", options_.timeout_s, " must be finite and > 0"));
  }
  if (!(options_.max_backoff_s > 0) || !std::isfinite(options_.max_backoff_s)) {
    return absl::InvalidArgumentError(absl::StrCat("max_backoff_s: ", options_.max_backoff_s, " must be finite and > 0"));
  }
  if (!(options_.give_up_s >= 0) || !std::isfinite(options_.give_up_s)) {
    return absl::InvalidArgumentError(absl::StrCat("give_up_s: ", options_.give_up_s, " must be finite and >= 0"));
  }
  key_ = options_.client_key.empty() ? DefaultKey() : options_.client_key;
  const int threads = options_.threads > 0 ? options_.threads
                                           : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  batch_ = options_.batch > 0 ? options_.batch : 2 * threads;
  for (const std::string& id : options_.experiments) {
    experiments_[id].id = id;
    experiments_[id].named = true;
  }
  const bool named = !options_.experiments.empty();

  double idle_s = 0.05;
  while (!Stopped()) {
    if (!named) {
      if (auto s = Discover(); !s.ok()) {
        if (s.code() == absl::StatusCode::kCancelled) return stats_;
        return s;
      }
    }
    bool worked = false;
    for (auto& [id, e] : experiments_) {
      if (e.ended || Stopped()) continue;
      auto served = Serve(e);
      if (!served.ok()) {
        if (served.status().code() == absl::StatusCode::kCancelled) return stats_;
        return served.status();
      }
      worked = worked || *served;
    }
    if (named && std::all_of(experiments_.begin(), experiments_.end(), [](const auto& kv) { return kv.second.ended; })) {
      break;
    }
    if (worked) {
      idle_s = 0.05;
    } else {
      Sleep(idle_s);  // a generation that awaits others' results, or nothing to work on
      idle_s = std::min(idle_s * 2, std::min(0.5, options_.max_backoff_s));
    }
  }
  return stats_;
}

}  // namespace

absl::StatusOr<WorkerStats> RunWorker(const WorkerOptions& options) { return Worker(options).Run(); }

}  // namespace coevo::client
