#include "io/history_csv.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace coevo::io {
namespace {

const char* PopulationName(v1::Population p) {
  return p == v1::POPULATION_CONFIGURATION ? "configuration" : "controllers";
}

}  // namespace

std::string HistoryCsv(const std::vector<v1::GenerationStats>& rows) {
  std::string out = absl::StrCat(kHistoryCsvHeader, "\n");
  char line[512];
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%s,%u,%llu,%u,%u,%.9g,%.9g,%.9g,%.9g\n", PopulationName(r.population()),
                  r.generation(), static_cast<unsigned long long>(r.evaluations()), r.individuals(), r.failed(),
                  r.best(), r.mean(), r.stddev(), r.best_so_far());
    out += line;
  }
  return out;
}

absl::StatusOr<std::vector<v1::GenerationStats>> ParseHistoryCsv(const std::string& text, const std::string& origin) {
  std::vector<v1::GenerationStats> rows;
  std::vector<absl::string_view> lines = absl::StrSplit(text, '\n');
  if (lines.empty() || absl::StripTrailingAsciiWhitespace(lines[0]) != kHistoryCsvHeader) {
    return absl::InvalidArgumentError(absl::StrCat(origin, ": line 1: not the header \"", kHistoryCsvHeader, "\""));
  }
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const absl::string_view line = absl::StripTrailingAsciiWhitespace(lines[i]);
    if (line.empty()) continue;
    const std::vector<absl::string_view> f = absl::StrSplit(line, ',');
    const std::string where = absl::StrCat(origin, ": line ", i + 1);
    if (f.size() != 9) return absl::InvalidArgumentError(absl::StrCat(where, ": ", f.size(), " fields, not 9"));
    v1::GenerationStats r;
    if (f[0] == "configuration") {
      r.set_population(v1::POPULATION_CONFIGURATION);
    } else if (f[0] == "controllers") {
      r.set_population(v1::POPULATION_CONTROLLERS);
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": population \"", f[0], "\" is neither configuration nor controllers"));
    }
    std::uint32_t generation, individuals, failed;
    std::uint64_t evaluations;
    auto bad = [&](const char* field, absl::string_view value) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": ", field, " \"", value, "\""));
    };
    if (!absl::SimpleAtoi(f[1], &generation)) return bad("generation", f[1]);
    if (!absl::SimpleAtoi(f[2], &evaluations)) return bad("evaluations", f[2]);
    if (!absl::SimpleAtoi(f[3], &individuals)) return bad("individuals", f[3]);
    if (!absl::SimpleAtoi(f[4], &failed)) return bad("failed", f[4]);
    double best, mean, stddev, best_so_far;
    const std::pair<const char*, double*> numbers[] = {
        {"best", &best}, {"mean", &mean}, {"stddev", &stddev}, {"best_so_far", &best_so_far}};
    for (int k = 0; k < 4; ++k) {
      if (!absl::SimpleAtod(f[5 + k], numbers[k].second) || !std::isfinite(*numbers[k].second)) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": ", numbers[k].first, " \"", f[5 + k], "\" is not a finite number"));
      }
    }
    r.set_generation(generation);
    r.set_evaluations(evaluations);
    r.set_individuals(individuals);
    r.set_failed(failed);
    r.set_best(best);
    r.set_mean(mean);
    r.set_stddev(stddev);
    r.set_best_so_far(best_so_far);
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace coevo::io
