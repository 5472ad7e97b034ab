// What the files of api::Experiment share (experiment.cc: its state and durability;
// experiment_ask_tell.cc: its population endpoints; experiment_run.cc: its server-driven run and
// its watchers). Not for use outside them.
#pragma once

#include <chrono>
#include <limits>
#include <string>

#include "api/service/clock.h"
#include "coevo/v1/service.pb.h"

namespace coevo::api::experiment_internal {

inline constexpr int kAll = std::numeric_limits<int>::max();
inline constexpr char kServerClient[] = "\x01server-run";  // the lease holder of a server-driven Run

inline bool Terminal(v1::ExperimentState s) {
  return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED;
}

inline std::string StateName(v1::ExperimentState s) { return v1::ExperimentState_Name(s); }

inline Clock::Duration Lease(double lease_s) {
  return std::chrono::duration_cast<Clock::Duration>(std::chrono::duration<double>(lease_s));
}

}  // namespace coevo::api::experiment_internal
