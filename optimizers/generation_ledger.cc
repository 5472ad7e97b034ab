#include "optimizers/generation_ledger.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace coevo::opt {

void GenerationLedger::StartGeneration(int generation, std::size_t previous_size) {
  first_id_ += previous_size;
  generation_ = generation;
  first_evaluation_ = evaluations_;
}

void GenerationLedger::Restart() {
  generation_ = 0;
  first_id_ = 1;
}

int GenerationLedger::Askable(std::size_t size) const {
  const auto all = static_cast<std::int64_t>(size);
  if (budget_.max_evaluations <= 0) return static_cast<int>(all);
  return static_cast<int>(std::clamp<std::int64_t>(budget_.max_evaluations - first_evaluation_, 0, all));
}

absl::Status GenerationLedger::CheckTellsAccepted(const char* who, const char* what) const {
  if (!ever_asked_) {
    return absl::FailedPreconditionError(absl::StrCat("tell before any ask: no ", what, " has been handed out"));
  }
  if (!running()) {
    return absl::FailedPreconditionError(
        absl::StrCat(who, " has stopped (", StopReasonName(stop_reason_), "); it takes no more results"));
  }
  return absl::OkStatus();
}

absl::Status GenerationLedger::CheckTellBatch(const std::vector<Told>& batch, std::size_t slots, const TellNames& names,
                                              const std::function<bool(std::size_t)>& asked,
                                              const std::function<bool(std::size_t)>& told) const {
  if (absl::Status s = CheckTellsAccepted(names.who, names.what); !s.ok()) return s;
  std::vector<std::uint64_t> ids;
  for (const Told& t : batch) ids.push_back(t.id);
  if (auto s = CheckTellIds(ids, first_id_, slots, names.what, asked, told); !s.ok()) return s;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (!batch[i].failed && !std::isfinite(batch[i].value)) {
      return absl::InvalidArgumentError(absl::StrCat("results[", i, "].", names.value_field, ": ", batch[i].value,
                                                     " is not finite; tell a failed evaluation with failed = true"));
    }
  }
  return absl::OkStatus();
}

std::string GenerationLedger::EvaluationBudgetMessage() const {
  return absl::StrCat(evaluations_, " evaluations, the budget");
}

std::string GenerationLedger::GenerationBudgetMessage() const {
  return absl::StrCat(generation_ + 1, " generations, the budget");
}

bool GenerationLedger::Stop(v1::StopReason reason, std::string message) {
  if (!running()) return false;
  stop_reason_ = reason;
  stop_message_ = std::move(message);
  return true;
}

void GenerationLedger::Record(v1::Population population, int track, const std::vector<double>& fitness,
                              const std::vector<bool>& failed) {
  if (fitness.empty()) return;
  GenerationStats stats;
  stats.population = population;
  stats.generation = generation_;
  stats.evaluations = evaluations_;
  Summarize(fitness, failed, &stats, &best_so_far_[track], &has_best_so_far_[track]);
  history_.push_back(stats);
}

}  // namespace coevo::opt
