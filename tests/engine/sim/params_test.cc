#include "sim/params.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "google/protobuf/util/message_differencer.h"

namespace coevo::sim {
namespace {

using ::testing::HasSubstr;

TEST(SimulationParams, DefaultsAreTheDocumentedOnesAndValid) {
  const auto p = ResolveParams({});
  EXPECT_EQ(p.engine(), v1::ENGINE_MUJOCO);  // chosen by the engines' study (docs/PHYSICS.md)
  EXPECT_DOUBLE_EQ(p.timestep_s(), 1.0 / 960.0);
  EXPECT_DOUBLE_EQ(p.mujoco().servo_velocity_gain_kg_cm2_s(), 500.0);
  EXPECT_DOUBLE_EQ(p.servo_max_speed_deg_s(), 120.0);  // a Molecube's speed, not a hobby servo's
  EXPECT_DOUBLE_EQ(p.max_contact_impulse(), 0.0);
  EXPECT_DOUBLE_EQ(p.control_period_s(), 0.1);
  EXPECT_EQ(p.control_steps(), 100u);
  EXPECT_TRUE(p.self_collision());
  EXPECT_EQ(SubstepsPerControlStep(p), 96);
  EXPECT_DOUBLE_EQ(p.heading_deg(), 0.0);
  EXPECT_EQ(p.mujoco().cone(), v1::MUJOCO_CONE_PYRAMIDAL);
  const auto status = ValidateParams(p);
  EXPECT_TRUE(status.ok()) << status;
}

TEST(SimulationParams, TheBulletHingeWorldsDefaultsAreTheDocumentedOnes) {
  v1::SimulationParams in;
  in.set_engine(v1::ENGINE_BULLET_HINGE);
  const auto p = ResolveParams(in);
  EXPECT_DOUBLE_EQ(p.timestep_s(), 1.0 / 480.0);
  EXPECT_EQ(p.solver_iterations(), 60u);
  EXPECT_DOUBLE_EQ(p.split_impulse_depth_cm(), 0.0);
  EXPECT_DOUBLE_EQ(p.erp(), 0.8);
  EXPECT_DOUBLE_EQ(p.collision_margin_cm(), 0.05);
  EXPECT_EQ(SubstepsPerControlStep(p), 48);
  EXPECT_FALSE(p.has_mujoco());
  EXPECT_TRUE(ValidateParams(p).ok());
}

TEST(SimulationParams, TheCheckPhysicsHalvesTheTimestepAndTriplesBulletsIterations) {
  v1::SimulationParams in;
  in.set_engine(v1::ENGINE_BULLET_HINGE);
  in.set_friction(0.4);
  const auto p = ResolveParams(in);
  const auto check = CheckParams(p);
  EXPECT_DOUBLE_EQ(check.timestep_s(), p.timestep_s() / 2);
  EXPECT_EQ(check.solver_iterations(), 3 * p.solver_iterations());
  EXPECT_DOUBLE_EQ(check.friction(), 0.4);
  EXPECT_TRUE(ValidateParams(check).ok());
  in.set_solver_iterations(900);
  EXPECT_EQ(CheckParams(ResolveParams(in)).solver_iterations(), 1000u);  // the validated maximum
}

TEST(SimulationParams, AnUnnamedEngineIsTheOneWhoseKnobsAreSetElseMujoco) {
  const auto plain = ResolveParams({});
  EXPECT_EQ(plain.engine(), v1::ENGINE_MUJOCO);
  EXPECT_FALSE(plain.has_solver_iterations());
  // Every spec stored before the engine field set Bullet's knobs: it stays the Bullet hinge world's.
  v1::SimulationParams legacy;
  legacy.set_solver_iterations(60);
  legacy.set_timestep_s(1.0 / 480);
  const auto p = ResolveParams(legacy);
  EXPECT_EQ(p.engine(), v1::ENGINE_BULLET_HINGE);
  EXPECT_TRUE(p.has_erp());
  EXPECT_FALSE(p.has_mujoco());
  EXPECT_TRUE(ValidateParams(p).ok());
}

TEST(SimulationParams, MujocoResolvesItsOwnKnobsAndNoneOfBullets) {
  v1::SimulationParams in;
  in.set_engine(v1::ENGINE_MUJOCO);
  const auto p = ResolveParams(in);
  EXPECT_TRUE(ValidateParams(p).ok()) << ValidateParams(p);
  EXPECT_FALSE(p.has_solver_iterations());
  EXPECT_FALSE(p.has_erp());
  EXPECT_FALSE(p.has_collision_margin_cm());
  EXPECT_EQ(p.mujoco().solver(), v1::MUJOCO_SOLVER_NEWTON);
  EXPECT_DOUBLE_EQ(p.mujoco().contact_time_constant_s(), 0.01);
  EXPECT_EQ(EngineLabel(p), "mujoco newton");
}

TEST(SimulationParams, TheMultibodyWorldTakesTheBulletHingeWorldsKnobs) {
  v1::SimulationParams in;
  in.set_engine(v1::ENGINE_BULLET_MULTIBODY);
  in.set_solver_iterations(40);
  const auto p = ResolveParams(in);
  EXPECT_TRUE(ValidateParams(p).ok()) << ValidateParams(p);
  EXPECT_EQ(p.solver_iterations(), 40u);
  EXPECT_DOUBLE_EQ(p.timestep_s(), 1.0 / 480);
  EXPECT_EQ(CheckParams(p).solver_iterations(), 120u);
  EXPECT_EQ(EngineLabel(p), "bullet_multibody 40it");
  in.mutable_mujoco()->set_armature_kg_cm2(0.1);
  EXPECT_EQ(ValidateParams(ResolveParams(in)).code(), absl::StatusCode::kInvalidArgument);
}

TEST(SimulationParams, MujocosCheckPhysicsHalvesTheTimestepAndKeepsNewtonsTolerance) {
  v1::SimulationParams in;
  in.set_engine(v1::ENGINE_MUJOCO);
  const auto p = ResolveParams(in);
  const auto c = CheckParams(p);
  EXPECT_DOUBLE_EQ(c.timestep_s(), p.timestep_s() / 2);
  EXPECT_EQ(c.mujoco().iterations(), p.mujoco().iterations());
  EXPECT_DOUBLE_EQ(c.mujoco().contact_time_constant_s(), p.mujoco().contact_time_constant_s());
  // An iterative MuJoCo solver takes three times the iterations, as Bullet's does.
  in.mutable_mujoco()->set_solver(v1::MUJOCO_SOLVER_PGS);
  in.mutable_mujoco()->set_iterations(10);
  EXPECT_EQ(CheckParams(ResolveParams(in)).mujoco().iterations(), 30u);
}

TEST(SimulationParams, TheSecondEngineOfAResultIsTheOtherFamilyAtItsConvergingSettingWithTheSameRobotPhysics) {
  v1::SimulationParams in;
  in.set_friction(0.6);
  in.set_distance_from_step(50);
  const auto mujoco = ResolveParams(in);
  const auto bullet = SecondEngineParams(mujoco);
  EXPECT_TRUE(ValidateParams(bullet).ok()) << ValidateParams(bullet);
  EXPECT_EQ(bullet.engine(), v1::ENGINE_BULLET_HINGE);
  EXPECT_DOUBLE_EQ(bullet.timestep_s(), 1.0 / 1920);
  EXPECT_EQ(bullet.solver_iterations(), 150u);
  EXPECT_FALSE(bullet.has_mujoco());
  EXPECT_DOUBLE_EQ(bullet.friction(), 0.6);
  EXPECT_EQ(bullet.distance_from_step(), 50u);
  for (const v1::Engine engine : {v1::ENGINE_BULLET_HINGE, v1::ENGINE_BULLET_MULTIBODY}) {
    v1::SimulationParams b = in;
    b.set_engine(engine);
    const auto back = SecondEngineParams(ResolveParams(b));
    EXPECT_TRUE(ValidateParams(back).ok()) << ValidateParams(back);
    EXPECT_EQ(back.engine(), v1::ENGINE_MUJOCO);
    EXPECT_DOUBLE_EQ(back.timestep_s(), mujoco.timestep_s());
    EXPECT_FALSE(back.has_solver_iterations());
    EXPECT_DOUBLE_EQ(back.friction(), 0.6);
  }
}

TEST(SimulationParams, TheTurnedPhysicsIsTheSamePhysicsWithTheRobotTurned45DegreesAndAValidHeading) {
  v1::SimulationParams in;
  in.set_friction(0.6);
  const auto resolved = ResolveParams(in);
  const auto turned = TurnedParams(resolved);
  EXPECT_DOUBLE_EQ(turned.heading_deg(), 45);
  v1::SimulationParams back = turned;
  back.set_heading_deg(0);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(back, resolved)) << "only the heading changes";
  // A heading near a full turn wraps, so that the turned physics is always a valid one.
  in.set_heading_deg(350);
  const auto wrapped = TurnedParams(ResolveParams(in));
  EXPECT_DOUBLE_EQ(wrapped.heading_deg(), 35);
  EXPECT_TRUE(ValidateParams(wrapped).ok()) << ValidateParams(wrapped);
  in.set_heading_deg(-360);
  EXPECT_DOUBLE_EQ(TurnedParams(ResolveParams(in)).heading_deg(), -315);
}

TEST(SimulationParams, AnOverrideNamingAnotherEngineDropsTheBasesEngineKnobs) {
  v1::SimulationParams bullet;
  bullet.set_engine(v1::ENGINE_BULLET_HINGE);
  const auto base = ResolveParams(bullet);  // Bullet, its knobs filled
  v1::SimulationParams rung;
  rung.set_engine(v1::ENGINE_MUJOCO);
  rung.set_timestep_s(1.0 / 960);
  const auto p = ResolveParams(OverrideParams(base, rung));
  EXPECT_TRUE(ValidateParams(p).ok()) << ValidateParams(p);
  EXPECT_EQ(p.engine(), v1::ENGINE_MUJOCO);
  EXPECT_DOUBLE_EQ(p.timestep_s(), 1.0 / 960);
  EXPECT_DOUBLE_EQ(p.friction(), base.friction());
  // The same engine keeps them.
  v1::SimulationParams finer;
  finer.set_timestep_s(1.0 / 960);
  EXPECT_EQ(OverrideParams(base, finer).solver_iterations(), base.solver_iterations());
  // An override that sets a Bullet knob over a MuJoCo base is a Bullet rung, at Bullet's timestep.
  v1::SimulationParams iterations;
  iterations.set_solver_iterations(30);
  const auto q = ResolveParams(OverrideParams(ResolveParams({}), iterations));
  EXPECT_EQ(q.engine(), v1::ENGINE_BULLET_HINGE);
  EXPECT_DOUBLE_EQ(q.timestep_s(), 1.0 / 480);
  EXPECT_TRUE(ValidateParams(q).ok()) << ValidateParams(q);
}

TEST(SimulationParams, RobustSamplesPerturbWithinTheirSpreadsTheSameWayEveryTime) {
  v1::SimulationParams in;
  in.set_robust_samples(5);
  const auto p = ResolveParams(in);
  EXPECT_EQ(RobustSampleParams(p, 0).SerializeAsString(), p.SerializeAsString());
  for (int k = 1; k < 5; ++k) {
    const auto s = RobustSampleParams(p, k);
    EXPECT_EQ(s.SerializeAsString(), RobustSampleParams(p, k).SerializeAsString());
    EXPECT_NEAR(s.friction(), p.friction(), p.friction() * p.robust_friction_spread());
    EXPECT_NEAR(s.module_mass_kg(), p.module_mass_kg(), p.module_mass_kg() * p.robust_mass_spread());
    EXPECT_NEAR(s.timestep_s(), p.timestep_s(), p.timestep_s() * p.robust_timestep_spread());
    EXPECT_NE(s.friction(), p.friction());
    EXPECT_TRUE(ValidateParams(s).ok());
  }
  in.set_robust_seed(2);
  EXPECT_NE(RobustSampleParams(ResolveParams(in), 1).friction(), RobustSampleParams(p, 1).friction());
}

TEST(SimulationParams, NoControlStepsIsASettleOnlyWhoseDistanceRunsFromTheSettledStart) {
  v1::SimulationParams p;
  p.set_control_steps(0);
  EXPECT_TRUE(ValidateParams(ResolveParams(p)).ok());
  p.set_distance_from_step(1);
  const absl::Status refused = ValidateParams(ResolveParams(p));
  EXPECT_THAT(std::string(refused.message()), HasSubstr("params.distance_from_step: 1 must be less than control_steps"));
}

TEST(SimulationParams, SetFieldsAreKeptWhenResolving) {
  v1::SimulationParams in;
  in.set_friction(0.3);
  in.set_self_collision(false);
  const auto p = ResolveParams(in);
  EXPECT_DOUBLE_EQ(p.friction(), 0.3);
  EXPECT_FALSE(p.self_collision());
}

struct BadCase {
  const char* field;
  void (*set)(v1::SimulationParams&);
};

class RefusedParams : public ::testing::TestWithParam<BadCase> {};

TEST_P(RefusedParams, AreRefusedNamingTheField) {
  v1::SimulationParams in;
  GetParam().set(in);
  const auto status = ValidateParams(ResolveParams(in));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr(std::string("params.") + GetParam().field));
}

INSTANTIATE_TEST_SUITE_P(
    Fields, RefusedParams,
    ::testing::Values(
        BadCase{"timestep_s", [](v1::SimulationParams& p) { p.set_timestep_s(0); }},
        BadCase{"timestep_s", [](v1::SimulationParams& p) { p.set_timestep_s(-0.01); }},
        BadCase{"timestep_s",
                [](v1::SimulationParams& p) { p.set_timestep_s(std::numeric_limits<double>::quiet_NaN()); }},
        BadCase{"control_period_s", [](v1::SimulationParams& p) { p.set_control_period_s(0.001); }},
        BadCase{"erp", [](v1::SimulationParams& p) { p.set_erp(1.5); }},
        BadCase{"module_mass_kg", [](v1::SimulationParams& p) { p.set_module_mass_kg(0); }},
        BadCase{"friction", [](v1::SimulationParams& p) { p.set_friction(-1); }},
        BadCase{"solver_iterations", [](v1::SimulationParams& p) { p.set_solver_iterations(0); }},
        BadCase{"collision_margin_cm", [](v1::SimulationParams& p) { p.set_collision_margin_cm(2); }},
        BadCase{"servo_gain_per_s",
                [](v1::SimulationParams& p) { p.set_servo_gain_per_s(std::numeric_limits<double>::infinity()); }},
        BadCase{"contact_erp", [](v1::SimulationParams& p) { p.set_contact_erp(0); }},
        BadCase{"split_impulse_depth_cm", [](v1::SimulationParams& p) { p.set_split_impulse_depth_cm(-0.1); }},
        BadCase{"max_contact_impulse", [](v1::SimulationParams& p) { p.set_max_contact_impulse(-1); }},
        BadCase{"contact_stiffness", [](v1::SimulationParams& p) { p.set_contact_stiffness(-5); }},
        BadCase{"contact_damping",
                [](v1::SimulationParams& p) { p.set_contact_damping(std::numeric_limits<double>::quiet_NaN()); }},
        BadCase{"robust_samples", [](v1::SimulationParams& p) { p.set_robust_samples(0); }},
        BadCase{"heading_deg: 400 must be in [-360, 360]", [](v1::SimulationParams& p) { p.set_heading_deg(400); }},
        BadCase{"heading_deg: nan is not a finite number",
                [](v1::SimulationParams& p) { p.set_heading_deg(std::numeric_limits<double>::quiet_NaN()); }},
        BadCase{"mujoco.cone: 5 must be PYRAMIDAL or ELLIPTIC",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.mutable_mujoco()->set_cone(static_cast<v1::MujocoCone>(5));
                }},
        BadCase{"distance_from_step", [](v1::SimulationParams& p) { p.set_distance_from_step(100); }},
        BadCase{"robust_samples", [](v1::SimulationParams& p) { p.set_robust_samples(65); }},
        BadCase{"robust_friction_spread", [](v1::SimulationParams& p) { p.set_robust_friction_spread(1.0); }},
        BadCase{"robust_timestep_spread", [](v1::SimulationParams& p) { p.set_robust_timestep_spread(-0.1); }},
        BadCase{"control_steps", [](v1::SimulationParams& p) { p.set_control_steps(4000000000u); }},
        // The physics-step bound names the field that asks for the steps, not always control_steps.
        BadCase{"settle_time_s: 1e+308 s of settling", [](v1::SimulationParams& p) { p.set_settle_time_s(1e308); }},
        BadCase{"settle_time_s", [](v1::SimulationParams& p) { p.set_settle_time_s(20000); }},
        // A knob given to another engine than the one named.
        BadCase{"mujoco: a knob of engine mujoco, not of bullet_hinge",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_BULLET_HINGE);
                  p.mutable_mujoco()->set_armature_kg_cm2(0.1);
                }},
        BadCase{"solver_iterations: a knob of engine bullet_hinge, not of mujoco",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.set_solver_iterations(20);
                }},
        BadCase{"collision_margin_cm: a knob of engine bullet_hinge",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.set_collision_margin_cm(0.1);
                }},
        BadCase{"engine: 7 is not an engine",
                [](v1::SimulationParams& p) { p.set_engine(static_cast<v1::Engine>(7)); }},
        // MuJoCo's own knobs.
        BadCase{"mujoco.contact_time_constant_s: 0.002 must be at least two timesteps",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.mutable_mujoco()->set_contact_time_constant_s(0.002);
                }},
        BadCase{"mujoco.servo_velocity_gain_kg_cm2_s",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.mutable_mujoco()->set_servo_velocity_gain_kg_cm2_s(0);
                }},
        BadCase{"mujoco.armature_kg_cm2",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.mutable_mujoco()->set_armature_kg_cm2(std::numeric_limits<double>::quiet_NaN());
                }},
        BadCase{"mujoco.iterations",
                [](v1::SimulationParams& p) {
                  p.set_engine(v1::ENGINE_MUJOCO);
                  p.mutable_mujoco()->set_iterations(0);
                }},
        BadCase{"control_steps: 100 control steps of 1e+300 s (params.control_period_s)",
                [](v1::SimulationParams& p) { p.set_control_period_s(1e300); }}));

}  // namespace
}  // namespace coevo::sim
