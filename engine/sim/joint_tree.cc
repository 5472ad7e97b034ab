#include "sim/joint_tree.h"

#include <cmath>
#include <deque>

#include "model/geometry.h"

namespace coevo::sim {

Layout MakeLayout(const model::Robot& robot, const model::Pose& pose, double lift_cm) {
  Layout l;
  const int n = robot.module_count();
  const Eigen::Vector3d lift(0, 0, lift_cm);
  for (const auto& h : pose.halves) {
    Eigen::Isometry3d f = h;
    f.pretranslate(lift);
    l.frames.push_back(f);
  }
  for (int m = 0; m < n; ++m) {
    JointSpec j;
    j.internal = true;
    j.index = m;
    j.half_a = 2 * m;
    j.half_b = 2 * m + 1;
    j.anchor = l.frames[2 * m].translation();
    j.axis = l.frames[2 * m].linear() * model::DiagonalAxis();
    j.initial_deg = robot.joints[m][0];
    j.low_deg = -model::kJointLimitDeg;
    j.high_deg = model::kJointLimitDeg;
    l.joints.push_back(j);
  }
  for (int c = 0; c < static_cast<int>(robot.connections.size()); ++c) {
    const model::Connection& k = robot.connections[c];
    JointSpec j;
    j.internal = false;
    j.index = c;
    j.half_a = 2 * k.module_a + static_cast<int>(model::FaceHalf(k.face_a));
    j.half_b = 2 * k.module_b + static_cast<int>(model::FaceHalf(k.face_b));
    const Eigen::Isometry3d face = l.frames[j.half_a] * model::FaceFrame(k.face_a);
    j.anchor = face.translation();
    j.axis = face.linear().col(2);
    j.initial_deg = robot.joints[k.module_a][k.face_a] + robot.joints[k.module_b][k.face_b];
    j.low_deg = -2 * model::kJointLimitDeg;
    j.high_deg = 2 * model::kJointLimitDeg;
    l.joints.push_back(j);
  }
  // Breadth-first from half 0 over the joints, in their order: the tree and the loops.
  const int halves = 2 * n;
  l.parent.assign(halves, -1);
  l.joint_of.assign(halves, -1);
  l.children.assign(halves, {});
  std::vector<std::vector<int>> incident(halves);
  for (int i = 0; i < static_cast<int>(l.joints.size()); ++i) {
    incident[l.joints[i].half_a].push_back(i);
    incident[l.joints[i].half_b].push_back(i);
  }
  std::vector<bool> reached(halves, false);
  std::deque<int> queue = {0};
  reached[0] = true;
  while (!queue.empty()) {
    const int h = queue.front();
    queue.pop_front();
    for (int i : incident[h]) {
      JointSpec& j = l.joints[i];
      const int other = j.half_a == h ? j.half_b : j.half_a;
      if (reached[other]) continue;
      reached[other] = true;
      j.tree = true;
      j.child = other;
      l.parent[other] = h;
      l.joint_of[other] = i;
      l.children[h].push_back(other);
      queue.push_back(other);
    }
  }
  return l;
}

LoopHold MakeLoopHold(const JointSpec& joint, const Eigen::Isometry3d& frame_a, const Eigen::Isometry3d& frame_b) {
  LoopHold hold;
  hold.axis_a = frame_a.linear().transpose() * joint.axis;
  hold.relative0 = frame_a.linear().transpose() * frame_b.linear();
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d point = joint.anchor + (k * kLoopPointSpacingCm) * joint.axis;
    hold.points_a[k] = frame_a.inverse() * point;
    hold.points_b[k] = frame_b.inverse() * point;
  }
  return hold;
}

double LoopTwistRad(const LoopHold& hold, const Eigen::Matrix3d& rotation_a, const Eigen::Matrix3d& rotation_b) {
  const Eigen::Quaterniond q(rotation_a.transpose() * rotation_b * hold.relative0.transpose());
  return WrapRad(2 * std::atan2(q.vec().dot(hold.axis_a), q.w()));
}

double WrapRad(double rad) {
  constexpr double kPi = 3.14159265358979323846;
  rad = std::fmod(rad + kPi, 2 * kPi);
  if (rad < 0) rad += 2 * kPi;
  return rad - kPi;
}

}  // namespace coevo::sim
