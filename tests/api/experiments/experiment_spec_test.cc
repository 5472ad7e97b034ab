// Experiment specs: every default is the paper's value, and a bad spec is refused naming the field.
#include "api/experiments/experiment_spec.h"

#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io/message_file.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

TEST(ResolveSpec, FillsThePapersValues) {
  const auto s = ResolveSpec({});
  EXPECT_EQ(s.robot(), "worm5");
  EXPECT_EQ(s.mode(), v1::MODE_COEVOLUTION);
  EXPECT_EQ(s.collaborators(), v1::COLLABORATORS_RANDOM);
  EXPECT_EQ(s.credit(), v1::CREDIT_MAX);
  EXPECT_EQ(s.controller_optimizer(), v1::CONTROLLER_OPTIMIZER_GA);
  EXPECT_EQ(s.generations(), 100u);
  EXPECT_EQ(s.hidden_size(), 5u);
  EXPECT_EQ(s.configuration_ga().population_size(), 60u);       // Table I
  EXPECT_DOUBLE_EQ(s.configuration_ga().mutation_rate(), 0.15);  // Table I
  EXPECT_DOUBLE_EQ(s.configuration_ga().elite_fraction(), 0.40); // Table I
  EXPECT_EQ(s.controller_ga().population_size(), 60u);          // Table II
  EXPECT_DOUBLE_EQ(s.controller_ga().mutation_rate(), 0.0);      // 0 = 1 / genome length
  EXPECT_EQ(s.physics().control_steps(), 100u);                 // Table II
  EXPECT_TRUE(s.physics().has_timestep_s());
  EXPECT_EQ(s.seed(), 1u);
}

TEST(ResolveSpec, AnExternalPopulationFollowsItsGasGenerationAndLimitsByDefault) {
  v1::ExperimentSpec in;
  in.mutable_configuration_ga()->set_population_size(8);
  in.mutable_configuration_ga()->set_max_length(12);
  in.mutable_controller_ga()->set_population_size(6);
  in.mutable_controller_ga()->set_weight_bound(1.5);
  const auto s = ResolveSpec(in);
  EXPECT_EQ(s.configuration_optimizer(), v1::CONFIGURATION_OPTIMIZER_GA);
  EXPECT_EQ(s.external_controllers().population_size(), 6u);
  EXPECT_EQ(s.external_controllers().weight_bound(), 1.5);
  EXPECT_EQ(s.external_configurations().population_size(), 8u);
  EXPECT_EQ(s.external_configurations().min_length(), 1u);
  EXPECT_EQ(s.external_configurations().max_length(), 12u);
}

TEST(PrepareExperiment, ReadsExternalPopulationsIntoTheCoevolutionsOptions) {
  v1::ExperimentSpec in;
  in.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  in.mutable_external_controllers()->set_population_size(5);
  in.set_configuration_optimizer(v1::CONFIGURATION_OPTIMIZER_EXTERNAL);
  in.mutable_external_configurations()->set_population_size(7);
  in.mutable_external_configurations()->set_max_length(9);
  auto p = PrepareExperiment(in);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->options.controller_optimizer, v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  EXPECT_EQ(p->options.external_controllers.population_size, 5);
  EXPECT_EQ(p->options.external_controllers.hidden_size, 5);
  EXPECT_EQ(p->options.external_controllers.weight_bound, 2.0);
  EXPECT_EQ(p->options.configuration_optimizer, v1::CONFIGURATION_OPTIMIZER_EXTERNAL);
  EXPECT_EQ(p->options.external_configurations.population_size, 7);
  EXPECT_EQ(p->options.external_configurations.max_length, 9);
  EXPECT_EQ(p->options.external_configurations.module_count, 5);  // worm5
}

TEST(ResolveSpec, KeepsWhatIsSet) {
  v1::ExperimentSpec in;
  in.set_robot("spider17");
  in.set_mode(v1::MODE_CONTROLLERS);
  in.mutable_controller_ga()->set_population_size(12);
  in.mutable_physics()->set_friction(0.5);
  const auto s = ResolveSpec(in);
  EXPECT_EQ(s.robot(), "spider17");
  EXPECT_EQ(s.mode(), v1::MODE_CONTROLLERS);
  EXPECT_EQ(s.controller_ga().population_size(), 12u);
  EXPECT_EQ(s.nlopt().generation_size(), 12u);  // follows the GA's population
  EXPECT_DOUBLE_EQ(s.physics().friction(), 0.5);
}

TEST(ResolveSpec, IsIdempotent) {
  const auto once = ResolveSpec({});
  EXPECT_EQ(ResolveSpec(once).SerializeAsString(), once.SerializeAsString());
}

TEST(PrepareExperiment, TranslatesTheSpecIntoTheCoevolutionsOptions) {
  v1::ExperimentSpec in;
  in.set_robot("linear7");
  in.set_mode(v1::MODE_CONTROLLERS);
  in.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
  in.mutable_nlopt()->set_algorithm("LN_SBPLX");
  in.set_collaborators(v1::COLLABORATORS_BEST_AND_RANDOM);
  in.set_credit(v1::CREDIT_MEAN);
  in.set_seed(42);
  auto p = PrepareExperiment(in);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->robot.module_count(), 7);
  EXPECT_EQ(p->options.mode, opt::CoevolutionMode::kControllers);
  EXPECT_EQ(p->options.controller_optimizer, v1::CONTROLLER_OPTIMIZER_NLOPT);
  EXPECT_EQ(p->options.nlopt.algorithm, "LN_SBPLX");
  EXPECT_EQ(p->options.collaborators, opt::CollaboratorPolicy::kBestAndRandom);
  EXPECT_EQ(p->options.credit, opt::CreditPolicy::kMean);
  EXPECT_EQ(p->options.seed, 42u);
  EXPECT_EQ(p->options.configuration.module_count, 7);
  EXPECT_EQ(p->options.budget.max_generations, 100);
}

TEST(PrepareExperiment, ReadsTheJointModeIntoTheCoevolutionsOptions) {
  v1::ExperimentSpec in;
  in.set_mode(v1::MODE_JOINT);
  in.set_seed(9);
  auto p = PrepareExperiment(in);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->options.mode, opt::CoevolutionMode::kJoint);
  EXPECT_EQ(ModeName(p->spec.mode()), "joint");
  EXPECT_EQ(p->options.configuration_optimizer, v1::CONFIGURATION_OPTIMIZER_GA);
}

TEST(PrepareExperiment, AcceptsAnInlineConfiguration) {
  v1::ExperimentSpec in;
  auto* c = in.mutable_configuration();
  c->set_name("pair");
  c->add_modules()->set_id(0);
  c->add_modules()->set_id(1);
  auto* e = c->add_connections();
  e->set_module_a(0);
  e->set_face_a(1);
  e->set_module_b(1);
  e->set_face_b(4);
  auto p = PrepareExperiment(in);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->robot.module_count(), 2);
  EXPECT_TRUE(p->spec.robot().empty());
}

struct Refusal {
  const char* what;
  void (*edit)(v1::ExperimentSpec&);
  absl::StatusCode code;
  const char* message;
};

class RefusedSpec : public ::testing::TestWithParam<Refusal> {};

TEST_P(RefusedSpec, IsRefusedNamingTheField) {
  v1::ExperimentSpec spec;
  GetParam().edit(spec);
  auto p = PrepareExperiment(spec);
  EXPECT_EQ(p.status().code(), GetParam().code) << p.status();
  EXPECT_THAT(std::string(p.status().message()), HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    Specs, RefusedSpec,
    ::testing::Values(
        Refusal{"joint mode with populations of two sizes", [](v1::ExperimentSpec& s) {
                  s.set_mode(v1::MODE_JOINT);
                  s.mutable_controller_ga()->set_population_size(30);
                }, absl::StatusCode::kInvalidArgument, "controller_ga.population_size: the joint GA pairs individual i"},
        Refusal{"joint mode with NLopt controllers", [](v1::ExperimentSpec& s) {
                  s.set_mode(v1::MODE_JOINT);
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
                }, absl::StatusCode::kInvalidArgument, "controller_optimizer: CONTROLLER_OPTIMIZER_NLOPT is not for MODE_JOINT"},
        Refusal{"unknown robot", [](v1::ExperimentSpec& s) { s.set_robot("worm6"); },
                absl::StatusCode::kInvalidArgument, "spec.robot: unknown built-in robot 'worm6'"},
        Refusal{"robot and configuration", [](v1::ExperimentSpec& s) {
                  s.set_robot("worm5");
                  s.mutable_configuration()->add_modules();
                }, absl::StatusCode::kInvalidArgument, "spec.robot: give a built-in robot or a configuration"},
        Refusal{"bad inline configuration", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration()->add_modules()->set_id(3);
                }, absl::StatusCode::kInvalidArgument, "spec.configuration.modules[0].id"},
        Refusal{"negative timestep", [](v1::ExperimentSpec& s) { s.mutable_physics()->set_timestep_s(-1); },
                absl::StatusCode::kInvalidArgument, "spec.physics: params.timestep_s"},
        Refusal{"mutation rate above 1", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration_ga()->set_mutation_rate(1.5);
                }, absl::StatusCode::kInvalidArgument, "spec.configuration_ga.mutation_rate"},
        Refusal{"population over the limit", [](v1::ExperimentSpec& s) {
                  s.mutable_controller_ga()->set_population_size(20000);
                }, absl::StatusCode::kResourceExhausted, "spec.controller_ga.population_size: 20000"},
        Refusal{"external population over the limit", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
                  s.mutable_external_controllers()->set_population_size(20000);
                }, absl::StatusCode::kResourceExhausted, "spec.external_controllers.population_size: 20000"},
        Refusal{"external configurations over the limit", [](v1::ExperimentSpec& s) {
                  s.mutable_external_configurations()->set_population_size(20000);
                }, absl::StatusCode::kResourceExhausted, "spec.external_configurations.population_size: 20000"},
        Refusal{"external motion sequences too long", [](v1::ExperimentSpec& s) {
                  s.mutable_external_configurations()->set_max_length(1000);
                }, absl::StatusCode::kResourceExhausted, "spec.external_configurations.max_length: 1000"},
        Refusal{"unknown configuration optimizer", [](v1::ExperimentSpec& s) {
                  s.set_configuration_optimizer(static_cast<v1::ConfigurationOptimizer>(9));
                }, absl::StatusCode::kInvalidArgument, "spec.configuration_optimizer: unknown value 9"},
        // A section the spec's optimizer does not read is stored with it: a NaN there is refused too.
        Refusal{"a NaN in the section of an optimizer the spec does not use", [](v1::ExperimentSpec& s) {
                  s.mutable_random_search()->set_weight_bound(std::numeric_limits<double>::quiet_NaN());
                }, absl::StatusCode::kInvalidArgument, "spec.random_search.weight_bound: nan is not a finite number"},
        Refusal{"an infinite mutation rate", [](v1::ExperimentSpec& s) {
                  s.mutable_controller_ga()->set_mutation_rate(std::numeric_limits<double>::infinity());
                }, absl::StatusCode::kInvalidArgument, "spec.controller_ga.mutation_rate: inf is not a finite number"},
        Refusal{"external weight bound not positive", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
                  s.mutable_external_controllers()->set_weight_bound(0);
                }, absl::StatusCode::kInvalidArgument, "spec.external_controllers.weight_bound: must be in (0, 1e6]"},
        Refusal{"external configurations in controllers mode", [](v1::ExperimentSpec& s) {
                  s.set_mode(v1::MODE_CONTROLLERS);
                  s.set_configuration_optimizer(v1::CONFIGURATION_OPTIMIZER_EXTERNAL);
                }, absl::StatusCode::kInvalidArgument, "spec.configuration_optimizer: CONFIGURATION_OPTIMIZER_EXTERNAL needs MODE_COEVOLUTION"},
        Refusal{"random configurations in controllers mode", [](v1::ExperimentSpec& s) {
                  s.set_mode(v1::MODE_CONTROLLERS);
                  s.set_configuration_optimizer(v1::CONFIGURATION_OPTIMIZER_RANDOM);
                }, absl::StatusCode::kInvalidArgument, "spec.configuration_optimizer: CONFIGURATION_OPTIMIZER_RANDOM needs MODE_COEVOLUTION"},
        Refusal{"generations over the limit", [](v1::ExperimentSpec& s) { s.set_generations(1000000); },
                absl::StatusCode::kResourceExhausted, "spec.generations"},
        Refusal{"control steps over the limit", [](v1::ExperimentSpec& s) {
                  s.mutable_physics()->set_control_steps(200000);
                  s.mutable_physics()->set_control_period_s(0.005);
                }, absl::StatusCode::kResourceExhausted, "spec.physics.control_steps"},
        Refusal{"no budget at all", [](v1::ExperimentSpec& s) { s.set_generations(0); },
                absl::StatusCode::kInvalidArgument, "spec.generations: 0 with no evaluation budget"},
        Refusal{"check physics over the step limit", [](v1::ExperimentSpec& s) {
                  // Within the step limit at the default timestep (1/960 s), twice it at the check's.
                  s.mutable_physics()->set_robust_samples(16);
                  s.mutable_physics()->set_control_steps(2000);
                }, absl::StatusCode::kInvalidArgument,
                "spec.physics: at the check physics (half the timestep, 3x the iterations): params.control_steps"},
        Refusal{"unknown mode", [](v1::ExperimentSpec& s) { s.set_mode(static_cast<v1::ExperimentMode>(99)); },
                absl::StatusCode::kInvalidArgument, "spec.mode: unknown value 99"},
        Refusal{"unknown collaborators", [](v1::ExperimentSpec& s) {
                  s.set_collaborators(static_cast<v1::Collaborators>(99));
                }, absl::StatusCode::kInvalidArgument, "spec.collaborators: unknown value 99"},
        Refusal{"unknown credit", [](v1::ExperimentSpec& s) { s.set_credit(static_cast<v1::Credit>(99)); },
                absl::StatusCode::kInvalidArgument, "spec.credit: unknown value 99"},
        Refusal{"unknown sampling centre", [](v1::ExperimentSpec& s) {
                  s.mutable_controller_ga()->set_centre(static_cast<v1::ControllerGaSpec::Centre>(7));
                }, absl::StatusCode::kInvalidArgument, "spec.controller_ga.centre: unknown value 7"},
        Refusal{"unknown controller optimizer", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(static_cast<v1::ControllerOptimizer>(99));
                }, absl::StatusCode::kInvalidArgument,
                "spec.controller_optimizer: unknown value 99; expected one of ga (1), nlopt (2)"},
        Refusal{"unknown NLopt algorithm", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
                  s.mutable_nlopt()->set_algorithm("GN_NOPE");
                }, absl::StatusCode::kInvalidArgument, "nlopt.algorithm"},
        Refusal{"hidden size zero", [](v1::ExperimentSpec& s) { s.set_hidden_size(0); },
                absl::StatusCode::kInvalidArgument, "spec.hidden_size"},
        // Bounded work: every size-like field, relative limits included (issue 14).
        Refusal{"tournament larger than its population", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration_ga()->set_population_size(60);
                  s.mutable_configuration_ga()->set_tournament_size(61);
                }, absl::StatusCode::kInvalidArgument,
                "spec.configuration_ga.tournament_size: 61 must be at most population_size (60)"},
        Refusal{"tournament of two billion", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration_ga()->set_tournament_size(2000000000);
                }, absl::StatusCode::kResourceExhausted,
                "spec.configuration_ga.tournament_size: 2000000000 is more than the limit of 10000"},
        Refusal{"NLopt population of 1e8", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
                  s.mutable_nlopt()->set_nlopt_population(100000000);
                }, absl::StatusCode::kResourceExhausted,
                "spec.nlopt.nlopt_population: 100000000 is more than the limit of 10000"},
        Refusal{"NLopt population beyond int", [](v1::ExperimentSpec& s) {
                  s.mutable_nlopt()->set_nlopt_population(3000000000u);
                }, absl::StatusCode::kResourceExhausted,
                "spec.nlopt.nlopt_population: 3000000000 is more than the limit of 10000"},
        Refusal{"NLopt instances over the limit", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
                  s.mutable_nlopt()->set_instances(200);
                  s.mutable_nlopt()->set_generation_size(400);
                }, absl::StatusCode::kResourceExhausted, "spec.nlopt.instances: 200 is more than the limit of 64"},
        Refusal{"NLopt generation over the limit", [](v1::ExperimentSpec& s) {
                  s.mutable_nlopt()->set_generation_size(20000);
                }, absl::StatusCode::kResourceExhausted, "spec.nlopt.generation_size: 20000"},
        Refusal{"sequence length beyond int", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration_ga()->set_max_length(4294967295u);
                }, absl::StatusCode::kResourceExhausted,
                "spec.configuration_ga.max_length: 4294967295 is more than the limit of 256"},
        Refusal{"evaluation budget beyond the limit", [](v1::ExperimentSpec& s) {
                  s.set_generations(0);
                  s.set_evaluations(18446744073709551615u);
                }, absl::StatusCode::kResourceExhausted,
                "spec.evaluations: 18446744073709551615 is more than the limit of 1000000000"},
        Refusal{"populations of 10000 with hidden size 256", [](v1::ExperimentSpec& s) {
                  s.mutable_configuration_ga()->set_population_size(10000);
                  s.mutable_controller_ga()->set_population_size(10000);
                  s.set_hidden_size(256);
                }, absl::StatusCode::kResourceExhausted,
                "MiB in memory (20000 pairs per generation of 1538 weights, 2000000 evaluations; from "
                "configuration_ga.population_size 10000, configuration_ga.max_length 32, "
                "controller_ga.population_size 10000, hidden_size 256, generations 100) is more than the limit of "
                "512 MiB"},
        Refusal{"NLopt's own population at hidden size 256 in 64 instances", [](v1::ExperimentSpec& s) {
                  s.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_NLOPT);
                  s.set_hidden_size(256);
                  s.mutable_nlopt()->set_instances(64);
                  s.mutable_nlopt()->set_generation_size(64);
                }, absl::StatusCode::kResourceExhausted, "nlopt.nlopt_population 0 (NLopt's own: 10 or 20 per weight)"},
        // Sizes (issue 14: 10 MB names grew the database and broke ListExperiments).
        Refusal{"name over 256 bytes", [](v1::ExperimentSpec& s) { s.set_name(std::string(257, 'n')); },
                absl::StatusCode::kResourceExhausted, "spec.name: 257 bytes is more than the limit of 256 bytes"},
        Refusal{"robot name over 64 bytes", [](v1::ExperimentSpec& s) { s.set_robot(std::string(65, 'r')); },
                absl::StatusCode::kResourceExhausted, "spec.robot: 65 bytes is more than the limit of 64 bytes"},
        Refusal{"NLopt algorithm name over 64 bytes", [](v1::ExperimentSpec& s) {
                  s.mutable_nlopt()->set_local_algorithm(std::string(1000, 'L'));
                }, absl::StatusCode::kResourceExhausted, "spec.nlopt.local_algorithm: 1000 bytes"},
        Refusal{"a spec over 64 KiB", [](v1::ExperimentSpec& s) {
                  for (int i = 0; i < 20000; ++i) s.mutable_configuration()->add_modules()->set_id(i);
                }, absl::StatusCode::kResourceExhausted, "spec: "},
        Refusal{"settle time of 1e308", [](v1::ExperimentSpec& s) { s.mutable_physics()->set_settle_time_s(1e308); },
                absl::StatusCode::kInvalidArgument, "spec.physics: params.settle_time_s: 1e+308 s of settling"}));

TEST(PrepareExperiment, TheLargestPopulationsOfTheLimitsFitAtThePapersHiddenSize) {
  v1::ExperimentSpec spec;
  spec.mutable_configuration_ga()->set_population_size(10000);
  spec.mutable_controller_ga()->set_population_size(10000);
  spec.set_generations(10);
  auto p = PrepareExperiment(spec);
  EXPECT_TRUE(p.ok()) << p.status();
}

TEST(SpecFiles, JsonAndTextFormatGiveTheSameSpec) {
  v1::ExperimentSpec json, text;
  ASSERT_TRUE(io::ParseMessage(R"({"robot": "quadruped16", "mode": "MODE_CONTROLLERS", "generations": 7,
                                   "controllerGa": {"populationSize": 10}, "physics": {"friction": 0.5}})",
                               io::FileFormat::kJson, "spec.json", &json)
                  .ok());
  ASSERT_TRUE(io::ParseMessage(R"(robot: "quadruped16" mode: MODE_CONTROLLERS generations: 7
                                   controller_ga { population_size: 10 } physics { friction: 0.5 })",
                               io::FileFormat::kText, "spec.txtpb", &text)
                  .ok());
  EXPECT_EQ(ResolveSpec(json).SerializeAsString(), ResolveSpec(text).SerializeAsString());
}

TEST(SpecFiles, AnUnknownFieldIsRefusedNamingTheFile) {
  v1::ExperimentSpec spec;
  const auto s = io::ParseMessage(R"({"robto": "worm5"})", io::FileFormat::kJson, "my.json", &spec);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("my.json"));
}

}  // namespace
}  // namespace coevo::api
