#include "eval/evaluator.h"

#include <exception>

#include "absl/strings/str_cat.h"

namespace coevo::eval {

absl::StatusOr<std::unique_ptr<Evaluator>> MakeEvaluator(const EvaluatorFactory& factory, const model::Robot& base,
                                                         const v1::SimulationParams& params,
                                                         const EvaluatorOptions& options) {
  if (!factory) return absl::InvalidArgumentError("evaluators: no evaluator factory given");
  absl::StatusOr<std::unique_ptr<Evaluator>> made;
  try {
    made = factory(base, params, options);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("the evaluator factory threw: ", e.what()));
  } catch (...) {
    return absl::InternalError("the evaluator factory threw a non-standard exception");
  }
  if (made.ok() && *made == nullptr) return absl::InternalError("the evaluator factory made no evaluator");
  return made;
}

}  // namespace coevo::eval
