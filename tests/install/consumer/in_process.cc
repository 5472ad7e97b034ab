// An in-process ask/tell loop on worm5 with an installed coevo. Prints the best distance.
#include <cstdio>

#include "api/experiments/experiment_spec.h"
#include "eval/local_evaluator.h"  // DefaultEvaluatorFactory()
#include "eval/evaluator.h"
#include "optimizers/coevolution.h"
#include "spec.h"

int main() {
  using namespace coevo;
  const v1::ExperimentSpec spec = SmallWorm5Spec();
  auto prepared = api::PrepareExperiment(spec);
  if (!prepared.ok()) return std::fprintf(stderr, "%s\n", std::string(prepared.status().message()).c_str()), 1;
  auto evaluator = eval::MakeEvaluator(eval::DefaultEvaluatorFactory(), prepared->robot, prepared->spec.physics(), {});
  if (!evaluator.ok()) return std::fprintf(stderr, "%s\n", std::string(evaluator.status().message()).c_str()), 1;
  auto run = opt::Coevolution::Create(prepared->options);
  if (!run.ok()) return std::fprintf(stderr, "%s\n", std::string(run.status().message()).c_str()), 1;
  while ((*run)->running()) {
    auto batch = (*run)->AskPairs(8);
    auto results = opt::EvaluateCandidates(**evaluator, batch);
    if (!results.ok()) return std::fprintf(stderr, "%s\n", std::string(results.status().message()).c_str()), 1;
    if (auto s = (*run)->TellPairs(*results); !s.ok()) return std::fprintf(stderr, "%s\n", std::string(s.message()).c_str()), 1;
  }
  std::printf("in_process: %lld evaluations, best %.3f cm\n", static_cast<long long>((*run)->evaluations()),
              (*run)->best_pair() ? (*run)->best_pair()->evaluation.distance_cm() : 0.0);
  return 0;
}
