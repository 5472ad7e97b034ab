// An ask/tell loop through a coevo server with an installed coevo::client: the server proposes
// pairs, evaluates them (Evaluate on the experiment's robot and physics), and takes the results.
// Usage: through_server HOST:PORT. Prints the experiment's final state and best distance.
#include <chrono>
#include <cstdio>
#include <thread>

#include "cpp/client.h"
#include "spec.h"

int main(int argc, char** argv) {
  using namespace coevo;
  if (argc != 2) return std::fprintf(stderr, "usage: through_server HOST:PORT\n"), 2;
  client::Client c(argv[1]);
  const v1::ExperimentSpec spec = SmallWorm5Spec();
  auto created = c.CreateExperiment(spec);
  if (!created.ok()) return std::fprintf(stderr, "%s\n", std::string(created.status().message()).c_str()), 1;
  for (;;) {
    v1::AskRequest ask;
    ask.set_experiment_id(created->id());
    ask.set_count(8);
    ask.set_client_key("consumer");
    auto asked = c.AskPairs(ask);
    if (!asked.ok()) return std::fprintf(stderr, "%s\n", std::string(asked.status().message()).c_str()), 1;
    if (asked->tasks().empty()) {
      if (asked->state() != v1::RUNNING && asked->state() != v1::CREATED) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    v1::EvaluateRequest request;
    request.set_experiment_id(created->id());
    for (const auto& task : asked->tasks()) *request.add_pairs() = task.pair();
    auto evaluations = c.Evaluate(request);
    if (!evaluations.ok()) return std::fprintf(stderr, "%s\n", std::string(evaluations.status().message()).c_str()), 1;
    std::vector<v1::PairFitness> results;
    for (int i = 0; i < asked->tasks_size(); ++i) {
      v1::PairFitness f;
      f.set_id(asked->tasks(i).id());
      f.set_distance_cm((*evaluations)[i].distance_cm());
      f.set_failed((*evaluations)[i].failed());
      results.push_back(f);
    }
    if (auto told = c.Tell(created->id(), results); !told.ok()) {
      return std::fprintf(stderr, "%s\n", std::string(told.status().message()).c_str()), 1;
    }
  }
  auto done = c.GetExperiment(created->id());
  if (!done.ok()) return std::fprintf(stderr, "%s\n", std::string(done.status().message()).c_str()), 1;
  std::printf("through_server: %s, %llu evaluations, best %.3f cm\n", v1::ExperimentState_Name(done->state()).c_str(),
              static_cast<unsigned long long>(done->evaluations()), done->best_distance_cm());
  return 0;
}
