#include "api/study/run_files.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "api/experiments/local_run.h"
#include "io/finite.h"
#include "io/message_file.h"
#include "io/history_csv.h"

namespace coevo::study {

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
  // JSON reads "NaN" into a double: a number that would sort nowhere must not reach a median or a rank.
  if (auto s = io::CheckFinite(curve.summary, dir + "/summary.json"); !s.ok()) return s;
  const auto& s = curve.summary;
  curve.label = absl::StrCat(s.mode(), " ", s.controller_optimizer(), " ", s.robot(), " seed ", s.seed());
  const std::string path = dir + "/history.csv";
  auto rows = io::ParseHistoryCsv(history_csv, path);
  if (!rows.ok()) return rows.status();
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const v1::GenerationStats& r = (*rows)[i];
    const std::size_t generation = r.generation();
    // Generations follow each other from 0, a row or two each: a row's generation is at most one
    // more than the last one seen (a number from nowhere would size the curve by it).
    if (generation > curve.best.size()) {
      // Its line: rows follow the header one a line (coevo writes no blank line).
      return absl::InvalidArgumentError(absl::StrCat(path, ": line ", i + 2, ": generation ", generation,
                                                     " follows generation ",
                                                     static_cast<long long>(curve.best.size()) - 1));
    }
    if (generation == curve.best.size()) {
      curve.best.push_back(0.0);
      curve.best_so_far.push_back(0.0);
      curve.evaluations.push_back(0);
    }
    curve.best[generation] = std::max(curve.best[generation], r.best());
    curve.best_so_far[generation] = std::max(curve.best_so_far[generation], r.best_so_far());
    curve.evaluations[generation] =
        std::max(curve.evaluations[generation], static_cast<long long>(r.evaluations()));
  }
  if (curve.best.empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no generation completed"));
  return curve;
}

}  // namespace coevo::study
