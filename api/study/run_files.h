// Reading run directories back (coevo plot, the studies of api/study, coevo compare).
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"

namespace coevo::study {

// The best distance per generation over both populations, from history.csv.
struct RunCurve {
  std::string dir;
  std::string label;  // "<mode> <optimizer> <robot> seed <seed>" from summary.json
  std::vector<double> best;         // per generation
  std::vector<double> best_so_far;  // per generation
  std::vector<long long> evaluations;  // evaluations at the end of each generation
  v1::RunSummary summary;
};

// NOT_FOUND or INVALID_ARGUMENT naming the file when the directory holds no complete results.
absl::StatusOr<RunCurve> ReadRunCurve(const std::string& dir);
// The same from the files' contents: `summary_json` (summary.json) and `history_csv`
// (history.csv) of the run directory `dir`, which the messages name.
absl::StatusOr<RunCurve> ParseRunCurve(const std::string& dir, const std::string& summary_json,
                                       const std::string& history_csv);

}  // namespace coevo::study
