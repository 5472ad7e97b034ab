// `coevo replay`, `coevo report` and `coevo snapshot`: pages that open from disk (three.js and
// the viewer inlined, see replay_page.h) and still pictures of them through headless Chromium.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "api/experiments/experiment_spec.h"
#include "api/experiments/local_run.h"
#include "cli/commands.h"
#include "cli/replay_page.h"
#include "cli/viz_assets.h"
#include "io/message_file.h"
#include "sim/params.h"
#include "io/history_csv.h"

namespace coevo::cli {
namespace {

// What to show: one trajectory of a file, or a run's best pair re-simulated.
struct Source {
  std::string trajectory_file;
  int index = 0;
  std::string run_dir;
};

void AddSourceOptions(CLI::App* cmd, Source* source) {
  cmd->add_option("--trajectory", source->trajectory_file,
                  "Trajectory file from `coevo evaluate --trajectory` (one JSON Trajectory per line)");
  cmd->add_option("--index", source->index, "Which trajectory of the file (0 = the first line)")
      ->capture_default_str();
  cmd->add_option("--run", source->run_dir, "Run directory (from `coevo run --out`): its best pair, re-simulated");
}

struct Loaded {
  v1::Trajectory trajectory;
  std::string title;
  std::string default_stem;  // the default output path without its extension
  std::optional<v1::Trajectory> before;  // --run only: the base robot before the motion sequence
};

absl::StatusOr<Loaded> Load(const Source& source) {
  if (source.trajectory_file.empty() == source.run_dir.empty()) {
    return absl::InvalidArgumentError("--trajectory FILE or --run DIR: give one");
  }
  Loaded out;
  if (!source.run_dir.empty()) {
    auto run = ReplayRun(source.run_dir);
    if (!run.ok()) return run.status();
    out.trajectory = std::move(run->trajectory);
    out.before = std::move(run->before);
    out.title = absl::StrFormat("%s %s seed %d: best pair, generation %d, %.2f cm", run->summary.robot(),
                                run->summary.mode(), run->summary.seed(), run->best.generation(),
                                run->best.evaluation().distance_cm());
    out.default_stem = source.run_dir + "/replay";
    return out;
  }
  auto all = ReadTrajectories(source.trajectory_file);
  if (!all.ok()) return all.status();
  if (source.index < 0 || source.index >= static_cast<int>(all->size())) {
    return absl::InvalidArgumentError(absl::StrCat("--index ", source.index, ": ", source.trajectory_file, " has ",
                                                   all->size(), " trajectories (0..", all->size() - 1, ")"));
  }
  out.trajectory = std::move((*all)[source.index]);
  const auto& t = out.trajectory;
  out.title = absl::StrFormat("%s: trajectory %d, %.2f cm", t.configuration().name().empty() ? "robot" : t.configuration().name(),
                              source.index, t.evaluation().distance_cm());
  std::string stem = source.trajectory_file;
  if (auto dot = stem.rfind('.'); dot != std::string::npos && stem.find('/', dot) == std::string::npos) {
    stem.resize(dot);
  }
  out.default_stem = source.index == 0 ? stem : absl::StrCat(stem, "-", source.index);
  return out;
}

// ---------------------------------------------------------------------------------------------
// replay

struct ReplayFlags {
  Source source;
  std::string out;
  bool shared_three = false;
};

constexpr char kSharedThreeHelp[] =
    "Take three.js from coevo-three.js beside the page (written once per directory) instead of inlining it: "
    "pages written into one directory share one copy";

ThreeJs ThreeFor(bool shared) { return shared ? ThreeJs::kShared : ThreeJs::kInline; }

int RunReplayCommand(const ReplayFlags& flags) {
  if (auto s = ViewerAvailable(); !s.ok()) return ReportError(s);
  auto loaded = Load(flags.source);
  if (!loaded.ok()) return ReportError(loaded.status());
  const std::string out = flags.out.empty() ? loaded->default_stem + ".html" : flags.out;
  if (flags.shared_three) {
    if (auto s = WriteSharedThree(out); !s.ok()) return ReportError(s);
  }
  if (auto s = io::WriteFileAtomically(out, ReplayPage(loaded->trajectory, loaded->title, ThreeFor(flags.shared_three)));
      !s.ok()) {
    return ReportError(s);
  }
  std::printf("%s\n", out.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// snapshot

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out.push_back(c);
    }
  }
  return out + "'";
}

// Chromium: $COEVO_CHROMIUM, else the first of chromium / chromium-browser on PATH.
absl::StatusOr<std::string> FindChromium() {
  if (const char* env = std::getenv("COEVO_CHROMIUM"); env != nullptr && *env != '\0') return std::string(env);
  const char* path = std::getenv("PATH");
  for (const std::string name : {"chromium", "chromium-browser"}) {
    for (absl::string_view dir : absl::StrSplit(path ? path : "/usr/bin:/bin", ':')) {
      const std::string candidate = absl::StrCat(dir, "/", name);
      if (access(candidate.c_str(), X_OK) == 0) return candidate;
    }
  }
  return absl::FailedPreconditionError(
      "coevo snapshot needs Chromium: apt-get install chromium (or set COEVO_CHROMIUM)");
}

// A temporary directory removed when this goes out of scope.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = absl::StrCat(base && *base ? base : "/tmp", "/coevo-snapshot-XXXXXX");
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempDir() {
    if (!path_.empty()) std::system(("rm -rf " + ShellQuote(path_)).c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct SnapshotFlags {
  Source source;
  std::string step = "end";
  std::string out;
  std::string size = "1000x700";
};

// Renders `page` (written into a temporary directory) at `hash` into a PNG's bytes.
absl::StatusOr<std::string> Screenshot(const std::string& page, const std::string& hash, int width, int height) {
  auto chromium = FindChromium();
  if (!chromium.ok()) return chromium.status();
  TempDir tmp;
  if (tmp.path().empty()) return absl::InternalError("cannot create a temporary directory");
  const std::string html = tmp.path() + "/page.html", png = tmp.path() + "/shot.png", log = tmp.path() + "/chromium.log";
  if (auto s = io::WriteFileAtomically(html, page); !s.ok()) return s;
  const std::string command = absl::StrCat(
      ShellQuote(*chromium),
      " --headless --no-sandbox --disable-gpu --use-angle=swiftshader --enable-unsafe-swiftshader"
      " --disable-quic --no-first-run --disable-background-networking --disable-component-update --disable-sync"
      " --disable-extensions --hide-scrollbars --mute-audio --virtual-time-budget=20000",
      " --user-data-dir=", ShellQuote(tmp.path() + "/profile"), " --window-size=", width, ",", height,
      " --screenshot=", ShellQuote(png), " ", ShellQuote("file://" + html + "#" + hash), " >", ShellQuote(log),
      " 2>&1 </dev/null");
  const int rc = std::system(command.c_str());
  std::string bytes;
  if (rc != 0 || !io::ReadFile(png, &bytes).ok() || bytes.size() < 8 || bytes.compare(1, 3, "PNG") != 0) {
    std::string text;
    (void)io::ReadFile(log, &text);
    if (text.size() > 2000) text = "..." + text.substr(text.size() - 2000);
    return absl::InternalError(absl::StrCat("headless Chromium made no picture (exit ", rc, "): ", text));
  }
  return bytes;
}

int RunSnapshot(const SnapshotFlags& flags) {
  if (auto s = ViewerAvailable(); !s.ok()) return ReportError(s);
  int width = 0, height = 0;
  std::vector<std::string> wh = absl::StrSplit(flags.size, 'x');
  if (wh.size() != 2 || !absl::SimpleAtoi(wh[0], &width) || !absl::SimpleAtoi(wh[1], &height) || width < 64 ||
      height < 64 || width > 8000 || height > 8000) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat("--size ", flags.size, ": WIDTHxHEIGHT, 64..8000 each")));
  }
  auto loaded = Load(flags.source);
  if (!loaded.ok()) return ReportError(loaded.status());
  absl::StatusOr<std::string> png;
  std::string out = flags.out;
  if (flags.step == "before") {
    // The base configuration, before the motion sequence: only a run directory knows it.
    if (!loaded->before) {
      return ReportError(absl::InvalidArgumentError(
          "--step before: needs --run DIR (a trajectory file holds only the configuration after the motion sequence)"));
    }
    if (out.empty()) out = loaded->default_stem + "-before.png";
    png = Screenshot(ReplayPage(*loaded->before, loaded->title + " (before the motion sequence)"), "step=0&still",
                     width, height);
  } else {
    auto frame = FrameForStep(loaded->trajectory, flags.step);
    if (!frame.ok()) return ReportError(frame.status());
    const int step = static_cast<int>(loaded->trajectory.frames(*frame).step());
    if (out.empty()) out = absl::StrCat(loaded->default_stem, "-step", step, ".png");
    png = Screenshot(ReplayPage(loaded->trajectory, loaded->title), absl::StrCat("step=", step, "&still"), width,
                     height);
  }
  if (!png.ok()) return ReportError(png.status());
  if (auto s = io::WriteFileAtomically(out, *png); !s.ok()) return ReportError(s);
  std::printf("%s\n", out.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// report

absl::StatusOr<std::vector<v1::GenerationStats>> ReadHistory(const std::string& dir) {
  const std::string path = dir + "/history.csv";
  std::string csv;
  if (auto s = io::ReadFile(path, &csv); !s.ok()) {
    return absl::NotFoundError(absl::StrCat(dir, ": not a run directory with results (", s.message(), ")"));
  }
  auto rows = io::ParseHistoryCsv(csv, path);
  if (rows.ok() && rows->empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no generation completed"));
  return rows;
}

double NiceStep(double span, int ticks) {
  const double raw = span / std::max(ticks, 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * p) return m * p;
  }
  return 10 * p;
}

// The fitness curves as an inline SVG: each population's best and mean per generation, and the
// best so far.
std::string CurvesSvg(const std::vector<v1::GenerationStats>& rows) {
  std::map<std::string, std::vector<std::pair<int, double>>> best, mean;
  std::map<int, double> so_far;
  int max_gen = 0;
  double max_y = 1e-9;
  for (const auto& r : rows) {
    const std::string population = r.population() == v1::POPULATION_CONFIGURATION ? "configuration" : "controllers";
    const int generation = static_cast<int>(r.generation());
    best[population].push_back({generation, r.best()});
    mean[population].push_back({generation, r.mean()});
    so_far[generation] = std::max(so_far[generation], r.best_so_far());
    max_gen = std::max(max_gen, generation);
    max_y = std::max({max_y, r.best(), r.mean(), r.best_so_far()});
  }
  const int W = 860, H = 340, L = 60, R = 190, T = 20, B = 44;
  const double ystep = NiceStep(max_y, 5);
  const double ymax = std::ceil(max_y / ystep) * ystep;
  const double xmax = std::max(max_gen, 1);
  auto X = [&](double g) { return L + (W - L - R) * g / xmax; };
  auto Y = [&](double y) { return T + (H - T - B) * (1 - y / ymax); };
  std::string svg = absl::StrFormat(
      "<svg class=\"curves\" id=\"fitness-curves\" xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
      "viewBox=\"0 0 %d %d\" role=\"img\" aria-label=\"fitness curves\">\n",
      W, H, W, H);
  for (double y = 0; y <= ymax + 1e-9; y += ystep) {
    svg += absl::StrFormat("<line x1=\"%d\" x2=\"%d\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#e6e8ec\"/>"
                           "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                           L, W - R, Y(y), Y(y), L - 6, Y(y) + 4, y);
  }
  const double xstep = std::max(1.0, NiceStep(xmax, 8));
  for (double g = 0; g <= xmax + 1e-9; g += xstep) {
    svg += absl::StrFormat("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%d\" y2=\"%d\" stroke=\"#c9ccd3\"/>"
                           "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%g</text>\n",
                           X(g), X(g), H - B, H - B + 5, X(g), H - B + 18, g);
  }
  svg += absl::StrFormat("<line x1=\"%d\" x2=\"%d\" y1=\"%d\" y2=\"%d\" stroke=\"#7d8391\"/>", L, W - R, H - B, H - B);
  svg += absl::StrFormat("<line x1=\"%d\" x2=\"%d\" y1=\"%d\" y2=\"%d\" stroke=\"#7d8391\"/>\n", L, L, T, H - B);
  svg += absl::StrFormat("<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">generation</text>\n", (L + W - R) / 2, H - 8);
  svg += absl::StrFormat("<text x=\"14\" y=\"%d\" transform=\"rotate(-90 14 %d)\" text-anchor=\"middle\">distance (cm)</text>\n",
                         (T + H - B) / 2, (T + H - B) / 2);
  auto polyline = [&](const std::vector<std::pair<int, double>>& pts, const std::string& color, double width,
                      const std::string& dash, const std::string& name) {
    std::string p;
    for (auto [g, y] : pts) p += absl::StrFormat("%.1f,%.1f ", X(g), Y(y));
    if (pts.size() == 1) p += absl::StrFormat("%.1f,%.1f ", X(pts[0].first) + 2, Y(pts[0].second));
    return absl::StrFormat("<polyline class=\"series\" data-name=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"%g\"%s "
                           "points=\"%s\"/>\n",
                           name, color, width, dash.empty() ? "" : " stroke-dasharray=\"" + dash + "\"", p);
  };
  const std::vector<std::string> colors = {"#2f6fdf", "#e0871b", "#2a9d5c", "#b44fc2"};
  std::vector<std::pair<std::string, std::string>> legend;  // label, style
  // The best so far underneath, wide and light: a population's best often runs along it.
  std::vector<std::pair<int, double>> sf(so_far.begin(), so_far.end());
  svg += polyline(sf, "#c3c7cf", 6, "", "best so far");
  legend.push_back({"best so far", "#c3c7cf|"});
  int k = 0;
  for (const auto& [population, pts] : best) {
    const std::string& c = colors[k++ % colors.size()];
    svg += polyline(mean[population], c, 1.2, "4 3", population + " mean");
    svg += polyline(pts, c, 2, "", population + " best");
    legend.push_back({population + " best", c + "|"});
    legend.push_back({population + " mean", c + "|4 3"});
  }
  for (size_t i = 0; i < legend.size(); ++i) {
    std::vector<std::string> style = absl::StrSplit(legend[i].second, '|');
    const int y = T + 10 + static_cast<int>(i) * 20;
    svg += absl::StrFormat("<line x1=\"%d\" x2=\"%d\" y1=\"%d\" y2=\"%d\" stroke=\"%s\" stroke-width=\"%d\"%s/>"
                           "<text x=\"%d\" y=\"%d\">%s</text>\n",
                           W - R + 16, W - R + 44, y, y, style[0], i == 0 ? 6 : 2,
                           style[1].empty() ? "" : " stroke-dasharray=\"" + style[1] + "\"", W - R + 50, y + 4,
                           HtmlEscape(legend[i].first));
  }
  return svg + "</svg>\n";
}

std::string Row(const std::string& name, const std::string& value) {
  return "<tr><th>" + HtmlEscape(name) + "</th><td>" + value + "</td></tr>\n";
}

std::string ActionText(const v1::Action& a) {
  const std::string where = a.connector() == 0 ? absl::StrCat("module ", a.module(), " internal joint")
                                               : absl::StrCat("module ", a.module(), " face ", a.connector());
  switch (a.code()) {
    case v1::Action::ROTATE: return absl::StrFormat("rotate %s to %.1f&deg;", where, a.angle_deg());
    case v1::Action::CONNECT: return "connect " + where;
    case v1::Action::DISCONNECT: return "disconnect " + where;
    default: return "unknown action on " + where;
  }
}

std::string ConfigurationHtml(const v1::Configuration& c) {
  std::string out = absl::StrCat("<p>", c.modules_size(), " modules, ", c.connections_size(), " connections</p>\n");
  out += "<table class=\"grid\"><tr><th>module</th><th>face</th><th>module</th><th>face</th><th>twist</th></tr>\n";
  for (const auto& e : c.connections()) {
    out += absl::StrCat("<tr><td class=\"num\">", e.module_a(), "</td><td class=\"num\">", e.face_a(),
                        "</td><td class=\"num\">", e.module_b(), "</td><td class=\"num\">", e.face_b(),
                        "</td><td class=\"num\">", e.orientation() * 90, "&deg;</td></tr>\n");
  }
  out += "</table>\n<table class=\"grid\"><tr><th>module</th><th>joint angles (connector: degrees; others 0)</th></tr>\n";
  for (int m = 0; m < c.modules_size(); ++m) {
    std::vector<std::string> angles;
    const auto& j = c.modules(m).joint_deg();
    for (int k = 0; k < j.size(); ++k) {
      if (j[k] != 0) angles.push_back(absl::StrFormat("%s: %.1f", k == 0 ? "internal" : absl::StrCat("face ", k), j[k]));
    }
    out += absl::StrCat("<tr><td class=\"num\">", m, "</td><td>", angles.empty() ? "&ndash;" : absl::StrJoin(angles, ", "),
                        "</td></tr>\n");
  }
  return out + "</table>\n";
}

std::string ParamsTable(const v1::SimulationParams& p) {
  // Every field of the resolved params, as protobuf names them.
  std::string out = "<table class=\"grid\">\n";
  const auto* d = p.GetDescriptor();
  const auto* refl = p.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    std::string value;
    switch (f->cpp_type()) {
      case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE: value = absl::StrFormat("%g", refl->GetDouble(p, f)); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_UINT32: value = absl::StrCat(refl->GetUInt32(p, f)); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_BOOL: value = refl->GetBool(p, f) ? "true" : "false"; break;
      default: value = "?";
    }
    out += "<tr><th>" + f->name() + "</th><td class=\"num\">" + value + "</td></tr>\n";
  }
  return out + "</table>\n";
}

struct ReportFlags {
  std::string run_dir;
  std::string out;
  bool pictures = false;
  bool shared_three = false;
};

// The best pair's figures and its replay.
std::string BestPairSection(const RunReplay& run, const std::string& title, bool shared_three) {
  const auto& eval = run.trajectory.evaluation();
  std::string h;
  h += "<h2>Best pair</h2>\n";
  h += absl::StrFormat("<p>Found in generation %d (pair %d), re-simulated here from best.json.</p>\n",
                       run.best.generation(), run.best.id());
  h += "<table class=\"grid\" id=\"best-metrics\">\n";
  h += Row("distance", absl::StrFormat("%.3f cm", eval.distance_cm()));
  h += Row("recorded distance", absl::StrFormat("%.3f cm", run.best.evaluation().distance_cm()));
  h += Row("peak contact impulse", absl::StrFormat("%.4g kg&middot;cm/s", eval.peak_contact_impulse()));
  if (run.best.has_check()) {
    const auto& c = run.best.check().params();
    h += Row("at the check physics",
             absl::StrFormat("%.3f cm%s (timestep %.4g s, %s)", run.best.check().distance_cm(),
                             run.best.has_kept_fraction()
                                 ? absl::StrFormat(", %.0f%% kept", 100 * run.best.kept_fraction())
                                 : std::string(),
                             c.timestep_s(), sim::EngineLabel(c)));
  }
  h += Row("actions applied", absl::StrCat(eval.actions_applied()));
  h += Row("actions skipped", absl::StrCat(eval.actions_skipped()));
  h += Row("simulated", absl::StrFormat("%.2f s", eval.simulated_s()));
  h += Row("modules", absl::StrCat(eval.module_count()));
  h += Row("controller", absl::StrCat(run.best.pair().controller().hidden_size(), " hidden neurons, ",
                                      run.best.pair().controller().weights_size(), " weights"));
  if (eval.failed()) h += Row("failed", HtmlEscape(eval.failure_reason()));
  h += "</table>\n";
  h += ViewerMarkup(run.trajectory, title + ": best pair", false, ThreeFor(shared_three));

  return h;
}

// The motion sequence, each action's outcome, and the configurations before and after it.
std::string MotionSection(const RunReplay& run) {
  const auto& eval = run.trajectory.evaluation();
  std::string h;
  h += "<h2>Motion sequence</h2>\n<div class=\"cols\">\n<div><h3>Actions</h3>\n<ol start=\"0\" id=\"actions\">\n";
  const auto& actions = run.best.pair().motions().actions();
  for (int i = 0; i < actions.size(); ++i) {
    std::string outcome;
    for (const auto& o : eval.action_outcomes()) {
      if (static_cast<int>(o.index()) != i) continue;
      outcome = o.applied() ? "<span class=\"applied\">applied</span>"
                            : "<span class=\"skipped\">skipped: " + HtmlEscape(o.skipped_rule()) +
                                  (o.detail().empty() ? "" : " (" + HtmlEscape(o.detail()) + ")") + "</span>";
    }
    h += "<li>" + ActionText(actions[i]) + (outcome.empty() ? "" : " &mdash; " + outcome) + "</li>\n";
  }
  if (actions.empty()) h += "<li>(none: the base configuration)</li>\n";
  h += "</ol></div>\n";
  h += "<div><h3>Configuration before (" + HtmlEscape(run.base.name()) + ")</h3>\n" + ConfigurationHtml(run.base) +
       "</div>\n";
  h += "<div><h3>Configuration after</h3>\n" + ConfigurationHtml(run.trajectory.configuration()) + "</div>\n</div>\n";
  return h;
}

// Still pictures through headless Chromium: the robot before and after the motion sequence,
// and where the gait took it.
absl::StatusOr<std::string> PicturesSection(const RunReplay& run, const std::string& title) {
  std::string h;
  h += "<div class=\"cols\" id=\"pictures\">\n";
  const struct {
    const char* caption;
    const v1::Trajectory* trajectory;
    std::string hash;
  } pictures[] = {
      {"before the motion sequence", &run.before, "step=0&still"},
      {"after it, at the start", &run.trajectory, "step=start&still"},
      {"at the end", &run.trajectory, "step=end&still"},
  };
  for (const auto& p : pictures) {
    auto png = Screenshot(ReplayPage(*p.trajectory, title), p.hash, 640, 480);
    if (!png.ok()) return png.status();
    h += absl::StrCat("<figure><img width=\"100%\" alt=\"", p.caption, "\" src=\"data:image/png;base64,",
                      absl::Base64Escape(*png), "\"><figcaption>", p.caption, "</figcaption></figure>\n");
  }
  h += "</div>\n";
  return h;
}

int RunReport(const ReportFlags& flags) {
  if (auto s = ViewerAvailable(); !s.ok()) return ReportError(s);
  auto history = ReadHistory(flags.run_dir);
  if (!history.ok()) return ReportError(history.status());
  auto run = ReplayRun(flags.run_dir);
  if (!run.ok()) return ReportError(run.status());
  const auto& sum = run->summary;
  const std::string title = absl::StrFormat("coevo run: %s %s %s seed %d", sum.robot(), sum.mode(),
                                            sum.controller_optimizer(), sum.seed());

  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>" + HtmlEscape(title) + "</title>\n<style>\n" + assets::ReportCss() + "</style>\n" + ViewerStyle();
  h += "</head>\n<body>\n<h1>" + HtmlEscape(title) + "</h1>\n";
  h += absl::StrFormat("<p class=\"sub\">%s%s &middot; %s: %s &middot; %d generations, %d evaluations, %.1f s "
                       "(%.1f evaluations/s)</p>\n",
                       HtmlEscape(run->dir), sum.name().empty() ? "" : " &middot; " + HtmlEscape(sum.name()),
                       HtmlEscape(sum.stop_reason()), HtmlEscape(sum.stop_message()), sum.generations(),
                       sum.evaluations(), sum.wall_s(), sum.evaluations_per_s());

  h += "<h2>Fitness</h2>\n<p>The distance covered by the best individual of each population per generation "
       "(solid), its mean (dashed), and the best so far.</p>\n";
  h += CurvesSvg(*history);

  h += BestPairSection(*run, title, flags.shared_three);
  h += MotionSection(*run);
  if (flags.pictures) {
    auto pictures = PicturesSection(*run, title);
    if (!pictures.ok()) return ReportError(pictures.status());
    h += *pictures;
  }

  h += "<h2>Physics</h2>\n" + ParamsTable(run->spec.physics());
  h += "<h2>Resolved spec</h2>\n<pre id=\"spec\">" + HtmlEscape(io::ToJson(run->spec, true)) + "</pre>\n";
  h += "</body>\n</html>\n";

  const std::string out = flags.out.empty() ? flags.run_dir + "/report.html" : flags.out;
  if (flags.shared_three) {
    if (auto s = WriteSharedThree(out); !s.ok()) return ReportError(s);
  }
  if (auto s = io::WriteFileAtomically(out, h); !s.ok()) return ReportError(s);
  std::printf("%s\n", out.c_str());
  return kExitOk;
}

}  // namespace

void RegisterReplay(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<ReplayFlags>();
  auto* cmd = app.add_subcommand("replay", "Write a self-contained HTML page that replays a robot in 3D");
  AddSourceOptions(cmd, &flags->source);
  cmd->add_option("--out", flags->out, "HTML page to write (default: the trajectory file's or RUN_DIR/replay.html)");
  cmd->add_flag("--shared-three", flags->shared_three, kSharedThreeHelp);
  cmd->callback([flags, exit_code] { *exit_code = RunReplayCommand(*flags); });
}

void RegisterReport(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<ReportFlags>();
  auto* cmd = app.add_subcommand("report", "Write RUN_DIR/report.html: spec, curves, the best pair's replay");
  cmd->add_option("run", flags->run_dir, "Run directory (from `coevo run --out`)")->required();
  cmd->add_option("--out", flags->out, "HTML page to write (default RUN_DIR/report.html)");
  cmd->add_flag("--pictures", flags->pictures,
                "Add still pictures before and after the motion sequence (headless Chromium)");
  cmd->add_flag("--shared-three", flags->shared_three, kSharedThreeHelp);
  cmd->callback([flags, exit_code] { *exit_code = RunReport(*flags); });
}

void RegisterSnapshot(CLI::App& app, int* exit_code) {
  auto flags = std::make_shared<SnapshotFlags>();
  auto* cmd = app.add_subcommand("snapshot", "Render a PNG of a robot at one step (headless Chromium)");
  AddSourceOptions(cmd, &flags->source);
  cmd->add_option("--step", flags->step,
                  "Control step: a number, start or end; or before (--run only: the base robot before the motion sequence)")->capture_default_str();
  cmd->add_option("--size", flags->size, "Picture size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--out", flags->out, "PNG to write (default: beside the input, named after the step)");
  cmd->callback([flags, exit_code] { *exit_code = RunSnapshot(*flags); });
}

}  // namespace coevo::cli
