#include "cli/plotting.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "api/experiments/statistics.h"
#include "io/message_file.h"

namespace coevo::cli {
namespace {

// gnuplot's string quoting: single quotes, doubled inside.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// A tick label as a gnuplot string, its words wrapped into lines of about `width` characters, so
// that the long names of a study's arms do not run into each other under the boxes.
std::string WrappedTickLabel(const std::string& label, std::size_t width) {
  std::string out = "\"", line;
  auto escaped = [](const std::string& w) {
    std::string e;
    for (char c : w) {
      if (c == '"' || c == '\\') e += '\\';
      e += c;
    }
    return e;
  };
  for (absl::string_view word : absl::StrSplit(label, ' ', absl::SkipEmpty())) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += escaped(line) + "\\n";
      line.clear();
    }
    line += line.empty() ? std::string(word) : absl::StrCat(" ", word);
  }
  return out + escaped(line) + "\"";
}

// Runs gnuplot on what `write` puts in the script (data files go to the temporary directory it is
// given), writing `png` atomically.
absl::Status RunGnuplot(const std::string& png,
                        const std::function<absl::Status(const std::string& tmp, const std::string& partial,
                                                         std::ostringstream& script)>& write) {
  char tmpl[] = "/tmp/coevo-plot-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) return absl::InternalError("cannot create a temporary directory");
  const std::string tmp = tmpl;
  const std::string partial = io::TemporaryPathBeside(png);
  std::ostringstream script;
  absl::Status status = write(tmp, partial, script);
  const std::string script_path = tmp + "/plot.gp";
  if (status.ok()) status = io::WriteFileAtomically(script_path, script.str());
  if (status.ok()) {
    const int rc = std::system(absl::StrCat("gnuplot ", script_path, " 2>", tmp, "/gnuplot.err").c_str());
    if (rc != 0) {
      std::string err;
      (void)io::ReadFile(tmp + "/gnuplot.err", &err);
      status = absl::FailedPreconditionError(WIFEXITED(rc) && WEXITSTATUS(rc) == 127
                                                 ? "gnuplot not found: install Debian's gnuplot-nox"
                                                 : absl::StrCat("gnuplot failed: ", err));
    } else if (std::rename(partial.c_str(), png.c_str()) != 0) {
      status = absl::PermissionDeniedError(absl::StrCat(png, ": cannot write"));
    }
  }
  std::remove(partial.c_str());
  (void)std::system(absl::StrCat("rm -rf ", tmp).c_str());
  return status;
}

// noenhanced: names such as GN_CRS2_LM are text, not subscripts.
void Header(std::ostringstream& script, const std::string& partial, const PlotLabels& labels) {
  script << "set terminal pngcairo size 900,560 font 'sans,11' noenhanced\n"
         << "set output " << Quote(partial) << "\n"
         << "set title " << Quote(labels.title) << "\n"
         << "set xlabel " << Quote(labels.x) << "\nset ylabel " << Quote(labels.y) << "\n"
         << "set grid\nset yrange " << labels.y_range << "\n";
}

}  // namespace

absl::Status PlotLines(const std::vector<Series>& series, const PlotLabels& labels, const std::string& png) {
  return RunGnuplot(png, [&](const std::string& tmp, const std::string& partial, std::ostringstream& script) {
    Header(script, partial, labels);
    script << "set key left top reverse Left\nplot ";
    absl::Status status;
    std::string lines, bands;
    for (size_t i = 0; i < series.size() && status.ok(); ++i) {
      const Series& s = series[i];
      const bool band = !s.low.empty() && !s.high.empty();
      const int colour = s.colour > 0 ? s.colour : static_cast<int>(i % 8 + 1);
      const std::string data = absl::StrCat(tmp, "/series", i, ".dat");
      std::string text;
      for (size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
        absl::StrAppend(&text, s.x[k], " ", s.y[k]);
        if (band) absl::StrAppend(&text, " ", k < s.low.size() ? s.low[k] : s.y[k], " ", k < s.high.size() ? s.high[k] : s.y[k]);
        absl::StrAppend(&text, "\n");
      }
      status = io::WriteFileAtomically(data, text);
      // gnuplot cycles 8 colours: later series get a dash pattern of their own. A series of one
      // point (a run of one generation) has no line to draw: its point is drawn instead.
      const bool points = labels.points || std::min(s.x.size(), s.y.size()) == 1;
      absl::StrAppend(&lines, lines.empty() ? "" : ", ", Quote(data), " using 1:2 with ",
                      points ? "linespoints pointtype 7" : "lines", " linewidth 2 linecolor ", colour,
                      " dashtype ", i / 8 + 1, " title ", Quote(s.label));
      // Bands first, so that every line is drawn over them.
      if (band) {
        absl::StrAppend(&bands, Quote(data), " using 1:3:4 with filledcurves linecolor ", colour,
                        " fillstyle transparent solid 0.2 noborder notitle, ");
      }
    }
    script << bands << lines << "\n";
    return status;
  });
}

absl::Status PlotBoxes(const std::vector<BoxGroup>& groups, const PlotLabels& labels, const std::string& png) {
  return RunGnuplot(png, [&](const std::string& tmp, const std::string& partial, std::ostringstream& script) {
    Header(script, partial, labels);
    script << "set key off\nset grid noxtics\nset boxwidth 0.45\nset xrange [0.4:" << groups.size() + 0.6
           << "]\nset xtics (";
    int label_lines = 1;
    // About 820 pixels of plot for the groups, at most 10 pixels a character of the 11-point font: a
    // label's lines fit its group's share with room between neighbours (11 characters for 7 groups).
    const std::size_t width = std::clamp<std::size_t>(820 / std::max<std::size_t>(groups.size(), 1) / 10, 8, 24);
    for (size_t i = 0; i < groups.size(); ++i) {
      const std::string label = WrappedTickLabel(groups[i].label, width);
      int lines = 1;  // one more for each line break ("\\n" in the gnuplot string)
      for (std::size_t at = label.find("\\n"); at != std::string::npos; at = label.find("\\n", at + 2)) ++lines;
      label_lines = std::max(label_lines, lines);
      script << (i ? ", " : "") << label << " " << i + 1;
    }
    script << ")\n";
    // Room under the boxes for the wrapped labels, the axis label below them.
    if (label_lines > 1) script << "set bmargin " << label_lines + 3 << "\nset xlabel offset 0," << 1 - label_lines << "\n";
    std::string boxes, medians, points;
    for (size_t i = 0; i < groups.size(); ++i) {
      const std::vector<double>& v = groups[i].values;
      if (v.empty()) continue;
      const int colour = groups[i].colour > 0 ? groups[i].colour : static_cast<int>(i % 8 + 1);
      // x, first quartile, minimum, maximum, third quartile, median: candlesticks' columns.
      absl::StrAppend(&boxes, i + 1, " ", api::Quantile(v, 0.25), " ", *std::min_element(v.begin(), v.end()), " ",
                      *std::max_element(v.begin(), v.end()), " ", api::Quantile(v, 0.75), " ",
                      api::Quantile(v, 0.5), " ", colour, "\n");
      for (size_t k = 0; k < v.size(); ++k) {
        const double spread = v.size() > 1 ? -0.12 + 0.24 * k / (v.size() - 1) : 0.0;
        absl::StrAppend(&points, i + 1 + spread, " ", v[k], " ", colour, "\n");
      }
    }
    const std::string box_data = tmp + "/boxes.dat", point_data = tmp + "/points.dat";
    if (auto s = io::WriteFileAtomically(box_data, boxes); !s.ok()) return s;
    if (auto s = io::WriteFileAtomically(point_data, points); !s.ok()) return s;
    if (boxes.empty()) {  // nothing to draw: an empty frame rather than gnuplot's error
      script << "set yrange [0:1]\nplot 2 notitle\n";
      return absl::OkStatus();
    }
    script << "set style fill solid 0.25 border -1\n"
           << "plot " << Quote(box_data) << " using 1:2:3:4:5:7 with candlesticks linecolor variable linewidth 2 "
           << "whiskerbars 0.5, " << Quote(box_data) << " using 1:6:6:6:6:7 with candlesticks linecolor variable "
           << "linewidth 3, " << Quote(point_data) << " using 1:2:3 with points pointtype 7 pointsize 1.1 "
           << "linecolor variable\n";
    return absl::OkStatus();
  });
}

}  // namespace coevo::cli
