// A Bullet world built from a configuration and its pose: a rigid body per half-module, a
// motorized hinge per joint (the internal joint of every module and one per connection), a
// ground plane, and speed- and torque-limited servos. The only place that includes Bullet.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"

namespace coevo::sim {

// How the world computes, never what: every choice here gives bit-identical results.
struct BuildOptions {
  // Skip Bullet's narrowphase for pairs that provably have no contact (see HalfDispatcher in
  // world.cc); off only to check that this changes nothing.
  bool narrowphase_shortcuts = true;
};

class SimWorld {
 public:
  // `params` must be resolved and valid; `pose` is ComputePose(robot).
  static std::unique_ptr<SimWorld> Build(const model::Robot& robot, const model::Pose& pose,
                                         const v1::SimulationParams& params, const BuildOptions& options = {});
  ~SimWorld();
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  // Sets the target of one connector (degrees, [-120, 120]). A face connector drives the hinge
  // of the connection on that face; a free face has no joint and is ignored.
  void SetTarget(int module, int connector, double angle_deg);
  double Target(int module, int connector) const;

  // One physics step: servos update their motors, then Bullet steps once by timestep_s.
  void Step();

  Eigen::Vector3d CentreOfMass() const;
  // The largest contact impulse seen in any step since the last call.
  double TakePeakContactImpulse();
  // Empty while healthy; otherwise why the simulation cannot be trusted.
  std::string CheckHealth() const;
  // Appends the pose of every body (module i: bodies 2i, 2i+1) to `frame`.
  void AppendBodyPoses(v1::TrajectoryFrame* frame) const;
  // The measured angle of a module's internal joint in degrees.
  double MeasuredInternalAngleDeg(int module) const;
  // The measured angle of connection `connection` (robot.connections' order) in degrees, unwrapped:
  // the sum of its two connectors' angles, within [-240, 240] (the mating orientation left out).
  double MeasuredConnectionAngleDeg(int connection) const;
  int body_count() const;

 private:
  struct Impl;
  explicit SimWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace coevo::sim
