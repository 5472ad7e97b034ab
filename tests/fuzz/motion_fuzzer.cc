// Genomes as Evaluate requests, Tell's pairs and `coevo evaluate --motions/--controller` give
// them: one byte choosing a built-in robot (of model::BuiltinRobots()), then an EvaluationPair
// (fuzz_support.h's encoding), its motion sequence validated and applied to that robot
// (model::ApplyMotionSequence) and the pair checked as an evaluator checks it
// (eval::ValidatePair), its controller decoded and asked for decisions.
//
// Checks: no crash, leak or undefined behaviour; an error has a documented code and a message;
// every action is applied or skipped with a rule, the result is a valid robot, and applying the
// sequence again gives the same result (docs/ROBOT.md, "Motion sequences"); a controller that passes
// decides a connector 0..6 and a finite target within [-120, 120] degrees.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "eval/local_evaluator.h"
#include "fuzz_support.h"
#include "model/builtin_robots.h"
#include "model/controller.h"
#include "model/motion.h"

namespace coevo::fuzz {
namespace {

void CheckSameResult(const model::ReconfigurationResult& a, const model::ReconfigurationResult& b) {
  Check(SameMessage(model::RobotToProto(a.robot), model::RobotToProto(b.robot)) &&
            a.applied == b.applied && a.skipped == b.skipped && a.outcomes.size() == b.outcomes.size(),
        "the same sequence on the same robot gives another robot");
  for (std::size_t i = 0; i < a.outcomes.size(); ++i) {
    Check(SameMessage(a.outcomes[i], b.outcomes[i]), "the same sequence gives other outcomes");
  }
}

void CheckMotions(const model::Robot& base, const v1::MotionSequence& motions) {
  CheckError(model::ValidateMotionSequence(motions, base.module_count()), "ValidateMotionSequence");
  auto applied = model::ApplyMotionSequence(base, motions);
  CheckError(applied.status(), "ApplyMotionSequence");
  if (!applied.ok()) return;
  Check(applied->applied + applied->skipped == motions.actions_size() &&
            static_cast<int>(applied->outcomes.size()) == motions.actions_size(),
        "an action neither applied nor skipped");
  for (const auto& outcome : applied->outcomes) {
    Check(outcome.applied() == outcome.skipped_rule().empty(), "an outcome skipped without its rule");
  }
  const absl::Status valid = model::ValidateRobot(applied->robot);
  Check(valid.ok(), "a motion sequence gives an invalid robot: " + valid.ToString());
  for (const auto& half : applied->pose.halves) Check(half.matrix().allFinite(), "a pose that is not finite");
  CheckSameResult(*applied, *model::ApplyMotionSequence(base, motions));
}

void CheckController(const model::Robot& base, const v1::EvaluationPair& pair) {
  const absl::Status valid = eval::ValidatePair(base, pair);
  CheckError(valid, "ValidatePair");
  if (!valid.ok()) return;
  auto controller = model::Controller::Create(pair.controller());
  Check(controller.ok(), "ValidatePair passes a controller Controller::Create refuses: " +
                             controller.status().ToString());
  const int n = base.module_count();
  for (int faces = 1; faces <= 6; ++faces) {
    for (double previous : {-120.0, -37.5, 0.0, 90.0, 120.0}) {
      for (int id : {0, n / 2, n - 1}) {
        const model::ControllerDecision d = controller->Decide(faces, previous, id, n);
        Check(d.connector >= 0 && d.connector <= 6, "a decision of connector " + std::to_string(d.connector));
        Check(std::isfinite(d.target_deg) && std::abs(d.target_deg) <= 120.0,
              "a decision of target " + std::to_string(d.target_deg));
      }
    }
  }
}

}  // namespace
}  // namespace coevo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  if (size < 1) return 0;
  static const std::vector<model::BuiltinRobotInfo> robots = model::BuiltinRobots();
  const auto base = model::BuiltinRobot(robots[data[0] % robots.size()].name);
  fuzz::Check(base.ok(), "a built-in robot: " + base.status().ToString());
  v1::EvaluationPair pair;
  if (!fuzz::ParseInput(data + 1, size - 1, &pair)) return 0;
  fuzz::CheckMotions(*base, pair.motions());
  fuzz::CheckController(*base, pair);
  return 0;
}
