// ENGINE_MUJOCO: the robot as a MuJoCo model, compiled from MJCF written here. The halves are
// bodies of a kinematic tree (a breadth-first spanning tree from half A of module 0, whose body
// floats): a hinge per tree joint, driven by a velocity servo under the torque limit, and any
// joint that closes a loop held by two point constraints on its axis and driven by an explicit
// servo torque. The halves collide as their exact convex polyhedra (no margin) with soft contacts
// whose time constant is a model parameter; masses and inertias are given explicitly (the
// inertia of the half's bounding box, as the Bullet world takes it). The only place that includes
// MuJoCo.
#pragma once

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

class MujocoWorld : public World {
 public:
  // `params` must be resolved and valid (engine ENGINE_MUJOCO); `pose` is ComputePose(robot).
  // Fails (INTERNAL) only if MuJoCo refuses the model it is given.
  static absl::StatusOr<std::unique_ptr<MujocoWorld>> Build(const model::Robot& robot, const model::Pose& pose,
                                                            const v1::SimulationParams& params);
  ~MujocoWorld() override;

  void Step() override;
  Eigen::Vector3d CentreOfMass() const override;
  double TakePeakContactImpulse() override;
  std::string CheckHealth() const override;
  void AppendBodyPoses(v1::TrajectoryFrame* frame) const override;
  double MeasuredInternalAngleDeg(int module) const override;
  double MeasuredConnectionAngleDeg(int connection) const override;

  // The MJCF the world was compiled from (for a reader who wants to open it in MuJoCo's viewer).
  const std::string& mjcf() const;

 private:
  struct Impl;
  MujocoWorld(const model::Robot& robot, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The MJCF of `robot` in `pose` under `params` (resolved, engine ENGINE_MUJOCO).
std::string MujocoModelXml(const model::Robot& robot, const model::Pose& pose, const v1::SimulationParams& params);

// The engine table's row of ENGINE_MUJOCO ("mujoco").
EngineInfo MujocoEngine();
// How its world is built (sim::BuildWorld), in the library that links its physics.
WorldBuilder MujocoWorldBuilder();

}  // namespace coevo::sim
