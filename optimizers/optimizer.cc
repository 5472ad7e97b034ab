#include "optimizers/optimizer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/ascii.h"

namespace coevo::opt {

absl::Status Budget::Validate() const {
  if (max_generations < 0) {
    return absl::InvalidArgumentError("budget.max_generations: must be >= 0 (0 = no limit)");
  }
  if (max_evaluations < 0) {
    return absl::InvalidArgumentError("budget.max_evaluations: must be >= 0 (0 = no limit)");
  }
  if (max_generations == 0 && max_evaluations == 0) {
    return absl::InvalidArgumentError(
        "budget: set max_generations or max_evaluations; a run needs an end");
  }
  return absl::OkStatus();
}

absl::Status RunShape::ValidateRunShape(const std::string& field) const {
  if (!seed.has_value()) return absl::InvalidArgumentError(field + ".seed: required");
  if (population == v1::POPULATION_UNSPECIFIED) return absl::InvalidArgumentError(field + ".population: unset");
  return budget.Validate();
}

void Summarize(const std::vector<double>& fitness, const std::vector<bool>& failed,
               GenerationStats* stats, double* best_so_far, bool* has_best_so_far) {
  stats->individuals = static_cast<int>(fitness.size());
  stats->failed = 0;
  int ok = 0;
  double best = 0;
  // Distances are bounded (eval::kMaxDistanceCm), but a fitness of any finite size must not make
  // a sum or a square overflow to infinity: values beyond 1e150 are summed scaled down by the
  // largest of them. Below that the scale is 1 and every figure is what the plain sums give.
  double largest = 0;
  for (std::size_t i = 0; i < fitness.size(); ++i) {
    if (!failed[i]) largest = std::max(largest, std::abs(fitness[i]));
  }
  const double scale = largest > 1e150 ? largest : 1.0;
  constexpr double kMax = std::numeric_limits<double>::max();
  double sum = 0;
  for (std::size_t i = 0; i < fitness.size(); ++i) {
    if (failed[i]) {
      ++stats->failed;
      continue;
    }
    best = ok == 0 ? fitness[i] : std::max(best, fitness[i]);
    sum += fitness[i] / scale;
    ++ok;
  }
  stats->best = best;
  stats->mean = ok > 0 ? std::clamp(scale * (sum / ok), -kMax, kMax) : 0.0;
  // Two passes, in index order, so that the figure is the same whatever the order of tells.
  double squares = 0;
  const double mean = stats->mean / scale;
  for (std::size_t i = 0; i < fitness.size(); ++i) {
    if (!failed[i]) squares += (fitness[i] / scale - mean) * (fitness[i] / scale - mean);
  }
  stats->stddev = ok > 0 ? std::min(scale * std::sqrt(squares / ok), kMax) : 0.0;
  if (ok > 0 && (!*has_best_so_far || best > *best_so_far)) {
    *best_so_far = best;
    *has_best_so_far = true;
  }
  stats->best_so_far = *has_best_so_far ? *best_so_far : 0.0;
}

v1::Candidate ToProto(const Candidate& candidate) {
  v1::Candidate out;
  out.set_id(candidate.id);
  out.set_generation(static_cast<std::uint32_t>(candidate.generation));
  out.set_index(static_cast<std::uint32_t>(candidate.index));
  *out.mutable_genome() = candidate.genome;
  return out;
}

Candidate FromProto(const v1::Candidate& candidate) {
  Candidate out;
  out.id = candidate.id();
  out.generation = static_cast<int>(candidate.generation());
  out.index = static_cast<int>(candidate.index());
  out.genome = candidate.genome();
  return out;
}

v1::GenerationStats ToProto(const GenerationStats& stats) {
  v1::GenerationStats out;
  out.set_population(stats.population);
  out.set_generation(static_cast<std::uint32_t>(stats.generation));
  out.set_evaluations(static_cast<std::uint64_t>(stats.evaluations));
  out.set_individuals(static_cast<std::uint32_t>(stats.individuals));
  out.set_failed(static_cast<std::uint32_t>(stats.failed));
  out.set_best(stats.best);
  out.set_mean(stats.mean);
  out.set_stddev(stats.stddev);
  out.set_best_so_far(stats.best_so_far);
  return out;
}

GenerationStats FromProto(const v1::GenerationStats& stats) {
  GenerationStats out;
  out.population = stats.population();
  out.generation = static_cast<int>(stats.generation());
  out.evaluations = static_cast<std::int64_t>(stats.evaluations());
  out.individuals = static_cast<int>(stats.individuals());
  out.failed = static_cast<int>(stats.failed());
  out.best = stats.best();
  out.mean = stats.mean();
  out.stddev = stats.stddev();
  out.best_so_far = stats.best_so_far();
  return out;
}

std::string StopReasonName(v1::StopReason reason) {
  std::string name = v1::StopReason_Name(reason);
  constexpr char kPrefix[] = "STOP_REASON_";
  if (name.rfind(kPrefix, 0) == 0) name = name.substr(sizeof(kPrefix) - 1);
  return absl::AsciiStrToLower(name);
}

std::string PopulationName(v1::Population population) {
  std::string name = v1::Population_Name(population);
  constexpr char kPrefix[] = "POPULATION_";
  if (name.rfind(kPrefix, 0) == 0) name = name.substr(sizeof(kPrefix) - 1);
  return absl::AsciiStrToLower(name);
}

absl::Status CheckTellIds(const std::vector<std::uint64_t>& ids, std::uint64_t first_id, std::size_t slots,
                          const char* noun, const std::function<bool(std::size_t)>& asked,
                          const std::function<bool(std::size_t)>& told) {
  std::vector<bool> seen(slots, false);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string where = absl::StrCat("results[", i, "].id: ", noun, " ", ids[i]);
    if (ids[i] < first_id) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, " is not pending: its generation is over, its result was told"));
    }
    const std::uint64_t j = ids[i] - first_id;
    if (j >= slots || !asked(j)) {
      return absl::InvalidArgumentError(absl::StrCat(where, " is unknown: never handed out"));
    }
    if (told(j)) return absl::InvalidArgumentError(absl::StrCat(where, " was already told"));
    if (seen[j]) return absl::InvalidArgumentError(absl::StrCat(where, " is repeated in this batch"));
    seen[j] = true;
  }
  return absl::OkStatus();
}

}  // namespace coevo::opt
