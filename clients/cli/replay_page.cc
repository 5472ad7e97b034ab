#include "cli/replay_page.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "api/experiments/experiment_spec.h"
#include "cli/viz_assets.h"
#include "eval/local_evaluator.h"
#include "io/message_file.h"
#include "model/geometry.h"

namespace coevo::cli {
namespace {

// A number for the page's data: short, and never "nan" or "inf" (JSON has neither).
void AppendNumber(std::string* out, double x) {
  if (!std::isfinite(x)) x = 0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  out->append(buf);
}

void AppendArray(std::string* out, const double* x, int n) {
  out->push_back('[');
  for (int i = 0; i < n; ++i) {
    if (i) out->push_back(',');
    AppendNumber(out, x[i]);
  }
  out->push_back(']');
}

void AppendVector(std::string* out, const Eigen::Vector3d& v) { AppendArray(out, v.data(), 3); }

// JSON text that is safe inside a <script> element: no "<" can close it.
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(static_cast<char>(c));
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  return out + "\"";
}

// The viewer's data (viewer.js reads it): the half polyhedra, the face normals, the connected
// faces and every frame.
std::string ReplayDataJson(const v1::Trajectory& t) {
  std::string out = "{\"module_count\":";
  out += std::to_string(t.configuration().modules_size());
  out += ",\"name\":" + JsonString(t.configuration().name());
  out += ",\"control_period_s\":";
  AppendNumber(&out, t.params().has_control_period_s() ? t.params().control_period_s() : 0.1);
  out += ",\"halves\":[";
  for (int h = 0; h < 2; ++h) {
    if (h) out += ",";
    out += "[";
    const auto& vertices = model::HalfVertices(static_cast<model::Half>(h));
    for (size_t i = 0; i < vertices.size(); ++i) {
      if (i) out += ",";
      AppendVector(&out, vertices[i]);
    }
    out += "]";
  }
  out += "],\"face_normals\":[";
  for (int f = 1; f <= model::kFaceCount; ++f) {
    if (f > 1) out += ",";
    AppendVector(&out, model::FaceNormal(f));
  }
  out += "],\"connected_faces\":[";
  bool first = true;
  for (const auto& c : t.configuration().connections()) {
    for (auto [m, f] : {std::pair{c.module_a(), c.face_a()}, std::pair{c.module_b(), c.face_b()}}) {
      if (!first) out += ",";
      first = false;
      out += absl::StrCat("[", m, ",", f, "]");
    }
  }
  out += "],\"frames\":[";
  for (int i = 0; i < t.frames_size(); ++i) {
    const auto& f = t.frames(i);
    if (i) out += ",";
    out += absl::StrCat("{\"s\":", f.step(), ",\"t\":");
    AppendNumber(&out, f.time_s());
    out += ",\"d\":";
    AppendNumber(&out, f.distance_cm());
    out += ",\"c\":";
    AppendArray(&out, f.com_cm().data(), 3);
    out += ",\"b\":[";
    for (int b = 0; b < f.bodies_size(); ++b) {
      if (b) out += ",";
      double pose[7];
      for (int k = 0; k < 3; ++k) pose[k] = f.bodies(b).position_cm(k);
      for (int k = 0; k < 4; ++k) pose[3 + k] = f.bodies(b).rotation(k);
      AppendArray(&out, pose, 7);
    }
    out += "]}";
  }
  out += "]}";
  return out;
}

}  // namespace

absl::Status ViewerAvailable() {
  if (!assets::ThreeJs_available()) {
    return absl::FailedPreconditionError(
        "this coevo was built without three.js: run `npm ci` in clients/viz (scripts/setup.sh does), "
        "then rebuild");
  }
  return absl::OkStatus();
}

absl::Status ValidateTrajectory(const v1::Trajectory& t, const std::string& origin) {
  const int modules = t.configuration().modules_size();
  if (modules == 0) return absl::InvalidArgumentError(absl::StrCat(origin, ": the trajectory has no configuration"));
  if (t.frames_size() == 0) return absl::InvalidArgumentError(absl::StrCat(origin, ": the trajectory has no frames"));
  for (int i = 0; i < t.frames_size(); ++i) {
    const auto& f = t.frames(i);
    const std::string where = absl::StrCat(origin, ": frames[", i, "]");
    if (f.bodies_size() != 2 * modules) {
      return absl::InvalidArgumentError(absl::StrCat(where, " has ", f.bodies_size(), " bodies, not ", 2 * modules,
                                                     " (2 per module)"));
    }
    if (f.com_cm_size() != 3) return absl::InvalidArgumentError(absl::StrCat(where, ".com_cm: needs 3 numbers"));
    for (int b = 0; b < f.bodies_size(); ++b) {
      if (f.bodies(b).position_cm_size() != 3 || f.bodies(b).rotation_size() != 4) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".bodies[", b, "]: needs 3 position_cm and 4 rotation numbers"));
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<v1::Trajectory>> ReadTrajectories(const std::string& path) {
  std::string text;
  if (auto s = io::ReadFile(path, &text); !s.ok()) return absl::NotFoundError(s.message());
  std::vector<v1::Trajectory> out;
  std::vector<absl::string_view> lines = absl::StrSplit(text, '\n');
  for (size_t i = 0; i < lines.size(); ++i) {
    if (absl::StripAsciiWhitespace(lines[i]).empty()) continue;
    const std::string origin = absl::StrCat(path, " line ", i + 1);
    v1::Trajectory t;
    if (auto s = io::ParseMessage(std::string(lines[i]), io::FileFormat::kJson, origin, &t); !s.ok()) {
      // One line: the parser's first line, without its excerpt of the text.
      const absl::string_view reason = absl::StripTrailingAsciiWhitespace(
          std::vector<absl::string_view>(absl::StrSplit(s.message(), '\n')).front());
      const bool cut = i + 1 == lines.size() && !text.empty() && text.back() != '\n';
      return absl::InvalidArgumentError(absl::StrCat(reason, cut ? " (the file ends mid-line: truncated?)" : ""));
    }
    if (auto s = ValidateTrajectory(t, origin); !s.ok()) return s;
    out.push_back(std::move(t));
  }
  if (out.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": holds no trajectory (write one with `coevo evaluate --trajectory`)"));
  }
  return out;
}

absl::StatusOr<RunReplay> ReplayRun(const std::string& dir) {
  RunReplay r;
  r.dir = dir;
  for (auto [name, message] : {std::pair<const char*, google::protobuf::Message*>{"spec.json", &r.spec},
                               {"summary.json", &r.summary},
                               {"best.json", &r.best}}) {
    if (auto s = io::ReadMessageFile(dir + "/" + name, message); !s.ok()) {
      return absl::NotFoundError(absl::StrCat(dir, ": not a run directory with results (", s.message(), ")"));
    }
  }
  auto prepared = api::PrepareExperiment(r.spec);
  if (!prepared.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(dir, "/spec.json: ", prepared.status().message()));
  }
  r.spec = prepared->spec;
  r.base = model::RobotToProto(prepared->robot);
  auto evaluation = eval::EvaluatePair(prepared->robot, r.best.pair(), r.spec.physics(), {}, &r.trajectory);
  if (!evaluation.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(dir, "/best.json: ", evaluation.status().message()));
  }
  if (std::abs(evaluation->distance_cm() - r.best.evaluation().distance_cm()) > 1e-6) {
    std::fprintf(stderr, "coevo: warning: %s/best.json: re-simulated distance %.6f cm differs from the recorded %.6f cm\n",
                 dir.c_str(), evaluation->distance_cm(), r.best.evaluation().distance_cm());
  }
  if (auto s = ValidateTrajectory(r.trajectory, dir + "/best.json"); !s.ok()) return s;
  v1::EvaluationPair unchanged = r.best.pair();
  unchanged.mutable_motions()->clear_actions();
  v1::SimulationParams settle_only = r.spec.physics();
  settle_only.set_control_steps(0);
  if (auto e = eval::EvaluatePair(prepared->robot, unchanged, settle_only, {}, &r.before); !e.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(dir, "/spec.json: the base robot: ", e.status().message()));
  }
  return r;
}

absl::StatusOr<int> FrameForStep(const v1::Trajectory& t, const std::string& step) {
  const int last = t.frames_size() - 1;
  if (step == "start") return 0;
  if (step == "end" || step.empty()) return last;
  const std::string range = last < 0 ? std::string("no frames")
                                     : absl::StrCat("steps ", t.frames(0).step(), "..", t.frames(last).step());
  int n = 0;
  if (!absl::SimpleAtoi(step, &n)) {
    return absl::InvalidArgumentError(absl::StrCat("--step ", step, ": not a step (a number, start or end)"));
  }
  for (int i = 0; i <= last; ++i) {
    if (static_cast<int>(t.frames(i).step()) == n) return i;
  }
  return absl::InvalidArgumentError(absl::StrCat("--step ", step, ": out of range, the trajectory has ", range));
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

std::string ViewerStyle() { return "<style>\n" + assets::ViewerCss() + "</style>\n"; }

namespace {

// `text` as a JavaScript string literal (JSON's escapes, which JavaScript reads alike).
std::string JsString(const std::string& text) {
  std::string out = "\"";
  out.reserve(text.size() + text.size() / 16 + 2);
  for (unsigned char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          out += absl::StrFormat("\\u%04x", c);
        } else {
          out.push_back(static_cast<char>(c));
        }
    }
  }
  return out + "\"";
}

std::string SharedThreeScript() {
  return "// three.js (MIT License; its notice is kept in the source below), shared by coevo's pages in this directory.\n"
         "globalThis.COEVO_THREE_SOURCE = " +
         JsString(assets::ThreeJs()) + ";\n";
}

}  // namespace

absl::Status WriteSharedThree(const std::string& page_path) {
  const auto slash = page_path.find_last_of('/');
  const std::string path =
      (slash == std::string::npos ? std::string() : page_path.substr(0, slash + 1)) + kSharedThreeFile;
  const std::string script = SharedThreeScript();
  std::string existing;
  if (io::ReadFile(path, &existing).ok() && existing == script) return absl::OkStatus();
  return io::WriteFileAtomically(path, script);
}

std::string ViewerMarkup(const v1::Trajectory& t, const std::string& title, bool autoplay, ThreeJs three) {
  std::string out = absl::StrCat("<div class=\"coevo-viewer\"", autoplay ? "" : " data-paused", ">\n");
  out += "<div class=\"coevo-canvas\"></div>\n<div class=\"coevo-hud\">loading&hellip;</div>\n";
  out += "<div class=\"coevo-title\">" + HtmlEscape(title) + "</div>\n<div class=\"coevo-error\"></div>\n";
  out +=
      "<div class=\"coevo-controls\"><button class=\"coevo-play\" type=\"button\">Play</button>"
      "<input class=\"coevo-slider\" type=\"range\" min=\"0\" max=\"0\" step=\"1\" value=\"0\" "
      "aria-label=\"control step\">"
      "<label>speed <select class=\"coevo-speed\"><option value=\"0.25\">0.25&times;</option>"
      "<option value=\"0.5\">0.5&times;</option><option value=\"1\" selected>1&times;</option>"
      "<option value=\"2\">2&times;</option><option value=\"4\">4&times;</option></select></label>"
      "<label><input class=\"coevo-follow\" type=\"checkbox\" checked> follow</label></div>\n";
  out +=
      "<div class=\"coevo-legend\">Each module a colour: half A dark, half B light. Connector discs: "
      "<i style=\"background:#ffc400\"></i> connected, <i style=\"background:#3b3f46\"></i> free. "
      "<i style=\"background:#e4572e\"></i> centre of mass and its path. Drag to turn, wheel to zoom, "
      "space to play or pause, arrow keys to step.</div>\n</div>\n";
  out += "<script type=\"application/json\" id=\"coevo-replay-data\">" + ScriptSafe(ReplayDataJson(t)) +
         "</script>\n";
  if (three == ThreeJs::kShared) {
    out += absl::StrCat("<script src=\"", kSharedThreeFile, "\"></script>\n");
  } else {
    out += "<script type=\"text/plain\" id=\"coevo-three\">" + assets::ThreeJs() + "</script>\n";
  }
  out += "<script type=\"module\">\n" + assets::ViewerJs() + "</script>\n";
  return out;
}

std::string ReplayPage(const v1::Trajectory& t, const std::string& title, ThreeJs three) {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += "<title>" + HtmlEscape(title) + "</title>\n" + ViewerStyle();
  out += "<style>body{margin:0;background:#f4f5f7}.coevo-viewer{border:0;border-radius:0}"
         ".coevo-canvas{height:calc(100vh - 72px)}</style>\n</head>\n<body>\n";
  out += ViewerMarkup(t, title, true, three);
  out += "</body>\n</html>\n";
  return out;
}

}  // namespace coevo::cli
