// history.csv, the generation rows of a run (a row per generation and population), written by
// `coevo run`, `paper` and `compare` and by the dashboard's downloads, read back by the dashboard:
//
//   population,generation,evaluations,individuals,failed,best,mean,stddev,best_so_far
//   configuration,0,12,6,0,3.21000004,1.5,0.75,3.21000004
//
// population is "configuration" or "controllers"; the four distances (cm) are printed with %.9g.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/optimizer.pb.h"

namespace coevo::io {

inline constexpr char kHistoryCsvHeader[] =
    "population,generation,evaluations,individuals,failed,best,mean,stddev,best_so_far";

// The file's text: the header, then one line per row.
std::string HistoryCsv(const std::vector<v1::GenerationStats>& rows);

// The rows of a history.csv's text; `origin` names it in errors, which name the line and field.
// A header other than kHistoryCsvHeader, a line of another number of fields, an unknown
// population, a count that is not a whole number and a distance that is not finite are refused.
absl::StatusOr<std::vector<v1::GenerationStats>> ParseHistoryCsv(const std::string& text, const std::string& origin);

}  // namespace coevo::io
