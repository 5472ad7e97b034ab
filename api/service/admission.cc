#include "api/service/admission.h"

#include "absl/strings/str_cat.h"

namespace coevo::api {
namespace {

// Bytes as MiB for a message, rounded up (a budget of 1 MiB refusing 0.2 MiB says 1, not 0).
std::uint64_t Mib(std::uint64_t bytes) { return (bytes + (std::uint64_t{1} << 20) - 1) >> 20; }

}  // namespace

void Holdings::Reserve(const ExperimentCost& cost) {
  ++active;
  memory_bytes += cost.bytes;
  to_come_bytes += cost.stored_bytes;
}

void Holdings::Release(const ExperimentCost& cost) {
  --active;
  memory_bytes -= cost.bytes;
  to_come_bytes -= cost.stored_bytes;
}

absl::Status Admit(const Holdings& held, const ExperimentCost& cost, const AdmissionLimits& limits) {
  if (held.active >= limits.max_experiments) {
    return absl::ResourceExhaustedError(
        absl::StrCat("experiments: ", held.active, " are created or running, the limit of this server"));
  }
  if (held.memory_bytes + cost.bytes > limits.max_memory_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "spec: its estimated memory of ", Mib(cost.bytes), " MiB (", cost.fields, ") would bring this server's ",
        held.experiments, " experiments to ", Mib(held.memory_bytes + cost.bytes), " MiB, over its budget of ",
        Mib(limits.max_memory_bytes), " MiB (--max-memory-mb); delete finished experiments or ask for less"));
  }
  if (limits.max_store_bytes > 0 &&
      held.store_bytes + held.to_come_bytes + cost.stored_bytes > limits.max_store_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "spec: its record may take ", Mib(cost.stored_bytes), " MiB in the store, which holds ", Mib(held.store_bytes),
        " MiB with ", Mib(held.to_come_bytes), " MiB to come from the running experiments, over its bound of ",
        Mib(limits.max_store_bytes), " MiB (--max-db-mb); delete finished experiments or ask for fewer evaluations"));
  }
  return absl::OkStatus();
}

}  // namespace coevo::api
