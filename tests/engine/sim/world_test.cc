// Every engine's world agrees with the model: servos drive joints to their targets, and the bodies
// end up where the model's kinematics puts the halves. Each test runs once per engine of the table.
#include "sim/world.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "model/builtin_robots.h"
#include "model/robot.h"
#include "sim/engines.h"
#include "sim/worlds.h"
#include "sim/params.h"

namespace coevo::sim {
namespace {

constexpr double kAngleToleranceDeg = 2.0;
constexpr double kPositionToleranceCm = 0.1;

class EveryEngine : public ::testing::TestWithParam<v1::Engine> {
 protected:
  v1::SimulationParams Resolved(v1::SimulationParams p) const {
    p.set_engine(GetParam());
    return ResolveParams(p);
  }
  v1::SimulationParams Weightless() const {
    v1::SimulationParams p;
    p.set_gravity_cm_s2(0);  // no ground contact forces: only the servos act
    return Resolved(p);
  }
  // The physics steps of `seconds` at the engine's default timestep (or that of `params`).
  int Steps(double seconds) const { return Steps(seconds, Weightless()); }
  static int Steps(double seconds, const v1::SimulationParams& params) {
    return static_cast<int>(std::lround(seconds / params.timestep_s()));
  }
  std::unique_ptr<World> Build(const model::Robot& robot, const model::Pose& pose,
                               const v1::SimulationParams& params) const {
    EXPECT_TRUE(ValidateParams(params).ok()) << ValidateParams(params);
    auto world = BuildWorld(robot, pose, params);
    EXPECT_TRUE(world.ok()) << world.status();
    return world.ok() ? *std::move(world) : nullptr;
  }
};

std::string EngineName(const ::testing::TestParamInfo<v1::Engine>& info) { return FindEngine(info.param)->name; }

std::vector<v1::Engine> AllEngines() {
  std::vector<v1::Engine> engines;
  for (const EngineInfo& e : Engines()) engines.push_back(e.engine);
  return engines;
}

// The pose of body `j` relative to body `i`, from the world's reported half frames.
Eigen::Isometry3d RelativeBodyPose(const v1::TrajectoryFrame& frame, int i, int j) {
  auto to_iso = [&](int k) {
    const auto& b = frame.bodies(k);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond(b.rotation(3), b.rotation(0), b.rotation(1), b.rotation(2))
                     .normalized().toRotationMatrix();
    t.translation() = Eigen::Vector3d(b.position_cm(0), b.position_cm(1), b.position_cm(2));
    return t;
  };
  return to_iso(i).inverse() * to_iso(j);
}

void ExpectSameRelativePose(const Eigen::Isometry3d& sim, const Eigen::Isometry3d& model) {
  EXPECT_LT((sim.translation() - model.translation()).norm(), kPositionToleranceCm);
  const double angle = Eigen::AngleAxisd(sim.linear().transpose() * model.linear()).angle();
  EXPECT_LT(model::RadToDeg(angle), kAngleToleranceDeg);
}

TEST_P(EveryEngine, BuildsABodyPerHalfModule) {
  auto robot = model::BuiltinRobot("spider17");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok()) << pose.status();
  auto world = Build(*robot, *pose, Weightless());
  EXPECT_EQ(world->body_count(), 34);
  EXPECT_EQ(world->CheckHealth(), "");
}

TEST_P(EveryEngine, ServoDrivesTheInternalJointToItsTargetInTheModelsDirection) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  auto world = Build(*robot, *pose, Weightless());
  world->SetTarget(2, 0, 60.0);
  for (int i = 0; i < Steps(1.0); ++i) world->Step();
  EXPECT_NEAR(world->MeasuredInternalAngleDeg(2), 60.0, kAngleToleranceDeg);

  model::Robot moved = *robot;
  moved.joints[2][0] = 60.0;
  auto expected = model::ComputePose(moved);
  ASSERT_TRUE(expected.ok());
  v1::TrajectoryFrame frame;
  world->AppendBodyPoses(&frame);
  ExpectSameRelativePose(RelativeBodyPose(frame, 4, 5),
                         expected->half(2, model::Half::kA).inverse() * expected->half(2, model::Half::kB));
}

TEST_P(EveryEngine, FaceConnectorTurnsTheNeighbourAsTheModelSays) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  auto world = Build(*robot, *pose, Weightless());
  world->SetTarget(1, 1, 45.0);  // face +X of module 1 carries module 2
  for (int i = 0; i < Steps(1.0); ++i) world->Step();

  model::Robot moved = *robot;
  moved.joints[1][1] = 45.0;
  auto expected = model::ComputePose(moved);
  ASSERT_TRUE(expected.ok());
  v1::TrajectoryFrame frame;
  world->AppendBodyPoses(&frame);
  // Module 1 half A (body 2) to module 2 half B (body 5).
  ExpectSameRelativePose(RelativeBodyPose(frame, 2, 5),
                         expected->half(1, model::Half::kA).inverse() * expected->half(2, model::Half::kB));
  EXPECT_EQ(world->CheckHealth(), "");
}

TEST_P(EveryEngine, ServoSpeedIsLimited) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  auto params = Weightless();
  params.set_servo_max_speed_deg_s(60);
  auto world = Build(*robot, *pose, params);
  world->SetTarget(0, 0, 100.0);
  const int one_second = static_cast<int>(std::lround(1.0 / params.timestep_s()));
  for (int i = 0; i < one_second; ++i) world->Step();  // one second at 60 deg/s
  EXPECT_LT(world->MeasuredInternalAngleDeg(0), 60.0 + kAngleToleranceDeg);
  EXPECT_GT(world->MeasuredInternalAngleDeg(0), 20.0);
}


// The connection on robot.connections[0]: its connectors' targets, and the world after `steps`.
struct ConnectionDrive {
  const model::Connection& c;
  World& world;
  void Set(double a_deg, double b_deg) {
    world.SetTarget(c.module_a, c.face_a, a_deg);
    world.SetTarget(c.module_b, c.face_b, b_deg);
  }
};

TEST_P(EveryEngine, AConnectionTurnsTheLongWayToASumBeyond180Degrees) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  auto world = Build(*robot, *pose, Weightless());
  ConnectionDrive drive{robot->connections[0], *world};
  drive.Set(120, 80);  // 200 degrees: not the same as -160
  for (int i = 0; i < Steps(2.5); ++i) world->Step();
  EXPECT_NEAR(world->MeasuredConnectionAngleDeg(0), 200.0, kAngleToleranceDeg);
  EXPECT_EQ(world->CheckHealth(), "");
}

// The policy that turned worm5's first connection like a wheel (1544 degrees in 10 s) when the
// connection angle wrapped: 0/0 -> 120/0 -> 120/120 -> 0/0, over and over, with gravity, ground
// contact and servos far stronger than the default, so that only the limits can hold it.
TEST_P(EveryEngine, NoPolicyTurnsAConnectionBeyondTheSumOfItsConnectorsLimits) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  v1::SimulationParams params;
  params.set_servo_max_torque_ncm(100);
  params.set_servo_max_speed_deg_s(600);
  params = Resolved(params);
  auto world = Build(*robot, *pose, params);
  for (int connection = 0; connection < static_cast<int>(robot->connections.size()); ++connection) {
    ConnectionDrive drive{robot->connections[connection], *world};
    const double cycle[][2] = {{0, 0}, {120, 0}, {120, 120}, {0, 0}, {-120, 0}, {-120, -120}};
    double lowest = 0, highest = 0;
    for (int round = 0; round < 4; ++round) {
      for (const auto& targets : cycle) {
        drive.Set(targets[0], targets[1]);
        for (int i = 0; i < Steps(0.25, params); ++i) {
          world->Step();
          const double angle = world->MeasuredConnectionAngleDeg(connection);
          lowest = std::min(lowest, angle);
          highest = std::max(highest, angle);
        }
      }
    }
    EXPECT_LE(highest, 2 * model::kJointLimitDeg + kAngleToleranceDeg) << "connection " << connection;
    EXPECT_GE(lowest, -2 * model::kJointLimitDeg - kAngleToleranceDeg) << "connection " << connection;
    EXPECT_GT(highest, 200.0) << "connection " << connection << " should reach towards +240";
    EXPECT_LT(lowest, -200.0) << "connection " << connection << " should reach towards -240";
  }
  EXPECT_EQ(world->CheckHealth(), "");
}

// A servo asked past the hard stop cannot push through it: the connection's limit is the
// engine's, not only the servo's target.
TEST_P(EveryEngine, AConnectionHeldAtItsLimitStaysThereUnderAnExternalLoad) {
  auto robot = model::BuiltinRobot("worm5");
  ASSERT_TRUE(robot.ok());
  auto pose = model::ComputePose(*robot);
  ASSERT_TRUE(pose.ok());
  auto params = Weightless();
  params.set_servo_max_torque_ncm(1000);
  params.set_servo_max_speed_deg_s(2000);
  params.set_servo_gain_per_s(200);
  // MuJoCo's explicit forces diverge at 1/480 s under a servo of 100 times the default torque at
  // 16 times its speed (the Bullet world's velocity constraint does not); at 1/1920 s it holds.
  if (GetParam() == v1::ENGINE_MUJOCO) params.set_timestep_s(1.0 / 1920);
  auto world = Build(*robot, *pose, params);
  ConnectionDrive drive{robot->connections[0], *world};
  const int steps = static_cast<int>(std::lround(2.0 / params.timestep_s()));
  // Both connectors at +120 and a servo that is asked to overshoot: the stop at 240 holds.
  drive.Set(120, 120);
  for (int i = 0; i < steps; ++i) world->Step();
  EXPECT_NEAR(world->MeasuredConnectionAngleDeg(0), 240.0, kAngleToleranceDeg);
  EXPECT_EQ(world->CheckHealth(), "");
}

INSTANTIATE_TEST_SUITE_P(Engines, EveryEngine, ::testing::ValuesIn(AllEngines()), EngineName);

}  // namespace
}  // namespace coevo::sim
