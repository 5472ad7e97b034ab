// `coevo plot RUN_DIR...`: the best distance per generation, a line per run, as in the paper's
// Fig. 6c, drawn by gnuplot (Debian's gnuplot-nox) into a PNG.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/plotting.h"
#include "api/study/run_files.h"

namespace coevo::cli {
namespace {

struct PlotFlags {
  std::vector<std::string> runs;
  std::string out;
  std::string title;
  bool so_far = false;
};

int RunPlot(const PlotFlags& flags) {
  std::vector<Series> series;
  for (const auto& dir : flags.runs) {
    auto curve = study::ReadRunCurve(dir);
    if (!curve.ok()) return ReportError(curve.status());
    Series line{curve->label, {}, flags.so_far ? curve->best_so_far : curve->best, {}, {}};
    for (size_t g = 0; g < line.y.size(); ++g) line.x.push_back(static_cast<double>(g));
    series.push_back(std::move(line));
  }
  const std::string out = flags.out.empty() ? flags.runs.front() + "/fitness.png" : flags.out;
  PlotLabels labels;
  labels.title = flags.title.empty() ? (flags.so_far ? "Best distance so far" : "Distance covered by the best individual")
                                     : flags.title;
  if (auto s = PlotLines(series, labels, out); !s.ok()) return ReportError(s);
  std::printf("%s\n", out.c_str());
  return kExitOk;
}

}  // namespace

void RegisterPlot(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<PlotFlags>();
  auto* cmd = app.add_subcommand("plot", "Plot the best distance per generation of run directories (PNG)");
  cmd->add_option("RUN_DIR", flags->runs, "Run directories (from `coevo run --out`), one or more")->required();
  cmd->add_option("--out", flags->out, "PNG to write (default RUN_DIR/fitness.png of the first run)");
  cmd->add_option("--title", flags->title, "Plot title");
  cmd->add_flag("--so-far", flags->so_far, "Plot the best so far instead of each generation's best");
  cmd->callback([flags, exit_code] { *exit_code = RunPlot(*flags); });
}

}  // namespace coevo::cli
