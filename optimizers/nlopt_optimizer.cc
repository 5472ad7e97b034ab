#include "optimizers/nlopt_optimizer.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "model/controller.h"
#include "model/random.h"

namespace coevo::opt {
namespace {

using NloptHandle = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;
using Objective = std::function<double(const std::vector<double>&)>;

// Thrown by an instance's objective when it is asked to stop; the callback turns it into
// nlopt_force_stop like any other exception.
struct StopRequested {};

bool IsDerivativeBased(const std::string& name) { return name.size() > 1 && name[1] == 'D'; }
bool NeedsLocalOptimizer(const std::string& name) {
  return absl::StrContains(name, "MLSL") || absl::StrContains(name, "AUGLAG");
}
bool IsCompiled(nlopt_algorithm a) {
  return !absl::StrContains(nlopt_algorithm_name(a), "NOT COMPILED");
}

std::string AlgorithmName(int a) {
  const char* name = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
  return name != nullptr ? name : absl::StrCat("#", a);
}

// The number of the algorithm called `name`, or -1. Not nlopt_algorithm_from_string, which
// answers an unknown name with -1 as an nlopt_algorithm: a value outside the enumeration, whose
// load is undefined behaviour in C++ (UBSan: "not a valid value for type 'nlopt_algorithm'").
int FindAlgorithm(const std::string& name) {
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const char* known = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (known != nullptr && name == known) return a;
  }
  return -1;
}

absl::StatusOr<int> ResolveAlgorithm(const std::string& field, const std::string& requested) {
  std::string name = absl::AsciiStrToUpper(requested);
  if (absl::StartsWith(name, "NLOPT_")) name = name.substr(6);
  const int found = FindAlgorithm(name);
  if (found < 0) {
    std::vector<std::string> known;
    for (const NloptAlgorithmInfo& info : ListNloptAlgorithms()) known.push_back(info.name);
    return absl::InvalidArgumentError(absl::StrCat(field, ": unknown NLopt algorithm \"",
                                                   requested, "\"; available: ",
                                                   absl::StrJoin(known, ", ")));
  }
  if (IsDerivativeBased(name)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": ", name, " needs a gradient, which a simulated robot does not give"));
  }
  const auto a = static_cast<nlopt_algorithm>(found);
  if (!IsCompiled(a)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", name, " is not compiled into this NLopt"));
  }
  return static_cast<int>(a);
}

struct CallbackContext {
  const Objective* objective = nullptr;
  nlopt_opt opt = nullptr;
  std::exception_ptr error;
  std::vector<double> x;
  int evaluations = 0;
};

// The one NLopt callback. Nothing may unwind through NLopt's C frames: an exception is kept,
// NLopt is told to stop, and RunOnce rethrows it after nlopt_optimize has returned.
double Trampoline(unsigned n, const double* x, double* gradient, void* data) {
  auto* ctx = static_cast<CallbackContext*>(data);
  try {
    if (ctx->error) {  // NLopt may call again before it notices the forced stop
      nlopt_force_stop(ctx->opt);
      return 0.0;
    }
    if (gradient != nullptr) std::fill(gradient, gradient + n, 0.0);  // never: LD_/GD_ refused
    ctx->x.assign(x, x + n);
    const double value = (*ctx->objective)(ctx->x);
    ++ctx->evaluations;
    return value;
  } catch (...) {
    ctx->error = std::current_exception();
    nlopt_force_stop(ctx->opt);
    return 0.0;
  }
}

absl::Status Check(nlopt_result result, const char* what) {
  if (result >= 0) return absl::OkStatus();
  return absl::InternalError(
      absl::StrCat(what, " failed: ", nlopt_result_to_string(result)));
}

absl::StatusOr<NloptHandle> MakeNlopt(const NloptOptions& options, int algorithm,
                                      int local_algorithm, CallbackContext* ctx) {
  const unsigned n = static_cast<unsigned>(options.dimension());
  NloptHandle opt(nlopt_create(static_cast<nlopt_algorithm>(algorithm), n), &nlopt_destroy);
  if (opt == nullptr) return absl::InternalError("nlopt_create failed");
  const std::string name = AlgorithmName(algorithm);
  if (absl::Status s = Check(nlopt_set_lower_bounds1(opt.get(), -options.weight_bound),
                             "nlopt_set_lower_bounds1");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = Check(nlopt_set_upper_bounds1(opt.get(), options.weight_bound),
                             "nlopt_set_upper_bounds1");
      !s.ok()) {
    return s;
  }
  if (options.xtol_rel > 0) nlopt_set_xtol_rel(opt.get(), options.xtol_rel);
  if (options.ftol_rel > 0) nlopt_set_ftol_rel(opt.get(), options.ftol_rel);
  if (options.nlopt_population > 0) {
    if (absl::Status s = Check(nlopt_set_population(opt.get(),
                                                    static_cast<unsigned>(options.nlopt_population)),
                               "nlopt_set_population");
        !s.ok()) {
      return s;
    }
  }
  if (NeedsLocalOptimizer(name)) {
    // MLSL without a local optimizer crashes in NLopt 2.7; always give one.
    NloptHandle local(nlopt_create(static_cast<nlopt_algorithm>(local_algorithm), n),
                      &nlopt_destroy);
    if (local == nullptr) return absl::InternalError("nlopt_create (local) failed");
    nlopt_set_lower_bounds1(local.get(), -options.weight_bound);
    nlopt_set_upper_bounds1(local.get(), options.weight_bound);
    if (options.local_xtol_rel > 0) nlopt_set_xtol_rel(local.get(), options.local_xtol_rel);
    if (absl::Status s = Check(nlopt_set_local_optimizer(opt.get(), local.get()),
                               "nlopt_set_local_optimizer");
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = Check(nlopt_set_max_objective(opt.get(), &Trampoline, ctx),
                             "nlopt_set_max_objective");
      !s.ok()) {
    return s;
  }
  ctx->opt = opt.get();
  return opt;
}

// One nlopt_optimize run on this thread. CANCELLED when the objective asked NLopt to stop.
absl::StatusOr<NloptRunResult> RunOnce(const NloptOptions& options, int algorithm,
                                       int local_algorithm, int instance, int run,
                                       const Objective& objective, int max_evaluations) {
  CallbackContext ctx;
  ctx.objective = &objective;
  absl::StatusOr<NloptHandle> opt = MakeNlopt(options, algorithm, local_algorithm, &ctx);
  if (!opt.ok()) return opt.status();
  if (max_evaluations > 0) nlopt_set_maxeval(opt->get(), max_evaluations);
  nlopt_srand(static_cast<unsigned long>(NloptRunSeed(options, instance, run)));
  std::vector<double> x = NloptStartPoint(options, instance, run);
  double f = 0;
  const nlopt_result result = nlopt_optimize(opt->get(), x.data(), &f);
  if (ctx.error) {
    try {
      std::rethrow_exception(ctx.error);
    } catch (const StopRequested&) {
      return absl::CancelledError("stopped");
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("the NLopt objective threw: ", e.what()));
    } catch (...) {
      return absl::InternalError("the NLopt objective threw a non-standard exception");
    }
  }
  // ROUNDOFF_LIMITED is NLopt's "converged as far as floating point allows".
  if (result < 0 && result != NLOPT_ROUNDOFF_LIMITED && result != NLOPT_FORCED_STOP) {
    const char* message = nlopt_get_errmsg(opt->get());
    return absl::InternalError(absl::StrCat(AlgorithmName(algorithm), ": nlopt_optimize failed: ",
                                            nlopt_result_to_string(result),
                                            message != nullptr ? absl::StrCat(" (", message, ")")
                                                               : std::string()));
  }
  return NloptRunResult{std::move(x), f, ctx.evaluations, nlopt_result_to_string(result)};
}

std::uint64_t Fingerprint(const double* x, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a over the bits of every value
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, &x[i], sizeof bits);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xffu;
      h *= 0x100000001b3ull;
    }
  }
  return h;
}

std::uint64_t Fingerprint(const std::vector<double>& x) { return Fingerprint(x.data(), x.size()); }

std::uint64_t Fingerprint(const v1::Genome& genome) {
  const auto& w = genome.controller().weights();
  return Fingerprint(w.data(), static_cast<std::size_t>(w.size()));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// One instance: a thread that runs nlopt_optimize (again and again with `restart`) and meets the
// optimizer at the objective. The optimizer's thread and this one never compute at once: one
// waits while the other runs, so the instance is a coroutine and its run is deterministic.
class NloptOptimizer::Instance {
 public:
  Instance(const NloptOptions& options, int algorithm, int local_algorithm, int index)
      : options_(options),
        algorithm_(algorithm),
        local_algorithm_(local_algorithm),
        index_(index),
        thread_([this] { Main(); }) {}

  ~Instance() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_requested_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  // Blocks until the instance has a point ready or has finished.
  void WaitIdle() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return state_ != State::kComputing; });
  }
  // After WaitIdle.
  bool finished() const { return state_ == State::kFinished; }
  const std::vector<double>& point() const { return point_; }
  const std::string& error() const { return error_; }
  const std::string& last_result() const { return last_result_; }

  // Hands `value` to the waiting objective and blocks until the next point or the end.
  void Tell(double value) {
    std::unique_lock<std::mutex> lock(mu_);
    value_ = value;
    state_ = State::kComputing;
    cv_.notify_all();
    cv_.wait(lock, [this] { return state_ != State::kComputing; });
  }

 private:
  enum class State { kComputing, kPointReady, kFinished };

  double HandOut(const std::vector<double>& x) {
    std::unique_lock<std::mutex> lock(mu_);
    if (stop_requested_) throw StopRequested{};
    point_ = x;
    state_ = State::kPointReady;
    cv_.notify_all();
    cv_.wait(lock, [this] { return value_.has_value() || stop_requested_; });
    if (stop_requested_) throw StopRequested{};
    const double value = *value_;
    value_.reset();
    return value;
  }

  void Main() {
    std::string error;
    std::string last_result;
    try {
      const Objective objective = [this](const std::vector<double>& x) { return HandOut(x); };
      for (int run = 0;; ++run) {
        absl::StatusOr<NloptRunResult> outcome =
            RunOnce(options_, algorithm_, local_algorithm_, index_, run, objective, 0);
        if (!outcome.ok()) {
          if (!absl::IsCancelled(outcome.status())) error = std::string(outcome.status().message());
          break;
        }
        last_result = outcome->result;
        // A run that evaluated nothing would restart forever.
        if (!options_.restart || outcome->evaluations == 0) break;
        std::lock_guard<std::mutex> lock(mu_);
        if (stop_requested_) break;
      }
    } catch (...) {
      error = "unexpected exception in the NLopt thread";
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      error_ = std::move(error);
      last_result_ = std::move(last_result);
      state_ = State::kFinished;
    }
    cv_.notify_all();
  }

  const NloptOptions options_;
  const int algorithm_;
  const int local_algorithm_;
  const int index_;
  std::mutex mu_;
  std::condition_variable cv_;
  State state_ = State::kComputing;
  std::vector<double> point_;
  std::optional<double> value_;
  bool stop_requested_ = false;
  std::string error_;
  std::string last_result_;
  std::thread thread_;  // last: it starts once every other member exists
};

// ---------------------------------------------------------------------------------------------

absl::Status NloptOptions::Validate() const {
  if (absl::StatusOr<int> a = ResolveAlgorithm("nlopt.algorithm", algorithm); !a.ok()) {
    return a.status();
  }
  if (NeedsLocalOptimizer(absl::AsciiStrToUpper(algorithm))) {
    absl::StatusOr<int> local = ResolveAlgorithm("nlopt.local_algorithm", local_algorithm);
    if (!local.ok()) return local.status();
    if (NeedsLocalOptimizer(AlgorithmName(*local))) {
      return absl::InvalidArgumentError(
          "nlopt.local_algorithm: must be a local algorithm that needs no local optimizer");
    }
  }
  if (hidden_size < 1 || hidden_size > model::kMaxHiddenSize) {
    return absl::InvalidArgumentError("nlopt.hidden_size: must be in 1..256");
  }
  if (!(weight_bound > 0 && weight_bound <= model::kMaxWeightBound)) {
    return absl::InvalidArgumentError("nlopt.weight_bound: must be in (0, 1e6]");
  }
  if (instances < 1 || instances > 256) {
    return absl::InvalidArgumentError(absl::StrCat("nlopt.instances: ", instances, " must be in 1..256"));
  }
  if (generation_size < instances) {
    return absl::InvalidArgumentError(absl::StrCat("nlopt.generation_size: ", generation_size,
                                                   " must be >= instances (", instances, ")"));
  }
  if (nlopt_population < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("nlopt.nlopt_population: ", nlopt_population, " must be >= 0 (0 = NLopt's)"));
  }
  if (!(xtol_rel >= 0) || !(ftol_rel >= 0) || !(local_xtol_rel >= 0)) {
    return absl::InvalidArgumentError("nlopt.xtol_rel/ftol_rel/local_xtol_rel: must be >= 0");
  }
  if (!std::isfinite(failure_fitness)) {
    return absl::InvalidArgumentError("nlopt.failure_fitness: must be finite");
  }
  return ValidateRunShape("nlopt");
}

int NloptOptions::dimension() const { return model::ControllerGenomeLength(hidden_size); }

std::vector<NloptAlgorithmInfo> ListNloptAlgorithms() {
  std::vector<NloptAlgorithmInfo> out;
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const auto algorithm = static_cast<nlopt_algorithm>(a);
    const std::string name = AlgorithmName(a);
    if (!IsCompiled(algorithm) || IsDerivativeBased(name)) continue;
    NloptAlgorithmInfo info;
    info.name = name;
    info.description = nlopt_algorithm_name(algorithm);
    info.global = name[0] == 'G';
    info.needs_local_optimizer = NeedsLocalOptimizer(name);
    out.push_back(std::move(info));
  }
  return out;
}

std::string NloptVersion() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  return absl::StrCat(major, ".", minor, ".", bugfix);
}

std::uint64_t NloptRunSeed(const NloptOptions& options, int instance, int run) {
  return model::DeriveSeed({options.seed.value_or(0), static_cast<std::uint64_t>(options.population),
                            static_cast<std::uint64_t>(instance), static_cast<std::uint64_t>(run),
                            kStreamNloptSrand});
}

std::vector<double> NloptStartPoint(const NloptOptions& options, int instance, int run) {
  model::Rng rng(model::DeriveSeed({options.seed.value_or(0),
                                    static_cast<std::uint64_t>(options.population),
                                    static_cast<std::uint64_t>(instance),
                                    static_cast<std::uint64_t>(run), kStreamNloptStart}));
  std::vector<double> x(options.dimension());
  for (double& v : x) v = rng.Uniform(-options.weight_bound, options.weight_bound);
  return x;
}

absl::StatusOr<NloptRunResult> NloptMaximize(const NloptOptions& options,
                                             const Objective& objective, int max_evaluations) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  const int algorithm = *ResolveAlgorithm("nlopt.algorithm", options.algorithm);
  const int local = NeedsLocalOptimizer(AlgorithmName(algorithm))
                        ? *ResolveAlgorithm("nlopt.local_algorithm", options.local_algorithm)
                        : algorithm;
  return RunOnce(options, algorithm, local, 0, 0, objective, max_evaluations);
}

absl::StatusOr<std::unique_ptr<NloptOptimizer>> NloptOptimizer::Create(
    const NloptOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  const int algorithm = *ResolveAlgorithm("nlopt.algorithm", options.algorithm);
  const int local = NeedsLocalOptimizer(AlgorithmName(algorithm))
                        ? *ResolveAlgorithm("nlopt.local_algorithm", options.local_algorithm)
                        : algorithm;
  std::unique_ptr<NloptOptimizer> optimizer(new NloptOptimizer(options, algorithm, local));
  optimizer->StartInstances();
  optimizer->Start({});
  return optimizer;
}

NloptOptimizer::NloptOptimizer(const NloptOptions& options, int algorithm, int local_algorithm)
    : GenerationalOptimizer(Settings{"nlopt", AlgorithmName(algorithm), options.population,
                                     *options.seed, options.generation_size, options.budget,
                                     true}),
      options_(options),
      algorithm_(algorithm),
      local_algorithm_(local_algorithm),
      told_(options.instances) {}

NloptOptimizer::~NloptOptimizer() { instances_.clear(); }

void NloptOptimizer::StartInstances() {
  instances_.clear();
  finished_.assign(options_.instances, false);
  for (int i = 0; i < options_.instances; ++i) {
    instances_.push_back(std::make_unique<Instance>(options_, algorithm_, local_algorithm_, i));
  }
}

void NloptOptimizer::Shutdown() { instances_.clear(); }

v1::Genome NloptOptimizer::MakeGenome(const std::vector<double>& x) const {
  v1::Genome genome;
  genome.mutable_controller()->set_hidden_size(static_cast<std::uint32_t>(options_.hidden_size));
  for (double w : x) genome.mutable_controller()->add_weights(w);
  return genome;
}

void NloptOptimizer::FillSlots(std::vector<Slot>& slots) {
  const int k = static_cast<int>(instances_.size());
  const int size = static_cast<int>(slots.size());
  for (int i = 0; i < k; ++i) {
    Instance& instance = *instances_[i];
    instance.WaitIdle();
    if (!instance.error().empty()) {
      Fail(absl::StrCat("NLopt instance ", i, ": ", instance.error()));
      return;  // Fail shut the instances down
    }
    finished_[i] = instance.finished();
    // The instance serves slots i, i + k, ... in order; its current one is the first not told.
    int j = i;
    while (j < size && (slots[j].told || slots[j].skipped)) j += k;
    if (j >= size) continue;
    if (finished_[i]) {
      for (; j < size; j += k) slots[j].skipped = true;
    } else if (!slots[j].genome.has_value()) {
      slots[j].genome = MakeGenome(instance.point());
    }
  }
}

void NloptOptimizer::OnTold(int index, const Slot& slot) {
  const int i = index % static_cast<int>(instances_.size());
  const double value = slot.failed ? options_.failure_fitness : slot.fitness;
  v1::NloptTold told;
  told.set_point_fingerprint(Fingerprint(*slot.genome));
  told.set_value(value);
  told_[i].push_back(std::move(told));
  instances_[i]->Tell(value);
}

std::vector<v1::Genome> NloptOptimizer::Breed(const std::vector<Slot>& completed,
                                              int next_generation) {
  (void)completed;
  (void)next_generation;
  return {};  // NLopt proposes its points one by one, in FillSlots
}

std::optional<std::string> NloptOptimizer::Exhausted() const {
  if (instances_.empty()) return std::nullopt;
  for (bool finished : finished_) {
    if (!finished) return std::nullopt;
  }
  return absl::StrCat(settings().algorithm, " finished: ", instances_[0]->last_result());
}

void NloptOptimizer::SaveExtra(v1::OptimizerState* state) const {
  for (const std::vector<v1::NloptTold>& told : told_) {
    v1::NloptInstanceState* instance = state->add_nlopt_instances();
    for (const v1::NloptTold& t : told) *instance->add_told() = t;
  }
}

absl::Status NloptOptimizer::RestoreExtra(const v1::OptimizerState& state) {
  instances_.clear();
  if (state.nlopt_instances_size() != options_.instances) {
    return absl::InvalidArgumentError(absl::StrCat("state.nlopt_instances: saved with ",
                                                   state.nlopt_instances_size(),
                                                   " instances, this optimizer has ",
                                                   options_.instances));
  }
  told_.assign(options_.instances, {});
  for (int i = 0; i < options_.instances; ++i) {
    const auto& told = state.nlopt_instances(i).told();
    told_[i].assign(told.begin(), told.end());
  }
  finished_.assign(options_.instances, false);
  if (state.stop_reason() != v1::STOP_REASON_RUNNING) return absl::OkStatus();
  StartInstances();
  const auto diverged = [](int i, std::size_t k, const char* what) {
    return absl::FailedPreconditionError(
        absl::StrCat("state.nlopt_instances[", i, "]: replay diverged at value ", k, ": ", what,
                     " (a different NLopt build?)"));
  };
  for (int i = 0; i < options_.instances; ++i) {
    Instance& instance = *instances_[i];
    for (std::size_t k = 0; k < told_[i].size(); ++k) {
      instance.WaitIdle();
      if (!instance.error().empty()) return diverged(i, k, instance.error().c_str());
      if (instance.finished()) return diverged(i, k, "NLopt finished early");
      if (Fingerprint(instance.point()) != told_[i][k].point_fingerprint()) {
        return diverged(i, k, "NLopt proposed a different point");
      }
      instance.Tell(told_[i][k].value());
    }
    instance.WaitIdle();
  }
  // A slot holding a point not yet told must hold the point its instance now waits on.
  const int k = options_.instances;
  for (int j = 0; j < static_cast<int>(slots().size()); ++j) {
    const Slot& slot = slots()[j];
    if (!slot.genome.has_value() || slot.told) continue;
    Instance& instance = *instances_[j % k];
    if (instance.finished() || Fingerprint(instance.point()) != Fingerprint(*slot.genome)) {
      return absl::FailedPreconditionError(absl::StrCat(
          "state.slots[", j, "]: its point is not the one NLopt proposes after the replay"));
    }
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
