#include "cli/plotting.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "io/message_file.h"

namespace coevo::cli {
namespace {

// gnuplot's string quoting: single quotes, doubled inside.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

absl::Status PlotLines(const std::vector<Series>& series, const PlotLabels& labels, const std::string& png) {
  char tmpl[] = "/tmp/coevo-plot-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) return absl::InternalError("cannot create a temporary directory");
  const std::string tmp = tmpl;
  const std::string partial = png + ".tmp";
  std::ostringstream script;
  // noenhanced: names such as GN_CRS2_LM are text, not subscripts.
  script << "set terminal pngcairo size 900,560 font 'sans,11' noenhanced\n"
         << "set output " << Quote(partial) << "\n"
         << "set title " << Quote(labels.title) << "\n"
         << "set xlabel " << Quote(labels.x) << "\nset ylabel " << Quote(labels.y) << "\n"
         << "set grid\nset key left top reverse Left\nset yrange " << labels.y_range << "\nplot ";
  absl::Status status;
  for (size_t i = 0; i < series.size() && status.ok(); ++i) {
    const std::string data = absl::StrCat(tmp, "/series", i, ".dat");
    std::string text;
    for (size_t k = 0; k < series[i].x.size() && k < series[i].y.size(); ++k) {
      absl::StrAppend(&text, series[i].x[k], " ", series[i].y[k], "\n");
    }
    status = io::WriteFileAtomically(data, text);
    // gnuplot cycles 8 colours: later series get a dash pattern of their own.
    script << (i ? ", " : "") << Quote(data) << " using 1:2 with " << (labels.points ? "linespoints pointtype 7" : "lines")
           << " linewidth 2 linecolor " << (i % 8 + 1)
           << " dashtype " << (i / 8 + 1) << " title " << Quote(series[i].label);
  }
  script << "\n";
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

}  // namespace coevo::cli
