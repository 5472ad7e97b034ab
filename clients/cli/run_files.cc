#include "cli/run_files.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "api/local_run.h"
#include "io/message_file.h"

namespace coevo::cli {

absl::StatusOr<RunCurve> ReadRunCurve(const std::string& dir) {
  std::string summary, csv;
  if (auto s = io::ReadFile(dir + "/summary.json", &summary); !s.ok()) {
    return absl::NotFoundError(absl::StrCat(dir, ": not a run directory with results (", s.message(), ")"));
  }
  if (auto s = io::ReadFile(dir + "/history.csv", &csv); !s.ok()) return s;
  return ParseRunCurve(dir, summary, csv);
}

absl::StatusOr<RunCurve> ParseRunCurve(const std::string& dir, const std::string& summary_json,
                                       const std::string& history_csv) {
  RunCurve curve;
  curve.dir = dir;
  if (auto s = io::ParseMessage(summary_json, io::FileFormat::kJson, dir + "/summary.json", &curve.summary);
      !s.ok()) {
    return absl::NotFoundError(absl::StrCat(dir, ": not a run directory with results (", s.message(), ")"));
  }
  const auto& s = curve.summary;
  curve.label = absl::StrCat(s.mode(), " ", s.controller_optimizer(), " ", s.robot(), " seed ", s.seed());
  const std::string path = dir + "/history.csv";
  std::vector<std::string> lines = absl::StrSplit(history_csv, '\n', absl::SkipEmpty());
  if (lines.empty() || lines[0] != api::kHistoryCsvHeader) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a coevo history (header)"));
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f = absl::StrSplit(lines[i], ',');
    int generation = 0;
    long long evaluations = 0;
    double best = 0, best_so_far = 0;
    if (f.size() != 9 || !absl::SimpleAtoi(f[1], &generation) || !absl::SimpleAtoi(f[2], &evaluations) ||
        !absl::SimpleAtod(f[5], &best) || !absl::SimpleAtod(f[8], &best_so_far) || generation < 0 ||
        !std::isfinite(best) || !std::isfinite(best_so_far)) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": line ", i + 1, " is not a history row"));
    }
    // Generations follow each other from 0, a row or two each: a row's generation is at most one
    // more than the last one seen (a number from nowhere would size the curve by it).
    if (static_cast<size_t>(generation) > curve.best.size()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": line ", i + 1, ": generation ", generation,
                                                     " follows generation ",
                                                     static_cast<long long>(curve.best.size()) - 1));
    }
    if (static_cast<size_t>(generation) == curve.best.size()) {
      curve.best.push_back(0.0);
      curve.best_so_far.push_back(0.0);
      curve.evaluations.push_back(0);
    }
    curve.best[generation] = std::max(curve.best[generation], best);
    curve.best_so_far[generation] = std::max(curve.best_so_far[generation], best_so_far);
    curve.evaluations[generation] = std::max(curve.evaluations[generation], evaluations);
  }
  if (curve.best.empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no generation completed"));
  return curve;
}

}  // namespace coevo::cli
