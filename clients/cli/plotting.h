// Line plots (with optional bands) and box plots through gnuplot (Debian's gnuplot-nox), written
// atomically to a PNG.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace coevo::cli {

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  // A band from low to high around the line (an interquartile range), shaded in the line's
  // colour; none when empty.
  std::vector<double> low;
  std::vector<double> high;
  int colour = 0;  // gnuplot's line colour 1..8, to match a box's; 0: by the series' position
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

// One box per group: the box from the first to the third quartile (type 7, as the study tables),
// a bar at the median, whiskers to the smallest and largest values, and every value as a point
// (spread sideways by its order in `values`, so that equal values stay visible). `labels.x` names
// the axis under the groups; `labels.points` is ignored. Same errors as PlotLines.
struct BoxGroup {
  std::string label;
  std::vector<double> values;
  int colour = 0;  // gnuplot's line colour 1..8, to match a curve's; 0: by the group's position
};
absl::Status PlotBoxes(const std::vector<BoxGroup>& groups, const PlotLabels& labels, const std::string& png);

}  // namespace coevo::cli
