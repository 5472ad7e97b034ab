// Line plots through gnuplot (Debian's gnuplot-nox), written atomically to a PNG.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace coevo::cli {

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
};

struct PlotLabels {
  std::string title;
  std::string x = "generation";
  std::string y = "distance (cm)";
  std::string y_range = "[0:*]";  // gnuplot's syntax
  bool points = false;            // mark every point, not only the lines between them
};

// FAILED_PRECONDITION when gnuplot is missing or fails; nothing is left at `png` then.
absl::Status PlotLines(const std::vector<Series>& series, const PlotLabels& labels, const std::string& png);

}  // namespace coevo::cli
