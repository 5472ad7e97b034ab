// Motion sequences: ROTATE, CONNECT and DISCONNECT actions applied in order to a base
// configuration (docs/ROBOT.md, "Motion sequences"). An action that would break a rule is skipped and
// reported with the rule's name; it is never silently changed.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/robot.pb.h"
#include "model/robot.h"

namespace coevo::model {

// The rules that skip an action (ActionOutcome.skipped_rule).
namespace rule {
inline constexpr char kFaceNotConnected[] = "face_not_connected";      // ROTATE/DISCONNECT of a free face
inline constexpr char kInterpenetration[] = "pose_interpenetrates";    // ROTATE into a collision
inline constexpr char kLoopBroken[] = "loop_does_not_close";           // ROTATE that tears a loop
inline constexpr char kInternalConnector[] = "internal_connector";     // CONNECT/DISCONNECT on connector 0
inline constexpr char kWouldSplit[] = "would_split_robot";             // DISCONNECT of a bridge
inline constexpr char kFaceInUse[] = "face_already_connected";         // CONNECT of a used face
inline constexpr char kNoCoincidentFace[] = "no_coincident_face";      // CONNECT with nothing there
}  // namespace rule

struct ReconfigurationOptions {
  double overlap_tolerance_cm = 0.05;
  double connect_distance_cm = 0.1;  // face centres closer than this coincide
  double connect_angle_deg = 2.0;    // normals opposite and twist a quarter turn within this
  int max_actions = 256;
};

struct ReconfigurationResult {
  Robot robot;
  Pose pose;
  std::vector<v1::ActionOutcome> outcomes;
  int applied = 0;
  int skipped = 0;
};

// A genome error (not a skip): an unspecified code, an unknown module or connector, an angle that
// is not finite or outside [-120, 120], more actions than the limit.
absl::Status ValidateMotionSequence(const v1::MotionSequence& motions, int module_count,
                                    const ReconfigurationOptions& options = {});

// `base` must be valid (ValidateRobot). Fails only on an invalid genome.
absl::StatusOr<ReconfigurationResult> ApplyMotionSequence(const Robot& base,
                                                          const v1::MotionSequence& motions,
                                                          const ReconfigurationOptions& options = {});

}  // namespace coevo::model
