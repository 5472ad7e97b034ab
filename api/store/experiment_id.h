// Experiment ids: "exp-" and 24 lowercase hex digits, 96 bits from the operating system's
// randomness (getrandom), so that an id says nothing about another and cannot be guessed
// (docs/SERVICE.md, "Security"). Stores name their experiments with them (store.h).
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace coevo::api {

inline constexpr char kExperimentIdPrefix[] = "exp-";
inline constexpr int kExperimentIdRandomBits = 96;

// A fresh id. UNAVAILABLE if the system's randomness cannot be read.
absl::StatusOr<std::string> NewExperimentId();

// Whether `id` has the form NewExperimentId gives.
bool IsRandomExperimentId(absl::string_view id);

}  // namespace coevo::api
