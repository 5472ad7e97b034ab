// ENGINE_BULLET_HINGE: a Bullet world of a rigid body per half-module and a motorized
// btHingeConstraint per joint (the internal joint of every module and one per connection), a ground
// plane, and speed- and torque-limited servos (the motor of each hinge, a velocity constraint
// whose impulse is capped by the torque limit). The only place that includes Bullet.
#pragma once

#include <memory>

#include "coevo/v1/sim.pb.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

class BulletHingeWorld : public World {
 public:
  // `params` must be resolved and valid; `pose` is ComputePose(robot).
  static std::unique_ptr<BulletHingeWorld> Build(const model::Robot& robot, const model::Pose& pose,
                                                 const v1::SimulationParams& params,
                                                 const BuildOptions& options = {});
  ~BulletHingeWorld() override;

  void Step() override;
  Eigen::Vector3d CentreOfMass() const override;
  double TakePeakContactImpulse() override;
  std::string CheckHealth() const override;
  void AppendBodyPoses(v1::TrajectoryFrame* frame) const override;
  double MeasuredInternalAngleDeg(int module) const override;
  double MeasuredConnectionAngleDeg(int connection) const override;

 private:
  struct Impl;
  BulletHingeWorld(const model::Robot& robot, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The engine table's row of ENGINE_BULLET_HINGE ("bullet_hinge").
EngineInfo BulletHingeEngine();
// How its world is built (sim::BuildWorld), in the library that links its physics.
WorldBuilder BulletHingeWorldBuilder();

}  // namespace coevo::sim
