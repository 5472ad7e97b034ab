// The joints of a configuration as a tree over its halves, for the engines that simulate in
// reduced coordinates (MuJoCo, Bullet's btMultiBody): a breadth-first spanning tree from half A of
// module 0 over the joints in their order (every module's internal joint, then the connections),
// the joints it leaves out closing loops. Geometry only: no physics library.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "model/robot.h"

namespace coevo::sim {

// One joint of the robot: a module's internal joint or a connection. The measured angle is the
// rotation of side B against side A about the axis (degrees; a connection's without its mating
// orientation), as the Bullet world measures it.
struct JointSpec {
  bool internal = true;
  int index = 0;           // module (internal) or connection
  int half_a = 0, half_b = 0;
  Eigen::Vector3d anchor;  // world, at build
  Eigen::Vector3d axis;    // world, at build (unit)
  double initial_deg = 0;  // measured angle at build
  double low_deg = 0, high_deg = 0;
  // Tree joint: the half whose body carries the hinge (half_b, or half_a with the axis reversed).
  bool tree = false;
  int child = -1;
};

struct Layout {
  std::vector<JointSpec> joints;  // internal joints (module order), then connections
  std::vector<int> parent;        // per half: its parent half in the tree, -1 for the root
  std::vector<int> joint_of;      // per half: the joint that attaches it to its parent, -1 for the root
  std::vector<std::vector<int>> children;
  std::vector<Eigen::Isometry3d> frames;  // per half, world, at build (lifted)
};

// The joints and tree of `robot` in `pose`, lifted by `lift_cm`.
Layout MakeLayout(const model::Robot& robot, const model::Pose& pose, double lift_cm);

// A joint that closes a loop, as both reduced-coordinate engines hold and measure it: two points
// of its axis, kLoopPointSpacingCm apart, held together, and its angle as half B's twist against
// half A about the axis since build. `frame_a`, `frame_b`: frames fixed to the two halves (their
// bodies' frames), at build.
inline constexpr double kLoopPointSpacingCm = 1.0;
struct LoopHold {
  Eigen::Vector3d axis_a;                    // the axis in frame A
  Eigen::Matrix3d relative0;                 // frame B's rotation in frame A at build
  Eigen::Vector3d points_a[2], points_b[2];  // the held points in each frame
};
LoopHold MakeLoopHold(const JointSpec& joint, const Eigen::Isometry3d& frame_a, const Eigen::Isometry3d& frame_b);
// The twist since build, within [-pi, pi), given the two frames' rotations now.
double LoopTwistRad(const LoopHold& hold, const Eigen::Matrix3d& rotation_a, const Eigen::Matrix3d& rotation_b);
// An angle brought into [-pi, pi).
double WrapRad(double rad);

}  // namespace coevo::sim
