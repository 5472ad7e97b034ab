// The engines model the same robot: one module's joint step response, free and under load, is the
// same curve in the Bullet hinge world and in MuJoCo within a stated tolerance, so that a
// difference between their distances is a difference of contact models, not of servos or geometry.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "model/builtin_robots.h"
#include "model/robot.h"
#include "sim/engines.h"
#include "sim/worlds.h"
#include "sim/params.h"
#include "sim/world.h"

namespace coevo::sim {
namespace {

// The servo's curves may differ by this much at any sample (degrees): MuJoCo's velocity servo
// reaches its commanded velocity within a few milliseconds (armature / gain), Bullet's at once.
constexpr double kCurveToleranceDeg = 1.5;

struct Response {
  std::vector<double> angle_deg;  // every 10 ms
  std::string health;
};

// Module `module` of worm5 driven from its pose to `target_deg` for `seconds`.
Response StepResponse(v1::Engine engine, double gravity, int module, double target_deg, double seconds) {
  auto robot = model::BuiltinRobot("worm5");
  auto pose = model::ComputePose(*robot);
  v1::SimulationParams p;
  p.set_engine(engine);
  p.set_gravity_cm_s2(gravity);
  p.set_timestep_s(1.0 / 960);
  p = ResolveParams(p);
  EXPECT_TRUE(ValidateParams(p).ok());
  auto world = BuildWorld(*robot, *pose, p);
  EXPECT_TRUE(world.ok()) << world.status();
  Response r;
  (*world)->SetTarget(module, 0, target_deg);
  const int steps = static_cast<int>(std::lround(seconds / p.timestep_s()));
  for (int i = 1; i <= steps; ++i) {
    (*world)->Step();
    if (i % 10 == 0) r.angle_deg.push_back((*world)->MeasuredInternalAngleDeg(module));
  }
  r.health = (*world)->CheckHealth();
  return r;
}

void ExpectSameCurve(const Response& bullet, const Response& mujoco) {
  ASSERT_EQ(bullet.angle_deg.size(), mujoco.angle_deg.size());
  EXPECT_EQ(bullet.health, "");
  EXPECT_EQ(mujoco.health, "");
  double worst = 0;
  for (size_t i = 0; i < bullet.angle_deg.size(); ++i) {
    worst = std::max(worst, std::abs(bullet.angle_deg[i] - mujoco.angle_deg[i]));
  }
  EXPECT_LT(worst, kCurveToleranceDeg);
}

TEST(EngineEquivalence, AFreeJointsStepResponseIsTheSameInBulletAndMujoco) {
  // 60 degrees at 120 deg/s, then the proportional approach: 1.5 s covers both.
  const Response bullet = StepResponse(v1::ENGINE_BULLET_HINGE, 0, 2, 60, 1.5);
  const Response mujoco = StepResponse(v1::ENGINE_MUJOCO, 0, 2, 60, 1.5);
  ExpectSameCurve(bullet, mujoco);
  EXPECT_NEAR(bullet.angle_deg.back(), 60, 1.0);
  // The speed limit shows in both: after 0.25 s the joint has turned about 30 degrees.
  EXPECT_NEAR(mujoco.angle_deg[24], 30, 3);
}

TEST(EngineEquivalence, AJointLiftingItsNeighboursOnTheGroundRespondsAlikeInBulletAndMujoco) {
  // Module 0's internal joint turns the whole worm's end about the module on the ground.
  const Response bullet = StepResponse(v1::ENGINE_BULLET_HINGE, 981, 0, 45, 1.5);
  const Response mujoco = StepResponse(v1::ENGINE_MUJOCO, 981, 0, 45, 1.5);
  EXPECT_NEAR(bullet.angle_deg.back(), mujoco.angle_deg.back(), kCurveToleranceDeg);
  EXPECT_NEAR(mujoco.angle_deg.back(), 45, 2.0);
}

TEST(EngineEquivalence, AJointsStepResponseIsTheSameInBothBulletWorlds) {
  ExpectSameCurve(StepResponse(v1::ENGINE_BULLET_HINGE, 0, 2, 60, 1.5),
                  StepResponse(v1::ENGINE_BULLET_MULTIBODY, 0, 2, 60, 1.5));
  const Response hinge = StepResponse(v1::ENGINE_BULLET_HINGE, 981, 0, 45, 1.5);
  const Response multibody = StepResponse(v1::ENGINE_BULLET_MULTIBODY, 981, 0, 45, 1.5);
  EXPECT_NEAR(hinge.angle_deg.back(), multibody.angle_deg.back(), kCurveToleranceDeg);
}

}  // namespace
}  // namespace coevo::sim
