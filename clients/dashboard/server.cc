#include "dashboard/server.h"

#include <httplib.h>

#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "dashboard/dashboard_assets.h"
#include "io/message_file.h"

namespace coevo::dashboard {
namespace {

// Pages and API answers may not be framed by other sites, nor run scripts from elsewhere. uPlot
// sets inline styles, hence 'unsafe-inline' for styles only.
constexpr char kPagePolicy[] =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; script-src 'self'; "
    "frame-src 'self'; frame-ancestors 'self'";
// The replay page is the viewer's self-contained page (three.js and its data inlined).
constexpr char kReplayPolicy[] =
    "default-src 'none'; img-src data: blob:; style-src 'unsafe-inline'; script-src 'unsafe-inline' blob:; "
    "worker-src blob:; frame-ancestors 'self'";
// JSON answers go uncompressed: cpp-httplib compresses "application/json" with Brotli at its
// highest quality when a browser accepts it, which takes seconds for a long history (1.8 MB for
// 10,000 generations) and saves nothing on loopback. With a charset it leaves them alone.
constexpr char kJson[] = "application/json; charset=utf-8";
// The same for the scripts (90 KB, cached an hour by the browser).
constexpr char kScript[] = "application/javascript; charset=utf-8";
// A request that changes something carries this header: a page of another site cannot send it
// without a CORS preflight, which this server never answers.
constexpr char kControlHeader[] = "X-Coevo-Dashboard";

int HttpStatus(const absl::Status& s) {
  switch (s.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange:
      return 400;
    case absl::StatusCode::kUnauthenticated:
      return 401;
    case absl::StatusCode::kPermissionDenied:
      return 403;
    case absl::StatusCode::kNotFound:
      return 404;
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kAlreadyExists:
      return 409;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
      return 503;
    default:
      return 500;
  }
}

std::string JsonText(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == '<') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string ErrorJson(const absl::Status& s) {
  return absl::StrCat("{\"error\":", JsonText(std::string(s.message())), ",\"code\":",
                      JsonText(absl::StatusCodeToString(s.code())), "}");
}

void SendError(httplib::Response& res, const absl::Status& s) {
  res.status = HttpStatus(s);
  res.set_content(ErrorJson(s), kJson);
}

void SendJson(httplib::Response& res, const google::protobuf::Message& message) {
  res.set_header("Cache-Control", "no-store");
  res.set_content(io::ToJson(message), kJson);
}

// The pages: one shell each, which dashboard.js fills from the API.
std::string PageShell(const std::string& page, const std::string& title) {
  return absl::StrCat(
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
      "<title>",
      title,
      " · coevo dashboard</title>"
      "<link rel=\"stylesheet\" href=\"/assets/uPlot.css\"><link rel=\"stylesheet\" href=\"/assets/dashboard.css\">"
      "</head><body data-page=\"",
      page,
      "\"><header><a class=\"brand\" href=\"/\">coevo dashboard</a><nav><a href=\"/\">Experiments</a>"
      "<a href=\"/compare\">Compare</a><a href=\"/studies\">Studies</a></nav></header>"
      "<main id=\"main\"><p class=\"loading\">Loading…</p></main>"
      "<script src=\"/assets/uPlot.js\"></script><script src=\"/assets/marked.js\"></script>"
      "<script src=\"/assets/dashboard.js\"></script></body></html>\n");
}

absl::StatusOr<int> IntParam(const httplib::Request& req, const char* name, int fallback) {
  if (!req.has_param(name)) return fallback;
  int value;
  if (!absl::SimpleAtoi(req.get_param_value(name), &value)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": \"", req.get_param_value(name), "\" is not a whole number"));
  }
  return value;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Dashboard>> Dashboard::Start(std::vector<std::unique_ptr<Source>> sources,
                                                             RunsSource* runs, DashboardOptions options) {
  if (!assets::UPlotJs_available() || !assets::MarkedJs_available()) {
    return absl::FailedPreconditionError(
        "this coevo was built without uPlot and marked, the dashboard's charts and Markdown: run `npm ci` in "
        "clients/viz (scripts/setup.sh does) and build again");
  }
  std::unique_ptr<Dashboard> d(new Dashboard());
  d->options_ = std::move(options);
  d->sources_ = std::move(sources);
  d->runs_ = runs;
  if (d->options_.tls_cert_file.empty() != d->options_.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  if (d->options_.tls_cert_file.empty()) {
    d->http_ = std::make_unique<httplib::Server>();
  } else {
    auto ssl = std::make_unique<httplib::SSLServer>(d->options_.tls_cert_file.c_str(), d->options_.tls_key_file.c_str());
    if (!ssl->is_valid()) {
      return absl::InvalidArgumentError(absl::StrCat("--tls-cert ", d->options_.tls_cert_file, " and --tls-key ",
                                                     d->options_.tls_key_file, ": OpenSSL refused them"));
    }
    d->http_ = std::move(ssl);
  }
  const int threads = d->options_.threads;
  d->http_->new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  d->http_->set_keep_alive_timeout(30);
  d->Routes();
  if (d->options_.port == 0) {
    d->port_ = d->http_->bind_to_any_port(d->options_.host);
    if (d->port_ <= 0) return absl::UnavailableError(absl::StrCat("--listen ", d->options_.host, ":0: cannot bind"));
  } else {
    if (!d->http_->bind_to_port(d->options_.host, d->options_.port)) {
      return absl::UnavailableError(
          absl::StrCat("--listen ", d->options_.host, ":", d->options_.port, ": cannot bind (in use, or not an address here)"));
    }
    d->port_ = d->options_.port;
  }
  httplib::Server* http = d->http_.get();
  d->listener_ = std::thread([http] { http->listen_after_bind(); });
  return d;
}

Dashboard::~Dashboard() { Shutdown(); }

void Dashboard::Wait() {
  if (listener_.joinable()) listener_.join();
}

void Dashboard::Shutdown() {
  for (auto& source : sources_) source->Stop();  // waiting event streams return
  if (http_) http_->stop();
  Wait();
}

Source* Dashboard::Find(const std::string& id) const {
  for (const auto& source : sources_) {
    if (source->Owns(id)) return source.get();
  }
  return nullptr;
}

void Dashboard::Routes() {
  using httplib::Request;
  using httplib::Response;
  auto page = [this](const char* path, const char* name, const char* title) {
    http_->Get(path, [name, title](const Request&, Response& res) {
      res.set_header("Content-Security-Policy", kPagePolicy);
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_content(PageShell(name, title), "text/html; charset=utf-8");
    });
  };
  http_->Get("/favicon.ico", [](const Request&, Response& res) { res.status = 204; });
  page("/", "experiments", "Experiments");
  page("/experiment", "experiment", "Experiment");
  page("/compare", "compare", "Compare");
  page("/studies", "studies", "Studies");
  page("/study", "study", "Study");

  auto asset = [this](const char* path, std::string (*text)(), const char* type) {
    http_->Get(path, [text, type](const Request&, Response& res) {
      res.set_header("Cache-Control", "max-age=3600");
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_content(text(), type);
    });
  };
  asset("/assets/uPlot.js", &assets::UPlotJs, kScript);
  asset("/assets/uPlot.css", &assets::UPlotCss, "text/css");
  asset("/assets/marked.js", &assets::MarkedJs, kScript);
  asset("/assets/dashboard.js", &assets::DashboardJs, kScript);
  asset("/assets/dashboard.css", &assets::DashboardCss, "text/css");

  // The experiments of every source, filtered, sorted and paged.
  http_->Get("/api/experiments", [this](const Request& req, Response& res) {
    ListQuery q;
    q.filter = req.get_param_value("filter");
    q.sort = req.get_param_value("sort");
    q.descending = req.get_param_value("desc") == "1";
    auto offset = IntParam(req, "offset", 0);
    auto limit = IntParam(req, "limit", 50);
    if (!offset.ok()) return SendError(res, offset.status());
    if (!limit.ok()) return SendError(res, limit.status());
    q.offset = *offset;
    q.limit = *limit;
    if (auto s = ValidateQuery(q); !s.ok()) return SendError(res, s);
    std::vector<ExperimentRow> rows;
    std::vector<std::string> errors;
    for (const auto& source : sources_) {
      auto listed = source->List();
      if (!listed.ok()) {
        errors.push_back(std::string(listed.status().message()));
        continue;
      }
      rows.insert(rows.end(), listed->begin(), listed->end());
    }
    auto list = Query(rows, q);
    if (!list.ok()) return SendError(res, list.status());
    for (auto& e : errors) list->add_errors(e);
    list->set_allow_control(options_.allow_control);
    SendJson(res, *list);
  });

  auto with_source = [this](const Request& req, Response& res) -> Source* {
    const std::string id = req.get_param_value("id");
    if (id.empty()) {
      SendError(res, absl::InvalidArgumentError("id: missing"));
      return nullptr;
    }
    Source* source = Find(id);
    if (source == nullptr) {
      SendError(res, absl::NotFoundError(absl::StrCat(
                         "no experiment ", id, ": ",
                         absl::StartsWith(id, "run:") ? "the dashboard was started without --runs"
                                                      : "the dashboard was started without --server")));
    }
    return source;
  };

  http_->Get("/api/experiment", [this, with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto detail = source->Detail(req.get_param_value("id"));
    if (!detail.ok()) return SendError(res, detail.status());
    detail->set_allow_control(options_.allow_control);
    SendJson(res, *detail);
  });

  http_->Get("/api/history", [with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto after = IntParam(req, "after", 0);
    if (!after.ok()) return SendError(res, after.status());
    auto page = source->History(req.get_param_value("id"), *after, absl::ZeroDuration());
    if (!page.ok()) return SendError(res, page.status());
    SendJson(res, *page);
  });

  // Server-sent events: "history" with the rows after the cursor as soon as a generation ends
  // (and the row of the experiment every event_wait_s when none does), "error", and the stream
  // ends once the experiment has.
  http_->Get("/api/events", [this, with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto after = IntParam(req, "after", 0);
    if (!after.ok()) return SendError(res, after.status());
    if (*after < 0) return SendError(res, absl::InvalidArgumentError("after: must not be negative"));
    auto cursor = std::make_shared<int>(*after);
    auto last_sent = std::make_shared<absl::Time>(absl::InfinitePast());
    const std::string id = req.get_param_value("id");
    const absl::Duration wait = absl::Seconds(options_.event_wait_s);
    const absl::Duration min_interval = absl::Seconds(options_.event_min_interval_s);
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider("text/event-stream", [source, id, cursor, last_sent, wait, min_interval](
                                                              size_t, httplib::DataSink& sink) {
      const absl::Duration since = absl::Now() - *last_sent;
      if (since < min_interval) absl::SleepFor(min_interval - since);
      auto page = source->History(id, *cursor, wait);
      *last_sent = absl::Now();
      std::string event;
      if (!page.ok()) {
        event = absl::StrCat("event: error\ndata: ", ErrorJson(page.status()), "\n\n");
        sink.write(event.data(), event.size());
        sink.done();
        return true;
      }
      *cursor = static_cast<int>(page->next());
      event = absl::StrCat("event: history\ndata: ", io::ToJson(*page), "\n\n");
      if (!sink.write(event.data(), event.size())) return false;
      if (page->done()) sink.done();
      return true;
    });
  });

  http_->Get("/api/studies", [this](const Request&, Response& res) {
    StudyList list;
    if (runs_ != nullptr) {
      auto dirs = runs_->Studies();
      if (!dirs.ok()) return SendError(res, dirs.status());
      for (auto& d : *dirs) list.add_dirs(d);
    }
    SendJson(res, list);
  });
  http_->Get("/api/study", [this](const Request& req, Response& res) {
    if (runs_ == nullptr) return SendError(res, absl::NotFoundError("the dashboard was started without --runs"));
    auto study = runs_->ReadStudy(req.get_param_value("dir"));
    if (!study.ok()) return SendError(res, study.status());
    SendJson(res, *study);
  });
  http_->Get("/api/study/image", [this](const Request& req, Response& res) {
    if (runs_ == nullptr) return SendError(res, absl::NotFoundError("the dashboard was started without --runs"));
    auto bytes = runs_->StudyImage(req.get_param_value("dir"), req.get_param_value("name"));
    if (!bytes.ok()) return SendError(res, bytes.status());
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_content(*bytes, "image/png");
  });

  // Downloads: history.csv, best.json and spec.json, as a run directory holds them.
  http_->Get("/download/history.csv", [with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto csv = source->HistoryCsv(req.get_param_value("id"));
    if (!csv.ok()) return SendError(res, csv.status());
    res.set_header("Content-Disposition", "attachment; filename=\"history.csv\"");
    res.set_content(*csv, "text/csv");
  });
  http_->Get("/download/best.json", [with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto best = source->Best(req.get_param_value("id"));
    if (!best.ok()) return SendError(res, best.status());
    res.set_header("Content-Disposition", "attachment; filename=\"best.json\"");
    res.set_content(io::ToJson(best->best, /*pretty=*/true), kJson);
  });
  http_->Get("/download/spec.json", [with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    auto detail = source->Detail(req.get_param_value("id"));
    if (!detail.ok()) return SendError(res, detail.status());
    res.set_header("Content-Disposition", "attachment; filename=\"spec.json\"");
    res.set_content(io::ToJson(detail->spec(), /*pretty=*/true), kJson);
  });

  // The best pair in 3D: the replay viewer's page over the pair re-simulated (once per best pair).
  http_->Get("/replay", [this, with_source](const Request& req, Response& res) {
    Source* source = with_source(req, res);
    if (source == nullptr) return;
    const std::string id = req.get_param_value("id");
    auto best = source->Best(id);
    if (!best.ok()) return SendError(res, best.status());
    std::string html;
    {
      absl::MutexLock lock(&mu_);
      auto it = replays_.find(id);
      if (it != replays_.end() && it->second.first == best->best.id()) html = it->second.second;
    }
    if (html.empty()) {
      if (!options_.replay_page) return SendError(res, absl::FailedPreconditionError("this dashboard shows no replays"));
      auto page = options_.replay_page(*best);
      if (!page.ok()) return SendError(res, page.status());
      html = *std::move(page);
      absl::MutexLock lock(&mu_);
      if (replays_.size() >= 16) replays_.erase(replays_.begin());
      replays_[id] = {best->best.id(), html};
    }
    res.set_header("Content-Security-Policy", kReplayPolicy);
    res.set_content(html, "text/html; charset=utf-8");
  });

  // Cancel and delete: only with --allow-control, and only from the dashboard's own pages.
  auto control = [this, with_source](bool cancel) {
    return [this, with_source, cancel](const Request& req, Response& res) {
      if (!options_.allow_control) {
        return SendError(res, absl::PermissionDeniedError("the dashboard is read-only: start it with --allow-control"));
      }
      if (req.get_header_value(kControlHeader) != "1") {
        return SendError(res, absl::PermissionDeniedError(absl::StrCat("missing the ", kControlHeader, " header")));
      }
      Source* source = with_source(req, res);
      if (source == nullptr) return;
      const std::string id = req.get_param_value("id");
      absl::Status s = cancel ? source->Cancel(id) : source->Delete(id);
      if (!s.ok()) return SendError(res, s);
      res.set_content("{}", kJson);
    };
  };
  http_->Post("/api/cancel", control(true));
  http_->Post("/api/delete", control(false));
}

}  // namespace coevo::dashboard
