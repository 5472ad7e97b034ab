// External populations: the ExternalOptimizer (genomes proposed by a client, credits read back)
// and the co-evolution with one or both populations external.
#include "optimizers/external_optimizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "model/random.h"
#include "coevolution_test_support.h"
#include "optimizer_test_support.h"
#include "optimizers/coevolution.h"

namespace coevo::opt {
namespace {

using ::testing::HasSubstr;

constexpr int kModules = 5;
constexpr int kHidden = 1;
constexpr int kLength = 8;  // model::ControllerGenomeLength(1)

v1::Genome Weights(std::vector<double> w) {
  v1::Genome g;
  g.mutable_controller()->set_hidden_size(kHidden);
  for (double x : w) g.mutable_controller()->add_weights(x);
  return g;
}

// Individual `index` of a client's generation `generation`: weights in [-1, 1], all different.
v1::Genome ClientGenome(int generation, int index) {
  model::Rng rng(model::DeriveSeed({99, static_cast<std::uint64_t>(generation), static_cast<std::uint64_t>(index)}));
  std::vector<double> w(kLength);
  for (double& x : w) x = rng.Uniform(-1, 1);
  return Weights(w);
}

std::vector<v1::Genome> ClientGeneration(int generation, int size) {
  std::vector<v1::Genome> out;
  for (int i = 0; i < size; ++i) out.push_back(ClientGenome(generation, i));
  return out;
}

v1::Genome Motions(std::vector<int> modules) {
  v1::Genome g;
  g.mutable_motions();  // set, even with no action
  for (int m : modules) {
    v1::Action* a = g.mutable_motions()->add_actions();
    a->set_code(v1::Action::ROTATE);
    a->set_module(static_cast<std::uint32_t>(m));
    a->set_connector(0);
    a->set_angle_deg(90);
  }
  return g;
}

ExternalOptions Controllers(int size = 3) {
  ExternalOptions o;
  o.population = v1::POPULATION_CONTROLLERS;
  o.population_size = size;
  o.hidden_size = kHidden;
  o.weight_bound = 2;
  o.seed = 5;
  return o;
}

std::unique_ptr<ExternalOptimizer> MakeExternal(const ExternalOptions& options) {
  auto made = ExternalOptimizer::Create(options);
  EXPECT_TRUE(made.ok()) << made.status();
  return made.ok() ? *std::move(made) : nullptr;
}

std::string Message(const absl::Status& s) { return std::string(s.message()); }

// Tells every asked candidate the sum of its weights (failed where the sum is negative).
std::vector<Result> SumResults(const std::vector<Candidate>& asked) {
  std::vector<Result> out;
  for (const Candidate& c : asked) {
    double sum = 0;
    for (double w : c.genome.controller().weights()) sum += w;
    out.push_back(Result{c.id, sum < 0 ? 0.0 : sum, sum < 0});
  }
  return out;
}

// -- ExternalOptimizer ----------------------------------------------------------------------

TEST(ExternalOptimizer, HandsOutNothingUntilAClientProposesThenExactlyWhatWasProposed) {
  auto e = MakeExternal(Controllers(3));
  EXPECT_TRUE(e->Ask(10).empty());
  EXPECT_EQ(e->missing(), 3);
  EXPECT_FALSE(e->sequential());
  auto outcome = e->Propose(0, 0, ClientGeneration(0, 3));
  ASSERT_TRUE(outcome.ok()) << outcome.status();
  EXPECT_EQ(outcome->accepted, 3);
  EXPECT_EQ(outcome->duplicates, 0);
  EXPECT_EQ(e->missing(), 0);
  const std::vector<Candidate> asked = e->Ask(10);
  ASSERT_EQ(asked.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(asked[i].index, i);
    EXPECT_EQ(asked[i].id, 1u + i);  // ids by slot, from 1
    EXPECT_EQ(asked[i].genome.SerializeAsString(), ClientGenome(0, i).SerializeAsString());
  }
}

TEST(ExternalOptimizer, AGenerationMayArriveInPiecesInAnyOrder) {
  auto e = MakeExternal(Controllers(3));
  const auto genomes = ClientGeneration(0, 3);
  ASSERT_TRUE(e->Propose(0, 2, {genomes[2]}).ok());
  EXPECT_EQ(e->missing(), 2);
  std::vector<Candidate> asked = e->Ask(10);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(asked[0].index, 2);
  EXPECT_EQ(asked[0].id, 3u);
  ASSERT_TRUE(e->Propose(0, 0, {genomes[0], genomes[1]}).ok());
  asked = e->Ask(10);
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_EQ(asked[0].id, 1u);
  EXPECT_EQ(asked[1].id, 2u);
}

TEST(ExternalOptimizer, AProposalRepeatedIsDuplicatesAndADifferentGenomeIsRefused) {
  auto e = MakeExternal(Controllers(3));
  const auto genomes = ClientGeneration(0, 3);
  ASSERT_TRUE(e->Propose(0, 0, {genomes[0], genomes[1]}).ok());
  auto again = e->Propose(0, 0, {genomes[0], genomes[1], genomes[2]});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted, 1);
  EXPECT_EQ(again->duplicates, 2);
  EXPECT_EQ(e->Propose(0, 1, {genomes[1]})->duplicates, 1);
  v1::Genome other = genomes[1];
  other.mutable_controller()->set_weights(0, 0.5);
  auto conflict = e->Propose(0, 1, {other});
  EXPECT_EQ(conflict.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(Message(conflict.status()), HasSubstr("generation: 0 is already full"));
  auto fresh = MakeExternal(Controllers(3));
  ASSERT_TRUE(fresh->Propose(0, 1, {genomes[1]}).ok());
  conflict = fresh->Propose(0, 1, {other});
  EXPECT_EQ(conflict.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Message(conflict.status()),
            "genomes[0]: individual 1 of generation 0 was already proposed with a different genome");
  // -0.0 is another genome than 0.0: comparisons are of the bits.
  v1::Genome zero = Weights(std::vector<double>(kLength, 0.0));
  v1::Genome negative_zero = Weights(std::vector<double>(kLength, -0.0));
  ASSERT_TRUE(fresh->Propose(0, 0, {zero}).ok());
  EXPECT_FALSE(fresh->Propose(0, 0, {negative_zero}).ok());
}

TEST(ExternalOptimizer, ABadGenomeIsRefusedNamingTheFieldAndNothingOfTheRequestIsKept) {
  auto e = MakeExternal(Controllers(3));
  const auto good = ClientGeneration(0, 3);
  const auto refused = [&](std::vector<v1::Genome> genomes, int first_index = 0) {
    auto outcome = e->Propose(0, first_index, genomes);
    EXPECT_EQ(outcome.status().code(), absl::StatusCode::kInvalidArgument);
    return Message(outcome.status());
  };
  v1::Genome short_one = good[1];
  short_one.mutable_controller()->mutable_weights()->RemoveLast();
  EXPECT_EQ(refused({good[0], short_one}), "genomes[1].controller.weights: expected 8 values, got 7");
  v1::Genome nan = good[0];
  nan.mutable_controller()->set_weights(3, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(refused({nan}), "genomes[0].controller.weights[3]: nan is not finite");
  v1::Genome far = good[0];
  far.mutable_controller()->set_weights(2, 2.5);
  EXPECT_EQ(refused({far}), "genomes[0].controller.weights[2]: 2.5 is beyond the bound of 2 (external_controllers.weight_bound)");
  v1::Genome paper = good[0];
  paper.mutable_controller()->set_hidden_size(0);
  EXPECT_EQ(refused({paper}),
            "genomes[0].controller.hidden_size: 0, the experiment's controllers have 1 hidden neurons");
  EXPECT_THAT(refused({Motions({0})}), HasSubstr("genomes[0]: expected a controller genome (controller), got a motion sequence"));
  EXPECT_THAT(refused({v1::Genome()}), HasSubstr("genomes[0]: expected a controller genome (controller), got none"));
  EXPECT_EQ(refused({}), "genomes: none given");
  EXPECT_EQ(refused({good[0], good[1]}, 2),
            "genomes: individuals 2..3 (first_index 2 and 2 genomes) go beyond the generation's 3 "
            "(external_controllers.population_size)");
  // The good genome before a bad one was not kept either.
  EXPECT_EQ(e->missing(), 3);
  EXPECT_TRUE(e->Ask(10).empty());
}

TEST(ExternalOptimizer, MotionSequencesAreCheckedAgainstTheRobotAndTheLengths) {
  ExternalOptions o;
  o.population = v1::POPULATION_CONFIGURATION;
  o.population_size = 2;
  o.module_count = kModules;
  o.min_length = 1;
  o.max_length = 3;
  o.seed = 5;
  auto e = MakeExternal(o);
  const auto refused = [&](v1::Genome genome) { return Message(e->Propose(0, 0, {genome}).status()); };
  EXPECT_EQ(refused(Motions({0, 1, 2, 3})),
            "genomes[0].motions.actions: 4 actions, outside 1..3 (external_configurations.min_length, max_length)");
  EXPECT_EQ(refused(Motions({})),
            "genomes[0].motions.actions: 0 actions, outside 1..3 (external_configurations.min_length, max_length)");
  EXPECT_EQ(refused(Motions({9})), "genomes[0].motions.actions[0].module: unknown module 9 (the robot has 5)");
  EXPECT_THAT(refused(Weights(std::vector<double>(kLength, 0.0))), HasSubstr("expected a motion sequence (motions)"));
  auto ok = e->Propose(0, 0, {Motions({0, 4}), Motions({1})});
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(e->Ask(10).size(), 2u);
}

TEST(ExternalOptimizer, OnlyTheCurrentGenerationTakesGenomesAndTheLastCompletedOneIsReadBack) {
  auto e = MakeExternal(Controllers(3));
  auto later = e->Propose(1, 0, ClientGeneration(1, 3));
  EXPECT_EQ(later.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Message(later.status()), "generation: 1 is not the current one; population controllers is at generation 0");
  EXPECT_FALSE(e->completed().has_value());
  ASSERT_TRUE(e->Propose(0, 0, ClientGeneration(0, 3)).ok());
  const std::vector<Result> told = SumResults(e->Ask(10));
  ASSERT_TRUE(e->Tell(told).ok());
  EXPECT_EQ(e->generation(), 1);
  EXPECT_EQ(e->missing(), 3);
  EXPECT_TRUE(e->Ask(10).empty());
  ASSERT_TRUE(e->completed().has_value());
  EXPECT_EQ(e->completed()->generation, 0);
  ASSERT_EQ(e->completed()->results.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(e->completed()->results[i].id, told[i].id);
    EXPECT_EQ(e->completed()->results[i].fitness, told[i].fitness);
    EXPECT_EQ(e->completed()->results[i].failed, told[i].failed);
    EXPECT_EQ(e->completed()->genomes[i].SerializeAsString(), ClientGenome(0, i).SerializeAsString());
  }
  // A client that lost the reply to generation 0's proposal repeats it: duplicates.
  auto repeat = e->Propose(0, 0, ClientGeneration(0, 3));
  ASSERT_TRUE(repeat.ok()) << repeat.status();
  EXPECT_EQ(repeat->duplicates, 3);
  EXPECT_EQ(e->missing(), 3);
  auto changed = e->Propose(0, 0, ClientGeneration(5, 1));
  EXPECT_EQ(changed.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(Message(changed.status()), HasSubstr("generation: 0 is over (its results are in)"));
  // Generation 1 goes the same way, with new ids.
  ASSERT_TRUE(e->Propose(1, 0, ClientGeneration(1, 3)).ok());
  const std::vector<Candidate> next = e->Ask(10);
  ASSERT_EQ(next.size(), 3u);
  EXPECT_EQ(next[0].id, 4u);
  EXPECT_EQ(next[0].generation, 1);
}

TEST(ExternalOptimizer, ASavedStateKeepsTheProposalsAndTheCompletedGeneration) {
  auto a = MakeExternal(Controllers(3));
  ASSERT_TRUE(a->Propose(0, 0, ClientGeneration(0, 3)).ok());
  ASSERT_TRUE(a->Tell(SumResults(a->Ask(10))).ok());
  ASSERT_TRUE(a->Propose(1, 1, {ClientGenome(1, 1)}).ok());  // generation 1 in part, not asked yet
  auto b = MakeExternal(Controllers(3));
  ASSERT_TRUE(b->RestoreState(a->SaveState()).ok());
  EXPECT_EQ(b->SaveState().SerializeAsString(), a->SaveState().SerializeAsString());
  EXPECT_EQ(b->missing(), 2);
  EXPECT_EQ(b->completed()->generation, 0);
  EXPECT_EQ(b->Propose(0, 0, ClientGeneration(0, 3))->duplicates, 3);
  EXPECT_EQ(b->Propose(1, 1, {ClientGenome(1, 1)})->duplicates, 1);
  ASSERT_TRUE(b->Propose(1, 0, ClientGeneration(1, 3)).ok());
  ASSERT_TRUE(a->Propose(1, 0, ClientGeneration(1, 3)).ok());
  const auto from_a = a->Ask(10), from_b = b->Ask(10);
  ASSERT_EQ(from_a.size(), 3u);
  ASSERT_EQ(from_b.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ToProto(from_a[i]).SerializeAsString(), ToProto(from_b[i]).SerializeAsString());
  // A state of another size, or of another optimizer, is refused.
  auto other = MakeExternal(Controllers(4));
  EXPECT_FALSE(other->RestoreState(a->SaveState()).ok());
}

TEST(ExternalOptimizer, AStoppedOptimizerTakesNoNewGenomesButAcceptsRepeats) {
  auto e = MakeExternal(Controllers(2));
  ASSERT_TRUE(e->Propose(0, 0, {ClientGenome(0, 0)}).ok());
  e->Cancel();
  EXPECT_EQ(e->missing(), 0);
  EXPECT_EQ(e->Propose(0, 0, {ClientGenome(0, 0)})->duplicates, 1);
  auto refused = e->Propose(0, 1, {ClientGenome(0, 1)});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Message(refused.status()), "population controllers: its optimizer has stopped (cancelled)");
}

TEST(ExternalOptimizer, OptionsAreCheckedNamingTheSpecField) {
  ExternalOptions o = Controllers();
  o.population_size = 0;
  EXPECT_EQ(Message(ExternalOptimizer::Create(o).status()), "external_controllers.population_size: must be >= 1");
  o = Controllers();
  o.weight_bound = 0;
  EXPECT_EQ(Message(ExternalOptimizer::Create(o).status()), "external_controllers.weight_bound: must be in (0, 1e6]");
  o.population = v1::POPULATION_CONFIGURATION;
  o.module_count = 0;
  EXPECT_THAT(Message(ExternalOptimizer::Create(o).status()), HasSubstr("external_configurations.module_count"));
}

// -- the co-evolution with external populations ----------------------------------------------

CoevolutionOptions WithExternalControllers(int generations = 3) {
  CoevolutionOptions o;
  o.mode = CoevolutionMode::kCoevolution;
  o.seed = 2014;
  o.budget.max_generations = generations;
  o.configuration.module_count = kModules;
  o.configuration.population_size = 4;
  o.controller_optimizer = v1::CONTROLLER_OPTIMIZER_EXTERNAL;
  o.external_controllers.population_size = 4;
  o.external_controllers.hidden_size = kHidden;
  return o;
}

// A client's optimizer: generation g + 1 sampled around the best individual of generation g's
// read-back (its credits), so that the proposals depend on the results as an ask/tell loop's do.
std::vector<v1::Genome> NextGeneration(int generation, const std::vector<v1::Genome>& last,
                                       const ProposalResults* results, int size) {
  if (results == nullptr) return ClientGeneration(generation, size);
  int best = 0;
  for (int i = 1; i < size; ++i) {
    if (results->individuals[i].fitness > results->individuals[best].fitness) best = i;
  }
  std::vector<v1::Genome> out;
  model::Rng rng(model::DeriveSeed({7, static_cast<std::uint64_t>(generation)}));
  for (int i = 0; i < size; ++i) {
    std::vector<double> w(last[best].controller().weights().begin(), last[best].controller().weights().end());
    for (double& x : w) x = std::clamp(x + 0.2 * rng.Normal(), -2.0, 2.0);
    out.push_back(Weights(w));
  }
  return out;
}

// Drives a co-evolution whose controllers are external to its end: each generation proposed by
// NextGeneration (in `pieces` calls, last piece first), its pairs told in an order drawn from
// `shuffle_seed` in batches of `batch`, its results read back. Returns the read-backs.
std::vector<ProposalResults> DriveExternal(Coevolution& c, int pieces, std::uint64_t shuffle_seed, int batch) {
  const int size = c.controller_optimizer()->generation_size();
  std::vector<ProposalResults> read_back;
  std::vector<v1::Genome> genomes;
  for (int round = 0; c.running() && round < 100; ++round) {
    const std::vector<AwaitedProposal> awaited = c.AwaitedProposals();
    EXPECT_EQ(awaited.size(), 1u);
    if (awaited.empty()) break;
    const int g = awaited[0].generation;
    genomes = NextGeneration(g, genomes, read_back.empty() ? nullptr : &read_back.back(), size);
    const int per = (size + pieces - 1) / pieces;
    for (int start = (pieces - 1) * per; start >= 0; start -= per) {
      const int n = std::min(per, size - start);
      if (n <= 0) continue;
      auto outcome = c.ProposeGenomes(v1::POPULATION_CONTROLLERS, g, start,
                                      absl::MakeConstSpan(genomes.data() + start, static_cast<std::size_t>(n)));
      EXPECT_TRUE(outcome.ok()) << outcome.status();
    }
    while (c.running() && c.generation() == g) {
      const std::vector<PairCandidate> asked = c.AskPairs(1 << 20);
      EXPECT_FALSE(asked.empty());
      if (asked.empty()) return read_back;
      std::vector<PairResult> results = testing::EvaluatePairs(asked);
      if (shuffle_seed != 0) {
        std::vector<PairResult> shuffled;
        for (int i : testing::Shuffled(static_cast<int>(results.size()), shuffle_seed + round)) shuffled.push_back(results[i]);
        results = shuffled;
      }
      const std::size_t step = batch > 0 ? static_cast<std::size_t>(batch) : results.size();
      for (std::size_t i = 0; i < results.size(); i += step) {
        const std::size_t end = std::min(results.size(), i + step);
        EXPECT_TRUE(c.TellPairs(absl::MakeConstSpan(results.data() + i, end - i)).ok());
      }
    }
    auto results = c.ResultsOf(v1::POPULATION_CONTROLLERS, g);
    EXPECT_TRUE(results.ok()) << results.status();
    if (!results.ok()) break;
    EXPECT_TRUE(results->complete);
    read_back.push_back(*results);
  }
  return read_back;
}

TEST(CoevolutionWithExternalControllers, APopulationWaitsForItsGenomesThenPairsAndCreditsThemLikeAnyOther) {
  auto c = testing::MakeCoevolution(WithExternalControllers());
  // Random collaborators: no pair of either population before the controllers are proposed.
  EXPECT_TRUE(c->AskPairs(100).empty());
  ASSERT_EQ(c->AwaitedProposals().size(), 1u);
  const AwaitedProposal awaited = c->AwaitedProposals()[0];
  EXPECT_EQ(awaited.population, v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(awaited.generation, 0);
  EXPECT_EQ(awaited.count, 4);
  EXPECT_EQ(awaited.missing, 4);
  EXPECT_EQ(awaited.genome_length, kLength);
  const std::vector<v1::Genome> genomes = ClientGeneration(0, 4);
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, genomes).ok());
  EXPECT_TRUE(c->AwaitedProposals().empty());
  const std::vector<PairCandidate> asked = c->AskPairs(100);
  ASSERT_EQ(asked.size(), 8u);  // 4 controllers, then 4 configurations
  std::map<std::string, int> index_of;  // a controller's weights -> its index
  for (int i = 0; i < 4; ++i) index_of[genomes[i].controller().SerializeAsString()] = i;
  for (const PairCandidate& p : asked) {
    // Every pair's controller is one the client proposed; a controller's own pair has its own.
    ASSERT_TRUE(index_of.count(p.pair.controller().SerializeAsString())) << p.id;
    if (p.population == v1::POPULATION_CONTROLLERS) {
      EXPECT_EQ(index_of[p.pair.controller().SerializeAsString()], p.index);
    }
  }
  auto partial = c->ResultsOf(v1::POPULATION_CONTROLLERS, 0);
  ASSERT_TRUE(partial.ok());
  EXPECT_FALSE(partial->complete);
  EXPECT_FALSE(partial->individuals[0].evaluated);
  const std::vector<PairResult> results = testing::EvaluatePairs(asked);
  ASSERT_TRUE(c->TellPairs(results).ok());
  EXPECT_EQ(c->generation(), 1);
  // The credit (max, the paper's) of controller i: the best distance of every pair it was in,
  // its own and those where it was a configuration's random collaborator.
  std::vector<double> expected(4, -1);
  for (std::size_t t = 0; t < asked.size(); ++t) {
    const int i = index_of[asked[t].pair.controller().SerializeAsString()];
    expected[i] = std::max(expected[i], results[t].evaluation.distance_cm());
  }
  auto read = c->ResultsOf(v1::POPULATION_CONTROLLERS, 0);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_TRUE(read->complete);
  ASSERT_EQ(read->individuals.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(read->individuals[i].evaluated);
    EXPECT_FALSE(read->individuals[i].failed);
    EXPECT_EQ(read->individuals[i].fitness, expected[i]) << i;
  }
  // The history has both populations' rows, the controllers' from those credits.
  ASSERT_EQ(c->history().size(), 2u);
  EXPECT_EQ(c->history()[1].population, v1::POPULATION_CONTROLLERS);
  EXPECT_EQ(c->history()[1].best, *std::max_element(expected.begin(), expected.end()));
  // Generation 1 awaits its genomes; generation 0 can be read back still.
  ASSERT_EQ(c->AwaitedProposals().size(), 1u);
  EXPECT_EQ(c->AwaitedProposals()[0].generation, 1);
  EXPECT_TRUE(c->AskPairs(100).empty());
}

TEST(CoevolutionWithExternalControllers, TheSameProposalsGiveTheSameRunWhateverTheirPiecesAndTheOrderOfTells) {
  auto a = testing::MakeCoevolution(WithExternalControllers(4));
  auto b = testing::MakeCoevolution(WithExternalControllers(4));
  const auto read_a = DriveExternal(*a, /*pieces=*/1, /*shuffle_seed=*/0, /*batch=*/0);
  const auto read_b = DriveExternal(*b, /*pieces=*/3, /*shuffle_seed=*/17, /*batch=*/3);
  EXPECT_EQ(a->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  EXPECT_EQ(b->stop_reason(), v1::STOP_REASON_GENERATION_BUDGET);
  ASSERT_EQ(read_a.size(), 4u);
  ASSERT_EQ(read_b.size(), 4u);
  for (std::size_t g = 0; g < read_a.size(); ++g) {
    for (int i = 0; i < 4; ++i) EXPECT_EQ(read_a[g].individuals[i].fitness, read_b[g].individuals[i].fitness);
  }
  ASSERT_EQ(a->history().size(), b->history().size());
  for (std::size_t r = 0; r < a->history().size(); ++r) {
    EXPECT_EQ(ToProto(a->history()[r]).SerializeAsString(), ToProto(b->history()[r]).SerializeAsString()) << r;
  }
  EXPECT_EQ(a->SaveState().SerializeAsString(), b->SaveState().SerializeAsString());
  // Once completed: no generation awaits genomes, and the last one is read back.
  EXPECT_TRUE(a->AwaitedProposals().empty());
  EXPECT_TRUE(a->ResultsOf(v1::POPULATION_CONTROLLERS, 3)->complete);
  EXPECT_THAT(Message(a->ResultsOf(v1::POPULATION_CONTROLLERS, 4).status()),
              HasSubstr("generation: 4 will not begin: the run ended at generation 3 (generation_budget)"));
  EXPECT_THAT(Message(a->ResultsOf(v1::POPULATION_CONTROLLERS, 1).status()),
              HasSubstr("generation: 1 is over and its results are no longer kept"));
}

TEST(CoevolutionWithExternalControllers, AStateSavedMidGenerationRestoresTheProposalsAndGoesOnTheSame) {
  auto a = testing::MakeCoevolution(WithExternalControllers(3));
  ASSERT_TRUE(a->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, ClientGeneration(0, 4)).ok());
  std::vector<PairCandidate> asked = a->AskPairs(100);
  ASSERT_EQ(asked.size(), 8u);
  std::vector<PairResult> results = testing::EvaluatePairs(asked);
  ASSERT_TRUE(a->TellPairs(absl::MakeConstSpan(results.data(), 3)).ok());
  auto b = testing::MakeCoevolution(WithExternalControllers(3));
  ASSERT_TRUE(b->RestoreState(a->SaveState()).ok());
  EXPECT_EQ(b->SaveState().SerializeAsString(), a->SaveState().SerializeAsString());
  EXPECT_EQ(b->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, ClientGeneration(0, 4))->duplicates, 4);
  ASSERT_TRUE(a->TellPairs(absl::MakeConstSpan(results.data() + 3, 5)).ok());
  ASSERT_TRUE(b->TellPairs(absl::MakeConstSpan(results.data() + 3, 5)).ok());
  // Generation 1, proposed in part before a save, in full after.
  for (Coevolution* c : {a.get(), b.get()}) {
    ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 1, 0, {ClientGenome(1, 0)}).ok());
  }
  auto d = testing::MakeCoevolution(WithExternalControllers(3));
  ASSERT_TRUE(d->RestoreState(b->SaveState()).ok());
  ASSERT_EQ(d->AwaitedProposals().size(), 1u);
  EXPECT_EQ(d->AwaitedProposals()[0].missing, 3);
  const auto read_a = DriveExternal(*a, 1, 0, 0);
  const auto read_d = DriveExternal(*d, 2, 5, 1);
  ASSERT_EQ(read_a.size(), read_d.size());
  EXPECT_EQ(a->SaveState().SerializeAsString(), d->SaveState().SerializeAsString());
}

TEST(CoevolutionWithExternalControllers, ABestCollaboratorLetsTheOtherPopulationGoOnBeforeTheGenomesArrive) {
  CoevolutionOptions o = WithExternalControllers(3);
  o.collaborators = CollaboratorPolicy::kBest;
  auto c = testing::MakeCoevolution(o);
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, ClientGeneration(0, 4)).ok());
  ASSERT_TRUE(c->TellPairs(testing::EvaluatePairs(c->AskPairs(100))).ok());
  ASSERT_EQ(c->generation(), 1);
  // Generation 1: the configurations' pairs take the controllers' best of generation 0, so they
  // need no new genome; the controllers' own pairs wait for theirs.
  const std::vector<PairCandidate> early = c->AskPairs(100);
  ASSERT_EQ(early.size(), 4u);
  for (const PairCandidate& p : early) EXPECT_EQ(p.population, v1::POPULATION_CONFIGURATION);
  ASSERT_TRUE(c->TellPairs(testing::EvaluatePairs(early)).ok());
  EXPECT_EQ(c->generation(), 1);
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 1, 0, ClientGeneration(1, 4)).ok());
  const std::vector<PairCandidate> rest = c->AskPairs(100);
  ASSERT_EQ(rest.size(), 4u);
  for (const PairCandidate& p : rest) EXPECT_EQ(p.population, v1::POPULATION_CONTROLLERS);
}

TEST(CoevolutionWithExternalControllers, BothPopulationsMayBeExternal) {
  CoevolutionOptions o = WithExternalControllers(2);
  o.configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_EXTERNAL;
  o.external_configurations.population_size = 2;
  o.external_configurations.module_count = kModules;
  auto c = testing::MakeCoevolution(o);
  ASSERT_EQ(c->AwaitedProposals().size(), 2u);
  EXPECT_EQ(c->AwaitedProposals()[0].population, v1::POPULATION_CONFIGURATION);
  EXPECT_EQ(c->AwaitedProposals()[0].genome_length, 0);
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONFIGURATION, 0, 0, {Motions({0}), Motions({1, 2})}).ok());
  EXPECT_TRUE(c->AskPairs(100).empty());  // the configurations' random collaborators are controllers
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, ClientGeneration(0, 4)).ok());
  const std::vector<PairCandidate> asked = c->AskPairs(100);
  ASSERT_EQ(asked.size(), 6u);
  for (const PairCandidate& p : asked) {
    const std::string motions = p.pair.motions().SerializeAsString();
    EXPECT_TRUE(motions == Motions({0}).motions().SerializeAsString() ||
                motions == Motions({1, 2}).motions().SerializeAsString());
  }
  ASSERT_TRUE(c->TellPairs(testing::EvaluatePairs(asked)).ok());
  EXPECT_TRUE(c->ResultsOf(v1::POPULATION_CONFIGURATION, 0)->complete);
  EXPECT_TRUE(c->ResultsOf(v1::POPULATION_CONTROLLERS, 0)->complete);
  EXPECT_EQ(c->AwaitedProposals().size(), 2u);
}

TEST(CoevolutionWithExternalControllers, APopulationThatIsNotExternalTakesNoGenomes) {
  auto c = testing::MakeCoevolution(WithExternalControllers());
  EXPECT_FALSE(c->external(v1::POPULATION_CONFIGURATION));
  EXPECT_TRUE(c->external(v1::POPULATION_CONTROLLERS));
  auto refused = c->ProposeGenomes(v1::POPULATION_CONFIGURATION, 0, 0, {Motions({0})});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Message(refused.status()), "population: POPULATION_CONFIGURATION is not external in this experiment");
  EXPECT_EQ(Message(c->ResultsOf(v1::POPULATION_CONFIGURATION, 0).status()),
            "population: POPULATION_CONFIGURATION is not external in this experiment");
  EXPECT_THAT(Message(c->ResultsOf(v1::POPULATION_CONTROLLERS, 2).status()),
              HasSubstr("generation: 2 has not begun; the run is at generation 0"));
}

TEST(CoevolutionWithExternalControllers, RunInProcessRefusesToWaitForAClient) {
  auto c = testing::MakeCoevolution(WithExternalControllers());
  testing::FakeEvaluator evaluator;
  const absl::Status run = c->Run(evaluator);
  EXPECT_EQ(run.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(Message(run), HasSubstr("awaits the genomes of the external population controllers"));
}

TEST(CoevolutionWithExternalControllers, AnEvaluationBudgetThatCutsAGenerationLeavesItsCreditsSoFar) {
  CoevolutionOptions o = WithExternalControllers(3);
  o.budget.max_evaluations = 3;
  auto c = testing::MakeCoevolution(o);
  ASSERT_TRUE(c->ProposeGenomes(v1::POPULATION_CONTROLLERS, 0, 0, ClientGeneration(0, 4)).ok());
  const std::vector<PairCandidate> asked = c->AskPairs(100);
  ASSERT_EQ(asked.size(), 3u);  // controllers 0..2's own pairs
  ASSERT_TRUE(c->TellPairs(testing::EvaluatePairs(asked)).ok());
  EXPECT_EQ(c->stop_reason(), v1::STOP_REASON_EVALUATION_BUDGET);
  auto read = c->ResultsOf(v1::POPULATION_CONTROLLERS, 0);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_FALSE(read->complete);
  EXPECT_TRUE(read->individuals[0].evaluated);
  EXPECT_FALSE(read->individuals[3].evaluated);
  EXPECT_TRUE(c->AwaitedProposals().empty());
}

TEST(CoevolutionWithExternalControllers, ExternalConfigurationsNeedTheCoevolutionMode) {
  CoevolutionOptions o = WithExternalControllers();
  o.mode = CoevolutionMode::kControllers;
  o.configuration_optimizer = v1::CONFIGURATION_OPTIMIZER_EXTERNAL;
  EXPECT_THAT(Message(Coevolution::Create(o).status()), HasSubstr("configuration_optimizer: CONFIGURATION_OPTIMIZER_EXTERNAL needs MODE_COEVOLUTION"));
}

}  // namespace
}  // namespace coevo::opt
