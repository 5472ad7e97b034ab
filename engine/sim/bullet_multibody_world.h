// ENGINE_BULLET_MULTIBODY: the robot as one Bullet btMultiBody (Featherstone's reduced
// coordinates, joints that cannot drift apart): half A of module 0 the floating base, every other
// half a link of the breadth-first spanning tree of sim/joint_tree.h with a revolute joint at the
// hinge world's anchor and axis, a btMultiBodyJointMotor per joint (the same velocity servo, its
// impulse capped by the torque limit) and a joint limit constraint; a joint that closes a loop is
// two point-to-point constraints on its axis, unactuated. Halves collide as the hinge world's
// shrunk hulls, under its collision rule. It takes the Bullet hinge world's knobs (solver
// iterations, restitution, collision margin, damping); the joint ERP is unused (no joint error).
#pragma once

#include <memory>

#include "coevo/v1/sim.pb.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

class BulletMultibodyWorld : public World {
 public:
  // `params` must be resolved and valid; `pose` is ComputePose(robot).
  static std::unique_ptr<BulletMultibodyWorld> Build(const model::Robot& robot, const model::Pose& pose,
                                                     const v1::SimulationParams& params);
  ~BulletMultibodyWorld() override;

  void Step() override;
  Eigen::Vector3d CentreOfMass() const override;
  double TakePeakContactImpulse() override;
  std::string CheckHealth() const override;
  void AppendBodyPoses(v1::TrajectoryFrame* frame) const override;
  double MeasuredInternalAngleDeg(int module) const override;
  double MeasuredConnectionAngleDeg(int connection) const override;

 private:
  struct Impl;
  BulletMultibodyWorld(const model::Robot& robot, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The engine table's row of ENGINE_BULLET_MULTIBODY ("bullet_multibody").
EngineInfo BulletMultibodyEngine();
// How its world is built (sim::BuildWorld), in the library that links its physics.
WorldBuilder BulletMultibodyWorldBuilder();

}  // namespace coevo::sim
