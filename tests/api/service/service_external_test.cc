// External populations through the service: a client proposes a population's genomes (Propose),
// the pairs are evaluated (by the client's own ask/tell loop or the server's Run), and the client
// reads back each candidate's credited fitness (GetProposalResults). Every refusal, idempotency,
// a restart on the same store, and a server-driven run that waits for genomes.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/experiments/experiment_spec.h"
#include "api/service/service_test_support.h"
#include "model/random.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

constexpr int kLength = 32;  // the controller genome at the paper's hidden size 5

v1::ExperimentSpec ExternalSpec(int generations = 3, int population = 4) {
  v1::ExperimentSpec spec = SmallSpec(generations, population);
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  spec.mutable_external_controllers()->set_population_size(population);
  return spec;
}

v1::Genome Weights(const std::vector<double>& w) {
  v1::Genome g;
  for (double x : w) g.mutable_controller()->add_weights(x);
  return g;
}

// A client's optimizer: generation 0 drawn from a seeded generator, generation g + 1 sampled
// around the best individual of g's read-back, so that the proposals depend on the results.
std::vector<v1::Genome> ClientGeneration(int generation, const std::vector<v1::Genome>& last,
                                         const std::vector<double>& fitness, int size) {
  model::Rng rng(model::DeriveSeed({11, static_cast<std::uint64_t>(generation)}));
  std::vector<v1::Genome> out;
  int best = 0;
  for (int i = 1; i < static_cast<int>(fitness.size()); ++i) {
    if (fitness[i] > fitness[best]) best = i;
  }
  for (int i = 0; i < size; ++i) {
    std::vector<double> w(kLength);
    for (int j = 0; j < kLength; ++j) {
      const double centre = last.empty() ? 0.0 : last[best].controller().weights(j);
      w[j] = std::clamp(centre + (last.empty() ? 1.0 : 0.2) * rng.Normal(), -2.0, 2.0);
    }
    out.push_back(Weights(w));
  }
  return out;
}

std::vector<double> FitnessOf(const v1::GetProposalResultsResponse& r) {
  std::vector<double> out;
  for (const auto& x : r.results()) out.push_back(x.fitness());
  return out;
}

// Tells FakeDistance for every pair it can ask until none is left to ask.
void TellWhatIsAsked(client::Client& c, const std::string& id) {
  for (;;) {
    auto tasks = c.AskPairs(id, 100, "evaluator");
    ASSERT_TRUE(tasks.ok()) << tasks.status();
    if (tasks->empty()) return;
    const std::vector<v1::PairFitness> results = FakeResults(*tasks);
    ASSERT_TRUE(c.Tell(id, results).ok());
  }
}

// The client's whole loop, the pairs evaluated by the client itself: propose generation g, tell
// its pairs, read its results back, propose g + 1, until the experiment ends.
void DriveAsAClient(client::Client& c, const std::string& id, int size) {
  std::vector<v1::Genome> genomes;
  std::vector<double> fitness;
  for (int g = 0; g < 100; ++g) {
    auto e = c.GetExperiment(id);
    ASSERT_TRUE(e.ok());
    if (e->state() == v1::COMPLETED) return;
    ASSERT_EQ(e->awaiting_proposals_size(), 1);
    ASSERT_EQ(static_cast<int>(e->awaiting_proposals(0).generation()), g);
    genomes = ClientGeneration(g, genomes, fitness, size);
    auto proposed = c.Propose(id, v1::POPULATION_CONTROLLERS, g, genomes);
    ASSERT_TRUE(proposed.ok()) << proposed.status();
    EXPECT_EQ(proposed->accepted(), static_cast<std::uint32_t>(size));
    TellWhatIsAsked(c, id);
    auto results = c.GetProposalResults(id, v1::POPULATION_CONTROLLERS, g);
    ASSERT_TRUE(results.ok()) << results.status();
    ASSERT_TRUE(results->complete());
    fitness = FitnessOf(*results);
  }
}

// The same loop on a co-evolution in this process: what the service must reproduce.
std::vector<std::string> InProcessHistory(const v1::ExperimentSpec& spec, int size) {
  auto prepared = PrepareExperiment(spec);
  EXPECT_TRUE(prepared.ok()) << prepared.status();
  auto run = opt::Coevolution::Create(prepared->options);
  EXPECT_TRUE(run.ok());
  std::vector<v1::Genome> genomes;
  std::vector<double> fitness;
  for (int g = 0; (*run)->running(); ++g) {
    genomes = ClientGeneration(g, genomes, fitness, size);
    EXPECT_TRUE((*run)->ProposeGenomes(v1::POPULATION_CONTROLLERS, g, 0, genomes).ok());
    while ((*run)->running() && (*run)->generation() == g) {
      std::vector<opt::PairResult> results;
      for (const auto& p : (*run)->AskPairs(1000)) {
        opt::PairResult r;
        r.id = p.id;
        r.evaluation.set_distance_cm(FakeDistance(p.pair));
        results.push_back(r);
      }
      EXPECT_TRUE((*run)->TellPairs(results).ok());
    }
    fitness.clear();
    const auto read = (*run)->ResultsOf(v1::POPULATION_CONTROLLERS, g);
    EXPECT_TRUE(read.ok()) << read.status();
    if (!read.ok()) break;
    for (const auto& x : read->individuals) fitness.push_back(x.fitness);
  }
  std::vector<std::string> rows;
  for (const auto& row : (*run)->history()) rows.push_back(opt::ToProto(row).SerializeAsString());
  return rows;
}

std::vector<std::string> HistoryRows(const v1::Experiment& e) {
  std::vector<std::string> rows;
  for (const auto& r : e.history()) rows.push_back(r.SerializeAsString());
  return rows;
}

std::string Message(const absl::Status& s) { return std::string(s.message()); }

TEST(ServiceExternal, AClientsOwnOptimizerCompletesAnExperimentWithTheHistoryOfTheSameProposalsInProcess) {
  TestServer t;
  auto e = t.client->CreateExperiment(ExternalSpec());
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->spec().external_controllers().population_size(), 4u);
  EXPECT_EQ(e->spec().external_controllers().weight_bound(), 2.0);  // the controller GA's
  ASSERT_EQ(e->awaiting_proposals_size(), 1);
  const v1::AwaitedProposal& awaited = e->awaiting_proposals(0);
  EXPECT_EQ(awaited.population(), v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(awaited.generation(), 0u);
  EXPECT_EQ(awaited.count(), 4u);
  EXPECT_EQ(awaited.missing(), 4u);
  EXPECT_EQ(awaited.genome_length(), static_cast<std::uint32_t>(kLength));
  // No pair to evaluate while the genomes are missing.
  auto none = t.client->AskPairs(e->id(), 10);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  DriveAsAClient(*t.client, e->id(), 4);
  auto done = t.client->GetExperiment(e->id(), /*include_history=*/true);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state(), v1::COMPLETED);
  EXPECT_EQ(done->awaiting_proposals_size(), 0);
  EXPECT_EQ(done->history_size(), 6);  // 3 generations x 2 populations
  EXPECT_EQ(HistoryRows(*done), InProcessHistory(ExternalSpec(), 4));
  // The last generation is read back after the end.
  auto last = t.client->GetProposalResults(e->id(), v1::POPULATION_CONTROLLERS, 2);
  ASSERT_TRUE(last.ok()) << last.status();
  EXPECT_TRUE(last->complete());
  EXPECT_EQ(last->state(), v1::COMPLETED);
}

TEST(ServiceExternal, ProposeIsIdempotentAndTheGenerationMayComeInPieces) {
  TestServer t;
  auto e = t.client->CreateExperiment(ExternalSpec());
  ASSERT_TRUE(e.ok());
  const auto genomes = ClientGeneration(0, {}, {}, 4);
  auto first = t.client->Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, {genomes[2], genomes[3]}, 2);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->accepted(), 2u);
  EXPECT_EQ(first->experiment().state(), v1::RUNNING);
  ASSERT_EQ(first->experiment().awaiting_proposals_size(), 1);
  EXPECT_EQ(first->experiment().awaiting_proposals(0).missing(), 2u);
  auto again = t.client->Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, {genomes[2], genomes[3]}, 2);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), 2u);
  auto whole = t.client->Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, genomes);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->accepted(), 2u);
  EXPECT_EQ(whole->duplicates(), 2u);
  EXPECT_EQ(whole->experiment().awaiting_proposals_size(), 0);
  // Once its results are in, a repeat of generation 0 is still a duplicate.
  TellWhatIsAsked(*t.client, e->id());
  auto late = t.client->Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, genomes);
  ASSERT_TRUE(late.ok()) << late.status();
  EXPECT_EQ(late->duplicates(), 4u);
  EXPECT_EQ(late->experiment().generation(), 1u);
}

TEST(ServiceExternal, EveryRefusalNamesTheFieldAndChangesNothing) {
  TestServer t;
  auto& c = *t.client;
  auto e = c.CreateExperiment(ExternalSpec());
  ASSERT_TRUE(e.ok());
  const std::string id = e->id();
  auto genomes = ClientGeneration(0, {}, {}, 4);
  const auto refused = [&](v1::Population population, int generation, std::vector<v1::Genome> g,
                           absl::StatusCode code, int first_index = 0) {
    auto r = c.Propose(id, population, generation, g, first_index);
    EXPECT_EQ(r.status().code(), code) << r.status();
    return Message(r.status());
  };
  auto wrong = genomes;
  wrong[3].mutable_controller()->mutable_weights()->RemoveLast();
  EXPECT_EQ(refused(v1::POPULATION_CONTROLLERS, 0, wrong, absl::StatusCode::kInvalidArgument),
            "genomes[3].controller.weights: expected 32 values, got 31");
  wrong = genomes;
  wrong[1].mutable_controller()->set_weights(5, std::numeric_limits<double>::infinity());
  EXPECT_EQ(refused(v1::POPULATION_CONTROLLERS, 0, wrong, absl::StatusCode::kInvalidArgument),
            "genomes[1].controller.weights[5]: inf is not finite");
  wrong = genomes;
  wrong[0].mutable_controller()->set_weights(0, -3);
  EXPECT_EQ(refused(v1::POPULATION_CONTROLLERS, 0, wrong, absl::StatusCode::kInvalidArgument),
            "genomes[0].controller.weights[0]: -3 is beyond the bound of 2 (external_controllers.weight_bound)");
  wrong = genomes;
  wrong.push_back(genomes[0]);
  EXPECT_THAT(refused(v1::POPULATION_CONTROLLERS, 0, wrong, absl::StatusCode::kInvalidArgument),
              HasSubstr("genomes: individuals 0..4 (first_index 0 and 5 genomes) go beyond the generation's 4"));
  EXPECT_EQ(refused(v1::POPULATION_CONTROLLERS, 1, genomes, absl::StatusCode::kFailedPrecondition),
            "generation: 1 is not the current one; population controllers is at generation 0");
  EXPECT_EQ(refused(v1::POPULATION_CONFIGURATION, 0, genomes, absl::StatusCode::kFailedPrecondition),
            "population: POPULATION_CONFIGURATION is not external in this experiment");
  EXPECT_THAT(refused(v1::POPULATION_UNSPECIFIED, 0, genomes, absl::StatusCode::kInvalidArgument),
              HasSubstr("population: Propose needs POPULATION_CONFIGURATION or POPULATION_CONTROLLERS"));
  EXPECT_THAT(Message(c.Propose("exp-404", v1::POPULATION_CONTROLLERS, 0, genomes).status()),
              HasSubstr("experiment_id"));
  // Nothing of those was kept.
  auto same = c.GetExperiment(id);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->state(), v1::CREATED);
  EXPECT_EQ(same->awaiting_proposals(0).missing(), 4u);
  // A full generation takes no other genome.
  ASSERT_TRUE(c.Propose(id, v1::POPULATION_CONTROLLERS, 0, genomes).ok());
  auto other = ClientGeneration(0, genomes, {1, 0, 0, 0}, 4);
  EXPECT_THAT(refused(v1::POPULATION_CONTROLLERS, 0, other, absl::StatusCode::kFailedPrecondition),
              HasSubstr("generation: 0 is already full"));
  // GetProposalResults: a generation that has not begun, a population that is not external.
  EXPECT_EQ(c.GetProposalResults(id, v1::POPULATION_CONTROLLERS, 5).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Message(c.GetProposalResults(id, v1::POPULATION_CONFIGURATION, 0).status()),
            "population: POPULATION_CONFIGURATION is not external in this experiment");
  // An experiment whose controllers are the GA's takes no proposal; nor does a finished one.
  auto ga = c.CreateExperiment(SmallSpec());
  ASSERT_TRUE(ga.ok());
  EXPECT_EQ(Message(c.Propose(ga->id(), v1::POPULATION_CONTROLLERS, 0, genomes).status()),
            "population: POPULATION_CONTROLLERS is not external in this experiment");
  ASSERT_TRUE(c.CancelExperiment(id).ok());
  EXPECT_THAT(Message(c.Propose(id, v1::POPULATION_CONTROLLERS, 0, other).status()), HasSubstr("is CANCELLED"));
  auto repeat = c.Propose(id, v1::POPULATION_CONTROLLERS, 0, genomes);  // what it holds: still a duplicate
  ASSERT_TRUE(repeat.ok()) << repeat.status();
  EXPECT_EQ(repeat->duplicates(), 4u);
  // A controllers-mode experiment has no configuration population.
  auto controllers = ExternalSpec();
  controllers.set_mode(v1::MODE_CONTROLLERS);
  auto mode = c.CreateExperiment(controllers);
  ASSERT_TRUE(mode.ok()) << mode.status();
  EXPECT_EQ(Message(c.Propose(mode->id(), v1::POPULATION_CONFIGURATION, 0, genomes).status()),
            "population: a controllers-mode experiment has no configuration population");
}

TEST(ServiceExternal, AcknowledgedProposalsSurviveARestartOnTheSameStore) {
  ServeOptions options;
  options.db = TempDir() + "/coevo.db";
  std::string id;
  const auto genomes = ClientGeneration(0, {}, {}, 4);
  {
    TestServer t(options);
    auto e = t.client->CreateExperiment(ExternalSpec());
    ASSERT_TRUE(e.ok());
    id = e->id();
    ASSERT_TRUE(t.client->Propose(id, v1::POPULATION_CONTROLLERS, 0, genomes).ok());
    // Part of generation 0 told.
    auto tasks = t.client->AskPairs(id, 3, "w");
    ASSERT_TRUE(tasks.ok());
    ASSERT_EQ(tasks->size(), 3u);
    const std::vector<v1::PairFitness> results = FakeResults(*tasks);
    ASSERT_TRUE(t.client->Tell(id, results).ok());
  }
  TestServer restarted(options);
  auto resumed = restarted.client->GetExperiment(id);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->evaluations(), 3u);
  EXPECT_EQ(resumed->awaiting_proposals_size(), 0);  // generation 0's genomes are there
  auto repeat = restarted.client->Propose(id, v1::POPULATION_CONTROLLERS, 0, genomes);
  ASSERT_TRUE(repeat.ok()) << repeat.status();
  EXPECT_EQ(repeat->duplicates(), 4u);
  // Generation 0 finished after the restart, generation 1 proposed in part, restarted again.
  TellWhatIsAsked(*restarted.client, id);
  auto g0 = restarted.client->GetProposalResults(id, v1::POPULATION_CONTROLLERS, 0);
  ASSERT_TRUE(g0.ok() && g0->complete());
  const auto g1 = ClientGeneration(1, genomes, FitnessOf(*g0), 4);
  ASSERT_TRUE(restarted.client->Propose(id, v1::POPULATION_CONTROLLERS, 1, {g1[0]}).ok());
  restarted.server.reset();
  TestServer again(options);
  auto partial = again.client->GetExperiment(id);
  ASSERT_TRUE(partial.ok());
  ASSERT_EQ(partial->awaiting_proposals_size(), 1);
  EXPECT_EQ(partial->awaiting_proposals(0).generation(), 1u);
  EXPECT_EQ(partial->awaiting_proposals(0).missing(), 3u);
  // The rest of the run, and the history of one without restarts.
  ASSERT_TRUE(again.client->Propose(id, v1::POPULATION_CONTROLLERS, 1, g1).ok());
  TellWhatIsAsked(*again.client, id);
  auto g1_results = again.client->GetProposalResults(id, v1::POPULATION_CONTROLLERS, 1);
  ASSERT_TRUE(g1_results.ok() && g1_results->complete());
  const auto g2 = ClientGeneration(2, g1, FitnessOf(*g1_results), 4);
  ASSERT_TRUE(again.client->Propose(id, v1::POPULATION_CONTROLLERS, 2, g2).ok());
  TellWhatIsAsked(*again.client, id);
  auto done = again.client->GetExperiment(id, true);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state(), v1::COMPLETED);
  EXPECT_EQ(HistoryRows(*done), InProcessHistory(ExternalSpec(), 4));
}

TEST(ServiceExternal, AServerDrivenRunWaitsForTheGenomesAndCompletesOnceTheyCome) {
  TestServer t;
  auto e = t.client->CreateExperiment(ExternalSpec(2, 3));
  ASSERT_TRUE(e.ok());
  const std::string id = e->id();
  std::vector<v1::Progress> seen;
  absl::Status streamed;
  std::thread run([&] {
    client::Client c(t.target());
    streamed = c.Run(id, [&](const v1::Progress& p) {
      seen.push_back(p);
      return true;
    });
  });
  std::vector<v1::Genome> genomes;
  std::vector<double> fitness;
  for (int g = 0; g < 2; ++g) {
    genomes = ClientGeneration(g, genomes, fitness, 3);
    // The driver holds no pair meanwhile, so a client's AskPairs gets none.
    auto none = t.client->AskPairs(id, 10, "someone");
    ASSERT_TRUE(none.ok());
    EXPECT_TRUE(none->empty());
    ASSERT_TRUE(t.client->Propose(id, v1::POPULATION_CONTROLLERS, g, genomes).ok());
    auto results = t.client->AwaitProposalResults(id, v1::POPULATION_CONTROLLERS, g, 0.01, 120);
    ASSERT_TRUE(results.ok()) << results.status();
    EXPECT_TRUE(results->complete());
    fitness = FitnessOf(*results);
  }
  run.join();
  EXPECT_TRUE(streamed.ok()) << streamed;
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(seen.back().done());
  EXPECT_EQ(seen.back().experiment().state(), v1::COMPLETED);
  int rows = 0;
  for (const auto& p : seen) rows += p.has_row();
  EXPECT_EQ(rows, 4);
  // A run waiting for genomes is cancelled like any other, and its stream ends.
  auto waiting = t.client->CreateExperiment(ExternalSpec(2, 3));
  ASSERT_TRUE(waiting.ok());
  std::atomic<bool> ended{false};
  std::thread second([&] {
    client::Client c(t.target());
    (void)c.Run(waiting->id(), [](const v1::Progress&) { return true; });
    ended = true;
  });
  for (int i = 0; i < 200; ++i) {
    auto x = t.client->GetExperiment(waiting->id());
    if (x.ok() && x->state() == v1::RUNNING) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(t.client->CancelExperiment(waiting->id()).ok());
  second.join();
  EXPECT_TRUE(ended.load());
  auto cancelled = t.client->GetExperiment(waiting->id());
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->state(), v1::CANCELLED);
  EXPECT_EQ(cancelled->awaiting_proposals_size(), 0);
}

}  // namespace
}  // namespace coevo::api
