// An NLopt loop in the client drives the controller population of a co-evolution on a coevo
// server, while the server's configuration GA drives the motion sequences (docs/EMBEDDING.md,
// "Your own optimizer for a population"). The experiment's controllers are external
// (CONTROLLER_OPTIMIZER_EXTERNAL): individual i of every generation is the next point of NLopt
// run i (one run per individual, each from its own seeded start point), proposed to the server
// (Propose); the server pairs the individuals with collaborators from its GA, evaluates the pairs
// (its Run) and credits them; each credited fitness (GetProposalResults) goes back to its run as
// the value of its point. NLopt drives its own loop through a callback, so each run goes on a
// thread of its own whose objective hands the point out and waits for its value (AskTellNlopt).
// The same seeds give the same history, bit for bit.
//
//   coevo serve --listen 127.0.0.1:50051 &
//   build/clients/cpp/coevo_nlopt_population --server 127.0.0.1:50051 --generations 3 --population 4
#include <nlopt.h>

#include <algorithm>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <google/protobuf/util/json_util.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "cpp/client.h"

namespace {

using coevo::v1::POPULATION_CONTROLLERS;

// One NLopt run, asked and told: nlopt_optimize runs on a thread of its own; its objective hands
// each point out (Ask) and waits until its value is told (Tell). No exception crosses NLopt's
// frames: the objective only waits. Destroying it stops the run from inside the objective
// (nlopt_force_stop) and joins the thread.
class AskTellNlopt {
 public:
  AskTellNlopt(nlopt_algorithm algorithm, std::vector<double> start, double bound, unsigned long seed)
      : opt_(nlopt_create(algorithm, static_cast<unsigned>(start.size()))), x_(std::move(start)) {
    nlopt_set_lower_bounds1(opt_, -bound);
    nlopt_set_upper_bounds1(opt_, bound);
    nlopt_set_xtol_rel(opt_, 1e-6);
    nlopt_set_max_objective(opt_, &AskTellNlopt::Objective, this);
    thread_ = std::thread([this, seed] {
      nlopt_srand(seed);  // NLopt's random state is per thread: a stochastic algorithm stays seeded
      double best = 0;
      (void)nlopt_optimize(opt_, x_.data(), &best);  // ends converged, or stopped by the destructor
      std::lock_guard<std::mutex> lock(mu_);
      finished_ = true;
      cv_.notify_all();
    });
  }
  ~AskTellNlopt() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
      cv_.notify_all();
    }
    thread_.join();
    nlopt_destroy(opt_);
  }
  AskTellNlopt(const AskTellNlopt&) = delete;
  AskTellNlopt& operator=(const AskTellNlopt&) = delete;

  // The point the run wants the value of; once the run has ended, its best point (whose value
  // Tell then ignores).
  std::vector<double> Ask() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return point_.has_value() || finished_; });
    return finished_ ? x_ : *point_;
  }
  void Tell(double value) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    value_ = value;
    point_.reset();  // answered: the next Ask waits for the run's next point
    cv_.notify_all();
  }

 private:
  static double Objective(unsigned n, const double* x, double* /*gradient: derivative-free*/, void* data) {
    auto* self = static_cast<AskTellNlopt*>(data);
    std::unique_lock<std::mutex> lock(self->mu_);
    self->point_.emplace(x, x + n);
    self->cv_.notify_all();
    self->cv_.wait(lock, [&] { return self->value_.has_value() || self->stopping_; });
    if (self->stopping_) {
      nlopt_force_stop(self->opt_);
      return 0;
    }
    const double value = *self->value_;
    self->value_.reset();
    return value;
  }

  nlopt_opt opt_;
  std::vector<double> x_;  // the start point, then the best point once finished
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<std::vector<double>> point_;  // handed out, awaiting its value
  std::optional<double> value_;
  bool finished_ = false;
  bool stopping_ = false;
  std::thread thread_;  // last: started once the rest is constructed
};

// A value in [-bound, bound] from splitmix64 (portable, unlike std::uniform_real_distribution).
double Uniform(std::uint64_t* state, double bound) {
  std::uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return -bound + 2 * bound * static_cast<double>(z >> 11) * 0x1.0p-53;
}

struct Flags {
  std::string server = "127.0.0.1:50051";
  std::string robot = "worm5";
  std::string algorithm = "LN_COBYLA";
  std::string history_out;
  int generations = 3;
  int population = 4;
  int steps = 20;
  std::uint64_t seed = 1;        // the experiment's
  std::uint64_t start_seed = 1;  // the NLopt runs' start points and nlopt_srand
  coevo::client::ConnectionFiles connection;  // --tls, --tls-ca, --tls-cert, --tls-key, --token-file
};

// The usage on stderr after `error` (exit 2), or alone on stdout for --help (exit 0).
int Usage(const std::string& error) {
  std::fprintf(error.empty() ? stdout : stderr,
               "%s%s"
               "usage: coevo_nlopt_population [--server HOST:PORT] [--robot worm5] [--generations 3]\n"
               "       [--population 4] [--steps 20] [--seed 1] [--start-seed 1] [--algorithm LN_COBYLA]\n"
               "       [--history-out FILE] [--tls] [--tls-ca FILE] [--tls-cert FILE --tls-key FILE]\n"
               "       [--token-file FILE]\n",
               error.empty() ? "" : "coevo_nlopt_population: ", error.empty() ? "" : (error + "\n").c_str());
  return error.empty() ? 0 : 2;
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "coevo_nlopt_population: %s\n", std::string(status.ToString()).c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") return Usage("");
    if (arg == "--tls") {  // the one flag without a value
      flags.connection.tls = true;
      continue;
    }
    if (i + 1 >= argc) return Usage(absl::StrCat(arg, ": needs a value"));
    const std::string value = argv[++i];
    bool ok = true;
    if (arg == "--server") flags.server = value;
    else if (arg == "--robot") flags.robot = value;
    else if (arg == "--algorithm") flags.algorithm = value;
    else if (arg == "--history-out") flags.history_out = value;
    else if (arg == "--generations") ok = absl::SimpleAtoi(value, &flags.generations) && flags.generations >= 1;
    else if (arg == "--population") ok = absl::SimpleAtoi(value, &flags.population) && flags.population >= 1;
    else if (arg == "--steps") ok = absl::SimpleAtoi(value, &flags.steps) && flags.steps >= 1;
    else if (arg == "--seed") ok = absl::SimpleAtoi(value, &flags.seed);
    else if (arg == "--start-seed") ok = absl::SimpleAtoi(value, &flags.start_seed);
    else if (arg == "--tls-ca") flags.connection.tls_ca = value;
    else if (arg == "--tls-cert") flags.connection.tls_cert = value;
    else if (arg == "--tls-key") flags.connection.tls_key = value;
    else if (arg == "--token-file") flags.connection.token_file = value;
    else return Usage(absl::StrCat(arg, ": unknown flag"));
    if (!ok) return Usage(absl::StrCat(arg, ": ", value, " is not a valid value"));
  }
  const nlopt_algorithm algorithm = nlopt_algorithm_from_string(flags.algorithm.c_str());
  if (static_cast<int>(algorithm) < 0 || flags.algorithm.rfind("LD_", 0) == 0 || flags.algorithm.rfind("GD_", 0) == 0) {
    return Usage(absl::StrCat("--algorithm: ", flags.algorithm, " is not a derivative-free NLopt algorithm"));
  }

  // As the CLI's client flags (docs/SERVICE.md, "Security"): plaintext to a loopback server by default.
  const absl::StatusOr<coevo::client::Connection> connection = coevo::client::ReadConnection(flags.connection);
  if (!connection.ok()) return Usage(std::string(connection.status().message()));
  coevo::client::Client client(flags.server, *connection);
  coevo::v1::ExperimentSpec spec;
  spec.set_name("nlopt-controllers");
  spec.set_robot(flags.robot);
  spec.set_mode(coevo::v1::MODE_COEVOLUTION);
  spec.set_generations(static_cast<std::uint32_t>(flags.generations));
  spec.set_seed(flags.seed);
  spec.mutable_physics()->set_control_steps(static_cast<std::uint32_t>(flags.steps));
  spec.mutable_configuration_ga()->set_population_size(static_cast<std::uint32_t>(flags.population));
  spec.set_controller_optimizer(coevo::v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  spec.mutable_external_controllers()->set_population_size(static_cast<std::uint32_t>(flags.population));
  auto created = client.CreateExperiment(spec);
  if (!created.ok()) return Fail(created.status());
  const std::string id = created->id();
  // The server evaluates the pairs: start its run, without following its stream.
  if (auto s = client.Run(id, [](const coevo::v1::Progress&) { return false; }); !s.ok()) return Fail(s);
  auto experiment = client.GetExperiment(id);
  if (!experiment.ok()) return Fail(experiment.status());
  if (experiment->awaiting_proposals_size() != 1) return Fail(absl::InternalError("the experiment awaits no genomes"));
  const coevo::v1::AwaitedProposal& awaited = experiment->awaiting_proposals(0);
  const int size = static_cast<int>(awaited.count());
  const int length = static_cast<int>(awaited.genome_length());
  const double bound = experiment->spec().external_controllers().weight_bound();
  const std::uint32_t hidden = experiment->spec().hidden_size();
  std::printf("%s: %s, %d generations of %d controllers (%d weights in [-%g, %g]) from %d NLopt %s runs, "
              "motion sequences from the server's GA\n",
              id.c_str(), flags.robot.c_str(), flags.generations, size, length, bound, bound, size,
              flags.algorithm.c_str());

  std::vector<std::unique_ptr<AskTellNlopt>> runs;
  for (int i = 0; i < size; ++i) {
    std::uint64_t state = flags.start_seed * 1000003u + static_cast<std::uint64_t>(i);
    std::vector<double> start(length);
    for (double& w : start) w = Uniform(&state, bound);
    runs.push_back(std::make_unique<AskTellNlopt>(algorithm, std::move(start), bound,
                                                  static_cast<unsigned long>(state)));
  }

  coevo::v1::ExperimentState state = experiment->state();
  for (int generation = static_cast<int>(awaited.generation());
       state != coevo::v1::COMPLETED && state != coevo::v1::FAILED && state != coevo::v1::CANCELLED; ++generation) {
    std::vector<coevo::v1::Genome> genomes(size);
    for (int i = 0; i < size; ++i) {
      auto* c = genomes[i].mutable_controller();
      c->set_hidden_size(hidden);
      for (double w : runs[i]->Ask()) c->add_weights(w);
    }
    auto proposed = client.Propose(id, POPULATION_CONTROLLERS, generation, genomes);
    if (!proposed.ok()) return Fail(proposed.status());
    auto results = client.AwaitProposalResults(id, POPULATION_CONTROLLERS, generation);
    if (!results.ok()) return Fail(results.status());
    double best = 0, sum = 0;
    int told = 0;
    for (int i = 0; i < size; ++i) {
      const coevo::v1::ProposalResult& r = results->results(i);
      const bool ok = r.evaluated() && !r.failed();
      runs[i]->Tell(ok ? r.fitness() : 0.0);  // a failed evaluation counts as no distance
      if (!ok) continue;
      best = told == 0 ? r.fitness() : std::max(best, r.fitness());
      sum += r.fitness();
      ++told;
    }
    if (told > 0) {
      std::printf("generation %d: best %.3f cm, mean %.3f\n", generation, best, sum / told);
    } else {
      std::printf("generation %d: no successful evaluation\n", generation);
    }
    std::fflush(stdout);
    state = results->state();
    if (!results->complete()) break;  // the experiment ended inside this generation (its budget)
    auto now = client.GetExperiment(id);
    if (!now.ok()) return Fail(now.status());
    state = now->state();
  }

  auto done = client.GetExperiment(id, /*include_history=*/true);
  if (!done.ok()) return Fail(done.status());
  auto best = client.GetBest(id);
  if (!best.ok()) return Fail(best.status());
  std::printf("%s %s: %llu evaluations, best pair %.3f cm\n", id.c_str(),
              coevo::v1::ExperimentState_Name(done->state()).c_str(),
              static_cast<unsigned long long>(done->evaluations()), best->best().evaluation().distance_cm());
  if (!flags.history_out.empty()) {
    std::string json = "[\n";
    for (int i = 0; i < done->history_size(); ++i) {
      std::string row;
      google::protobuf::util::JsonPrintOptions options;
      options.preserve_proto_field_names = true;
      (void)google::protobuf::util::MessageToJsonString(done->history(i), &row, options);
      absl::StrAppend(&json, row, i + 1 < done->history_size() ? ",\n" : "\n");
    }
    json += "]\n";
    std::ofstream(flags.history_out) << json;
  }
  return done->state() == coevo::v1::COMPLETED ? 0 : 1;
}
