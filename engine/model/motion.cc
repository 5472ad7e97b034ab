#include "model/motion.h"

#include <cmath>
#include <deque>

#include "absl/strings/str_cat.h"

namespace coevo::model {
namespace {

bool StaysConnectedWithout(const Robot& robot, int removed) {
  const int n = robot.module_count();
  std::vector<std::vector<int>> adjacency(n);
  for (int i = 0; i < static_cast<int>(robot.connections.size()); ++i) {
    if (i == removed) continue;
    adjacency[robot.connections[i].module_a].push_back(robot.connections[i].module_b);
    adjacency[robot.connections[i].module_b].push_back(robot.connections[i].module_a);
  }
  std::vector<bool> seen(n, false);
  std::deque<int> queue = {0};
  seen[0] = true;
  int count = 1;
  while (!queue.empty()) {
    const int m = queue.front();
    queue.pop_front();
    for (int x : adjacency[m]) {
      if (!seen[x]) {
        seen[x] = true;
        ++count;
        queue.push_back(x);
      }
    }
  }
  return count == n;
}

class Reconfigurer {
 public:
  Reconfigurer(const Robot& base, const ReconfigurationOptions& options)
      : options_(options) {
    result_.robot = base;
  }

  absl::Status Start() {
    auto pose = ComputePose(result_.robot, options_.overlap_tolerance_cm);
    if (!pose.ok()) return pose.status();
    result_.pose = *std::move(pose);
    return absl::OkStatus();
  }

  void Apply(int index, const v1::Action& action) {
    v1::ActionOutcome outcome;
    outcome.set_index(index);
    std::string detail;
    const char* skipped = nullptr;
    switch (action.code()) {
      case v1::Action::ROTATE: skipped = Rotate(action, &detail); break;
      case v1::Action::CONNECT: skipped = Connect(action, &detail); break;
      case v1::Action::DISCONNECT: skipped = Disconnect(action, &detail); break;
      default: break;  // ValidateMotionSequence refuses anything else
    }
    outcome.set_applied(skipped == nullptr);
    if (skipped != nullptr) {
      outcome.set_skipped_rule(skipped);
      outcome.set_detail(detail);
      ++result_.skipped;
    } else {
      ++result_.applied;
    }
    result_.outcomes.push_back(std::move(outcome));
  }

  ReconfigurationResult Finish() && { return std::move(result_); }

 private:
  const char* Rotate(const v1::Action& action, std::string* detail) {
    const int m = static_cast<int>(action.module());
    const int connector = static_cast<int>(action.connector());
    Robot& robot = result_.robot;
    if (IsFace(connector) && robot.ConnectionAt(m, connector) < 0) {
      *detail = absl::StrCat("face ", connector, " of module ", m, " has nothing attached");
      return rule::kFaceNotConnected;
    }
    const double previous = robot.joints[m][connector];
    robot.joints[m][connector] = action.angle_deg();
    auto pose = ComputePose(robot, options_.overlap_tolerance_cm);
    if (!pose.ok()) {
      robot.joints[m][connector] = previous;
      *detail = std::string(pose.status().message());
      return rule::kLoopBroken;
    }
    if (auto clash = FindInterpenetration(robot, *pose, options_.overlap_tolerance_cm);
        !clash.empty()) {
      robot.joints[m][connector] = previous;
      *detail = clash;
      return rule::kInterpenetration;
    }
    result_.pose = *std::move(pose);
    return nullptr;
  }

  const char* Disconnect(const v1::Action& action, std::string* detail) {
    const int m = static_cast<int>(action.module());
    const int face = static_cast<int>(action.connector());
    Robot& robot = result_.robot;
    if (!IsFace(face)) {
      *detail = "connector 0 is the internal joint, not a face";
      return rule::kInternalConnector;
    }
    const int index = robot.ConnectionAt(m, face);
    if (index < 0) {
      *detail = absl::StrCat("face ", face, " of module ", m, " is not connected");
      return rule::kFaceNotConnected;
    }
    if (!StaysConnectedWithout(robot, index)) {
      *detail = absl::StrCat("removing connections[", index, "] would split the robot");
      return rule::kWouldSplit;
    }
    robot.connections.erase(robot.connections.begin() + index);
    // The pose does not change: the removed connection closed a loop.
    return nullptr;
  }

  const char* Connect(const v1::Action& action, std::string* detail) {
    const int m = static_cast<int>(action.module());
    const int face = static_cast<int>(action.connector());
    Robot& robot = result_.robot;
    if (!IsFace(face)) {
      *detail = "connector 0 is the internal joint, not a face";
      return rule::kInternalConnector;
    }
    if (robot.ConnectionAt(m, face) >= 0) {
      *detail = absl::StrCat("face ", face, " of module ", m, " is already connected");
      return rule::kFaceInUse;
    }
    const Pose& pose = result_.pose;
    const Eigen::Isometry3d mine = pose.half(m, FaceHalf(face)) * FaceFrame(face);
    const double cos_limit = std::cos(DegToRad(options_.connect_angle_deg));
    std::string near_miss;
    for (int other = 0; other < robot.module_count(); ++other) {
      if (other == m) continue;
      for (int other_face = 1; other_face <= kFaceCount; ++other_face) {
        if (robot.ConnectionAt(other, other_face) >= 0) continue;
        const Eigen::Isometry3d theirs = pose.half(other, FaceHalf(other_face)) * FaceFrame(other_face);
        if ((mine.translation() - theirs.translation()).norm() > options_.connect_distance_cm) continue;
        const Eigen::Vector3d zm = mine.linear().col(2), zt = theirs.linear().col(2);
        if (zm.dot(zt) > -cos_limit) continue;
        // theirs = mine * Rz(phi) * Rx(pi): read phi off the relative rotation.
        const Eigen::Matrix3d rel = mine.linear().transpose() * theirs.linear() *
                                    Mating(0).linear().transpose();
        const double phi = RadToDeg(std::atan2(rel(1, 0), rel(0, 0)));
        const double free_turn = phi - robot.joints[m][face] - robot.joints[other][other_face];
        const int quarter = static_cast<int>(std::lround(free_turn / 90.0));
        const double residual = WrapDeg(free_turn - 90.0 * quarter);
        if (std::abs(residual) > options_.connect_angle_deg) continue;
        robot.connections.push_back({m, face, other, other_face, ((quarter % 4) + 4) % 4});
        // The new connection closes a loop, and a loop must close within the pose's own
        // tolerances (ComputePose), which can be tighter than the coincidence test above: keep
        // it only if the robot still has a pose, so that the result stays a valid configuration.
        if (ComputePose(robot, options_.overlap_tolerance_cm).ok()) return nullptr;
        robot.connections.pop_back();
        near_miss = absl::StrCat(" (face ", other_face, " of module ", other, " is close, but the",
                                 " loop would not close within the pose tolerance)");
      }
    }
    *detail = absl::StrCat("no free face coincides with face ", face, " of module ", m, near_miss);
    return rule::kNoCoincidentFace;
  }

  ReconfigurationOptions options_;
  ReconfigurationResult result_;
};

}  // namespace

absl::Status ValidateMotionSequence(const v1::MotionSequence& motions, int module_count,
                                    const ReconfigurationOptions& options) {
  if (motions.actions_size() > options.max_actions) {
    return absl::InvalidArgumentError(absl::StrCat("actions: ", motions.actions_size(),
                                                   " actions is more than the limit of ",
                                                   options.max_actions));
  }
  for (int i = 0; i < motions.actions_size(); ++i) {
    const auto& a = motions.actions(i);
    const std::string field = absl::StrCat("actions[", i, "]");
    if (a.code() != v1::Action::ROTATE && a.code() != v1::Action::CONNECT &&
        a.code() != v1::Action::DISCONNECT) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".code: must be ROTATE, CONNECT or DISCONNECT"));
    }
    if (a.module() >= static_cast<uint32_t>(module_count)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".module: unknown module ", a.module(),
                                                     " (the robot has ", module_count, ")"));
    }
    if (a.connector() >= static_cast<uint32_t>(kConnectorCount)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".connector: unknown connector ", a.connector(), " (0..6)"));
    }
    if (!std::isfinite(a.angle_deg()) || std::abs(a.angle_deg()) > kJointLimitDeg) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".angle_deg: ", a.angle_deg(),
                                                     " is outside [-120, 120] degrees"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<ReconfigurationResult> ApplyMotionSequence(const Robot& base,
                                                          const v1::MotionSequence& motions,
                                                          const ReconfigurationOptions& options) {
  if (auto s = ValidateMotionSequence(motions, base.module_count(), options); !s.ok()) return s;
  Reconfigurer reconfigurer(base, options);
  if (auto s = reconfigurer.Start(); !s.ok()) return s;
  for (int i = 0; i < motions.actions_size(); ++i) reconfigurer.Apply(i, motions.actions(i));
  return std::move(reconfigurer).Finish();
}

}  // namespace coevo::model
