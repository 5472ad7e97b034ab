// Replay pages: one self-contained HTML page (three.js, the viewer and the data inlined) that
// animates a recorded trajectory in 3D, and the pieces `coevo report` embeds in its own page.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"

namespace coevo::cli {

// FAILED_PRECONDITION when this binary was built without three.js (clients/viz: npm ci).
absl::Status ViewerAvailable();

// Every frame has 2 bodies per module of the configuration, each with 3 coordinates and a
// 4-number quaternion, and a 3-number centre of mass. INVALID_ARGUMENT names `origin`.
absl::Status ValidateTrajectory(const v1::Trajectory& trajectory, const std::string& origin);

// The trajectories of a `coevo evaluate --trajectory` file, one per non-empty line. A missing
// file is NOT_FOUND; an empty, truncated or malformed one INVALID_ARGUMENT naming the file and line.
absl::StatusOr<std::vector<v1::Trajectory>> ReadTrajectories(const std::string& path);

// A run directory's results, and its best pair re-simulated with a trajectory.
struct RunReplay {
  std::string dir;
  v1::ExperimentSpec spec;  // resolved
  v1::RunSummary summary;
  v1::RunBest best;
  v1::Configuration base;   // the configuration before the motion sequence
  v1::Trajectory trajectory;
  // The base configuration settled on the ground, before the motion sequence: one frame.
  v1::Trajectory before;
};
// NOT_FOUND naming the directory when it holds no results (spec.json, summary.json, best.json).
absl::StatusOr<RunReplay> ReplayRun(const std::string& dir);

// The index of the frame of `step` ("start", "end" or a step number). INVALID_ARGUMENT names the
// value and the steps the trajectory has.
absl::StatusOr<int> FrameForStep(const v1::Trajectory& trajectory, const std::string& step);

std::string HtmlEscape(const std::string& text);

// Where a page finds three.js: inlined (670 KB, the page opens alone from disk), or in
// kSharedThreeFile beside it, one copy for every page of the directory. The shared file is a
// classic script (a module import from file:// is refused by browsers) that hands the viewer the
// module's source.
enum class ThreeJs { kInline, kShared };
inline constexpr char kSharedThreeFile[] = "coevo-three.js";
// Writes kSharedThreeFile into the directory of `page_path`, unless it is there already with the
// same bytes (atomically: a page never sees half of it).
absl::Status WriteSharedThree(const std::string& page_path);

// The viewer's <style> element (for a page's head) and its markup and scripts (for the body).
std::string ViewerStyle();
std::string ViewerMarkup(const v1::Trajectory& trajectory, const std::string& title, bool autoplay,
                         ThreeJs three = ThreeJs::kInline);

// A whole page that shows only the replay.
std::string ReplayPage(const v1::Trajectory& trajectory, const std::string& title, ThreeJs three = ThreeJs::kInline);

}  // namespace coevo::cli
