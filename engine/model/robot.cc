#include "model/robot.h"

#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "absl/strings/str_cat.h"

namespace coevo::model {
namespace {

constexpr double kLoopAngleToleranceDeg = 1.0;

Eigen::Isometry3d HalfInModule(const JointAngles& joints, Half half) {
  return half == Half::kA ? Eigen::Isometry3d::Identity() : HalfBRotation(joints[0]);
}

// The world frame of face `face` (before its connector turns) from the module's frame.
Eigen::Isometry3d FaceWorld(const Eigen::Isometry3d& module_frame, const JointAngles& joints,
                            int face) {
  return module_frame * HalfInModule(joints, FaceHalf(face)) * FaceFrame(face);
}

}  // namespace

Eigen::Isometry3d Mating(double angle_deg) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(DegToRad(angle_deg), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(DegToRad(180.0), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

int Robot::ConnectionAt(int module, int face) const {
  for (int i = 0; i < static_cast<int>(connections.size()); ++i) {
    const auto& c = connections[i];
    if ((c.module_a == module && c.face_a == face) || (c.module_b == module && c.face_b == face)) {
      return i;
    }
  }
  return -1;
}

int Robot::ConnectedFaceCount(int module) const {
  int count = 0;
  for (const auto& c : connections) count += (c.module_a == module) + (c.module_b == module);
  return count;
}

std::pair<int, int> Robot::OtherSide(int index, int module) const {
  const auto& c = connections[index];
  return c.module_a == module ? std::make_pair(c.module_b, c.face_b)
                              : std::make_pair(c.module_a, c.face_a);
}

double ConnectionAngleDeg(const Robot& robot, const Connection& c) {
  return robot.joints[c.module_a][c.face_a] + robot.joints[c.module_b][c.face_b] +
         90.0 * c.orientation;
}

std::vector<std::vector<int>> Neighbours(const Robot& robot) {
  std::vector<std::vector<int>> n(robot.module_count());
  for (const auto& c : robot.connections) {
    n[c.module_a].push_back(c.module_b);
    n[c.module_b].push_back(c.module_a);
  }
  return n;
}

Eigen::Isometry3d ConnectorFrame(const Robot& robot, const Pose& pose, int module, int face) {
  Eigen::Isometry3d t = pose.half(module, FaceHalf(face)) * FaceFrame(face);
  t.rotate(Eigen::AngleAxisd(DegToRad(robot.joints[module][face]), Eigen::Vector3d::UnitZ()));
  return t;
}

absl::StatusOr<Pose> ComputePose(const Robot& robot, double tolerance_cm) {
  const int n = robot.module_count();
  std::vector<std::optional<Eigen::Isometry3d>> frames(n);
  std::vector<bool> tree_edge(robot.connections.size(), false);
  std::vector<std::vector<int>> incident(n);
  for (int i = 0; i < static_cast<int>(robot.connections.size()); ++i) {
    incident[robot.connections[i].module_a].push_back(i);
    incident[robot.connections[i].module_b].push_back(i);
  }
  if (n == 0) return absl::InvalidArgumentError("modules: a configuration needs at least one module");
  frames[0] = Eigen::Isometry3d::Identity();
  std::deque<int> queue = {0};
  while (!queue.empty()) {
    const int a = queue.front();
    queue.pop_front();
    for (int index : incident[a]) {
      const auto& c = robot.connections[index];
      const bool forward = c.module_a == a;
      const int face_a = forward ? c.face_a : c.face_b;
      const auto [b, face_b] = robot.OtherSide(index, a);
      if (frames[b]) continue;
      tree_edge[index] = true;
      const Eigen::Isometry3d face_b_world =
          FaceWorld(*frames[a], robot.joints[a], face_a) * Mating(ConnectionAngleDeg(robot, c));
      frames[b] = face_b_world * FaceFrame(face_b).inverse() *
                  HalfInModule(robot.joints[b], FaceHalf(face_b)).inverse();
      queue.push_back(b);
    }
  }
  for (int m = 0; m < n; ++m) {
    if (!frames[m]) {
      return absl::InvalidArgumentError(
          absl::StrCat("connections: module ", m, " is not connected to module 0"));
    }
  }
  // Loops: every connection outside the spanning tree must close in this pose.
  for (int index = 0; index < static_cast<int>(robot.connections.size()); ++index) {
    if (tree_edge[index]) continue;
    const auto& c = robot.connections[index];
    const Eigen::Isometry3d fa = FaceWorld(*frames[c.module_a], robot.joints[c.module_a], c.face_a);
    const Eigen::Isometry3d fb = FaceWorld(*frames[c.module_b], robot.joints[c.module_b], c.face_b);
    const Eigen::Isometry3d expected = fa * Mating(ConnectionAngleDeg(robot, c));
    const double gap = (expected.translation() - fb.translation()).norm();
    const double twist =
        RadToDeg(Eigen::AngleAxisd(expected.linear().transpose() * fb.linear()).angle());
    if (gap > tolerance_cm || twist > kLoopAngleToleranceDeg) {
      return absl::InvalidArgumentError(absl::StrCat(
          "connections[", index, "]: the loop through modules ", c.module_a, " and ", c.module_b,
          " does not close in this pose (faces ", gap, " cm apart, twisted ", twist, " deg)"));
    }
  }
  Pose pose;
  pose.halves.resize(2 * n);
  for (int m = 0; m < n; ++m) {
    pose.half(m, Half::kA) = *frames[m];
    pose.half(m, Half::kB) = *frames[m] * HalfBRotation(robot.joints[m][0]);
  }
  // Rest on z = 0, centre of mass above the origin (all halves have the same mass).
  double min_z = std::numeric_limits<double>::infinity();
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  for (int i = 0; i < 2 * n; ++i) {
    const Half h = i % 2 == 0 ? Half::kA : Half::kB;
    for (const auto& v : HalfVertices(h)) min_z = std::min(min_z, (pose.halves[i] * v).z());
    com += pose.halves[i] * HalfCentroid(h);
  }
  com /= 2.0 * n;
  const Eigen::Vector3d shift(-com.x(), -com.y(), -min_z);
  for (auto& t : pose.halves) t.pretranslate(shift);
  return pose;
}

std::string FindInterpenetration(const Robot& robot, const Pose& pose, double tolerance_cm) {
  const int n = robot.module_count();
  const auto neighbours = Neighbours(robot);
  // Two halves of modules whose centres are further apart than two circumscribed radii can't touch.
  const double reach = 2.0 * std::sqrt(3.0) * kHalfExtentCm;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      bool adjacent = false;
      for (int x : neighbours[a]) adjacent = adjacent || x == b;
      if (adjacent) continue;
      const Eigen::Vector3d ca = pose.half(a, Half::kA).translation();
      const Eigen::Vector3d cb = pose.half(b, Half::kA).translation();
      if ((ca - cb).norm() > reach) continue;
      for (Half ha : {Half::kA, Half::kB}) {
        for (Half hb : {Half::kA, Half::kB}) {
          if (HalvesOverlap(ha, pose.half(a, ha), hb, pose.half(b, hb), tolerance_cm)) {
            return absl::StrCat("modules ", a, " and ", b, " interpenetrate");
          }
        }
      }
    }
  }
  return "";
}

absl::Status ValidateRobot(const Robot& robot, const ValidationOptions& options) {
  const int n = robot.module_count();
  if (n < 1) return absl::InvalidArgumentError("modules: a configuration needs at least one module");
  if (n > options.max_modules) {
    return absl::InvalidArgumentError(absl::StrCat("modules: ", n, " modules is more than the limit of ",
                                                   options.max_modules));
  }
  for (int m = 0; m < n; ++m) {
    for (int j = 0; j < kConnectorCount; ++j) {
      const double a = robot.joints[m][j];
      if (!std::isfinite(a) || std::abs(a) > kJointLimitDeg) {
        return absl::InvalidArgumentError(absl::StrCat("modules[", m, "].joint_deg[", j, "]: ", a,
                                                       " is outside [-120, 120] degrees"));
      }
    }
  }
  std::vector<std::array<int, kFaceCount + 1>> used(n);
  for (auto& u : used) u.fill(-1);
  for (int i = 0; i < static_cast<int>(robot.connections.size()); ++i) {
    const auto& c = robot.connections[i];
    const std::string field = absl::StrCat("connections[", i, "]");
    for (auto [module, name] : {std::pair{c.module_a, "module_a"}, std::pair{c.module_b, "module_b"}}) {
      if (module < 0 || module >= n) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".", name, ": unknown module ", module, " (the robot has ", n, ")"));
      }
    }
    for (auto [face, name] : {std::pair{c.face_a, "face_a"}, std::pair{c.face_b, "face_b"}}) {
      if (!IsFace(face)) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".", name, ": unknown face ", face, " (faces are 1..6)"));
      }
    }
    if (c.orientation < 0 || c.orientation > 3) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".orientation: ", c.orientation, " is not a quarter turn 0..3"));
    }
    if (c.module_a == c.module_b) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": module ", c.module_a,
                                                     " is connected to itself"));
    }
    for (auto [module, face] : {std::pair{c.module_a, c.face_a}, std::pair{c.module_b, c.face_b}}) {
      if (used[module][face] >= 0) {
        return absl::InvalidArgumentError(absl::StrCat(field, ": face ", face, " of module ", module,
                                                       " is already used by connections[",
                                                       used[module][face], "]"));
      }
      used[module][face] = i;
    }
  }
  auto pose = ComputePose(robot, options.overlap_tolerance_cm);
  if (!pose.ok()) return pose.status();
  if (auto clash = FindInterpenetration(robot, *pose, options.overlap_tolerance_cm); !clash.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("pose: ", clash));
  }
  return absl::OkStatus();
}

absl::StatusOr<Robot> RobotFromProto(const v1::Configuration& config,
                                     const ValidationOptions& options) {
  Robot robot;
  robot.name = config.name();
  if (config.modules_size() > options.max_modules) {
    return absl::InvalidArgumentError(absl::StrCat("modules: ", config.modules_size(),
                                                   " modules is more than the limit of ",
                                                   options.max_modules));
  }
  for (int i = 0; i < config.modules_size(); ++i) {
    const auto& m = config.modules(i);
    if (m.id() != static_cast<uint32_t>(i)) {
      return absl::InvalidArgumentError(absl::StrCat("modules[", i, "].id: expected ", i, ", got ",
                                                     m.id(), " (ids are 0..n-1 in order)"));
    }
    JointAngles joints{};
    if (m.joint_deg_size() != 0 && m.joint_deg_size() != kConnectorCount) {
      return absl::InvalidArgumentError(absl::StrCat("modules[", i, "].joint_deg: expected 0 or 7 angles, got ",
                                                     m.joint_deg_size()));
    }
    for (int j = 0; j < m.joint_deg_size(); ++j) joints[j] = m.joint_deg(j);
    robot.joints.push_back(joints);
  }
  for (const auto& c : config.connections()) {
    // Keep out-of-range values visible to the validator rather than wrapping them.
    auto to_int = [](uint32_t v) { return static_cast<int>(std::min<uint32_t>(v, INT32_MAX)); };
    robot.connections.push_back({to_int(c.module_a()), to_int(c.face_a()), to_int(c.module_b()),
                                 to_int(c.face_b()), to_int(c.orientation())});
  }
  if (auto s = ValidateRobot(robot, options); !s.ok()) return s;
  return robot;
}

v1::Configuration RobotToProto(const Robot& robot) {
  v1::Configuration config;
  config.set_name(robot.name);
  for (int m = 0; m < robot.module_count(); ++m) {
    auto* module = config.add_modules();
    module->set_id(m);
    for (double a : robot.joints[m]) module->add_joint_deg(a);
  }
  for (const auto& c : robot.connections) {
    auto* out = config.add_connections();
    out->set_module_a(c.module_a);
    out->set_face_a(c.face_a);
    out->set_module_b(c.module_b);
    out->set_face_b(c.face_b);
    out->set_orientation(c.orientation);
  }
  return config;
}

}  // namespace coevo::model
