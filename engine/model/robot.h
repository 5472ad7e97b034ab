// The configuration graph and its pose: modules 0..n-1, face-to-face connections, and every
// joint angle. A plain copyable value; no physics.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/robot.pb.h"
#include "model/geometry.h"

namespace coevo::model {

struct Connection {
  int module_a = 0;
  int face_a = 1;
  int module_b = 0;
  int face_b = 1;
  int orientation = 0;  // quarter turns, 0..3
};

using JointAngles = std::array<double, kConnectorCount>;  // degrees; [0] internal, [f] face f

struct Robot {
  std::string name;
  std::vector<JointAngles> joints;  // one per module
  std::vector<Connection> connections;

  int module_count() const { return static_cast<int>(joints.size()); }
  // Index into `connections` of the connection at (module, face), or -1 if the face is free.
  int ConnectionAt(int module, int face) const;
  int ConnectedFaceCount(int module) const;
  // The module and face on the other side of connection `index` as seen from `module`.
  std::pair<int, int> OtherSide(int index, int module) const;
};

struct ValidationOptions {
  int max_modules = 64;
  double overlap_tolerance_cm = 0.05;
};

// World poses of every half-module: halves[2 * m] is half A of module m, halves[2 * m + 1] its
// half B. The robot rests on the plane z = 0 with its centre of mass above the origin.
struct Pose {
  std::vector<Eigen::Isometry3d> halves;
  Eigen::Isometry3d& half(int module, Half h) { return halves[2 * module + static_cast<int>(h)]; }
  const Eigen::Isometry3d& half(int module, Half h) const {
    return halves[2 * module + static_cast<int>(h)];
  }
};

// The world frame of `face` of `module` in `pose`, turned by that face's connector angle.
Eigen::Isometry3d ConnectorFrame(const Robot& robot, const Pose& pose, int module, int face);

// Forward kinematics from module 0 along a breadth-first spanning tree. Fails if a closing
// connection (a loop) does not close in this pose: faces apart or twisted.
absl::StatusOr<Pose> ComputePose(const Robot& robot, double tolerance_cm = 0.05);

// The first pair of modules that are not neighbours yet interpenetrate, as a message; empty if
// none.
std::string FindInterpenetration(const Robot& robot, const Pose& pose, double tolerance_cm);

// Structural and geometric validation: ids, faces, faces used twice, connectivity, angle
// ranges, the module limit, loops that close and modules that do not interpenetrate.
absl::Status ValidateRobot(const Robot& robot, const ValidationOptions& options = {});

absl::StatusOr<Robot> RobotFromProto(const v1::Configuration& config,
                                     const ValidationOptions& options = {});
v1::Configuration RobotToProto(const Robot& robot);

// The combined rotation (degrees) about the face normal of connection `c`: both connector
// angles plus the orientation's quarter turns. The physics drives each connection's hinge to it.
double ConnectionAngleDeg(const Robot& robot, const Connection& c);

// The mating transform between two connected face frames: turn by the connection angle about
// the shared normal, then flip so that the normals are opposite. It is its own inverse's
// mirror: mating from either side gives the same relation.
Eigen::Isometry3d Mating(double angle_deg);

// The ids of the modules directly connected to each module.
std::vector<std::vector<int>> Neighbours(const Robot& robot);

}  // namespace coevo::model
