// The dashboard's web server over real sources: its pages and assets, the JSON API, the event
// stream of a live experiment, downloads, replays made once per best pair, and read-only unless
// started with allow_control (and then only from its own pages).
#include "dashboard/server.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "api/experiments/local_run.h"
#include "api/service/service_test_support.h"
#include "dashboard/service_source.h"
#include "io/message_file.h"

// Last: it brings <resolv.h>, whose `_res` macro breaks Eigen's headers (included above).
#include <httplib.h>

namespace coevo::dashboard {
namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/coevo-dashboard-XXXXXX";
  EXPECT_NE(::mkdtemp(tmpl), nullptr);
  return tmpl;
}

struct Fixture {
  explicit Fixture(bool allow_control = false) {
    root = TempDir();
    api::LocalRunOptions run;
    run.out_dir = root + "/study/r";
    run.threads = 1;
    EXPECT_TRUE(api::RunLocally(api::SmallSpec(), run).ok());
    std::ofstream(root + "/study/paper.md") << "# Study\n";
    auto created = service.client->CreateExperiment(api::SmallSpec(/*generations=*/4));
    EXPECT_TRUE(created.ok());
    id = created->id();

    std::vector<std::unique_ptr<Source>> sources;
    ServiceSourceOptions s;
    s.target = service.target();
    s.refresh_s = 0.05;
    sources.push_back(std::make_unique<ServiceSource>(std::make_unique<client::Client>(service.target()), s));
    auto runs = RunsSource::Open(root);
    EXPECT_TRUE(runs.ok());
    RunsSource* runs_source = runs->get();
    sources.push_back(*std::move(runs));
    DashboardOptions options;
    options.port = 0;
    options.allow_control = allow_control;
    options.event_wait_s = 0.5;
    options.replay_page = [this](const BestPairToReplay& best) -> absl::StatusOr<std::string> {
      ++replays;
      return "<html>pair " + std::to_string(best.best.id()) + "</html>";
    };
    auto started = Dashboard::Start(std::move(sources), runs_source, options);
    EXPECT_TRUE(started.ok()) << started.status();
    dashboard = *std::move(started);
    http = std::make_unique<httplib::Client>("127.0.0.1", dashboard->port());
    http->set_read_timeout(30);
  }
  std::string root;
  api::TestServer service;
  std::string id;
  std::atomic<int> replays{0};
  std::unique_ptr<Dashboard> dashboard;
  std::unique_ptr<httplib::Client> http;
};

TEST(Dashboard, ServesEachPageAndItsScriptsWithAPolicyAgainstOtherSites) {
  Fixture f;
  for (const char* page : {"/", "/experiment?id=x", "/compare", "/studies", "/study?dir=study"}) {
    auto res = f.http->Get(page);
    ASSERT_TRUE(res) << page;
    EXPECT_EQ(res->status, 200) << page;
    EXPECT_NE(res->body.find("/assets/dashboard.js"), std::string::npos) << page;
    EXPECT_NE(res->get_header_value("Content-Security-Policy").find("script-src 'self'"), std::string::npos);
  }
  for (const char* asset : {"/assets/uPlot.js", "/assets/uPlot.css", "/assets/marked.js", "/assets/dashboard.js",
                            "/assets/dashboard.css"}) {
    auto res = f.http->Get(asset);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << asset;
    EXPECT_GT(res->body.size(), 1000u) << asset;
  }
}

TEST(Dashboard, ListsTheServicesExperimentsAndTheRunDirectoriesTogether) {
  Fixture f;
  auto res = f.http->Get("/api/experiments?limit=10");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  ExperimentList list;
  ASSERT_TRUE(io::ParseMessage(res->body, io::FileFormat::kJson, "reply", &list).ok()) << res->body;
  ASSERT_EQ(list.total(), 2u);
  std::set<std::string> ids;
  for (const auto& r : list.rows()) ids.insert(r.id());
  EXPECT_EQ(ids, (std::set<std::string>{f.id, "run:study/r"}));
  EXPECT_EQ(list.errors_size(), 0);
  EXPECT_FALSE(list.allow_control());

  auto bad = f.http->Get("/api/experiments?sort=colour");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("sort"), std::string::npos);
  auto worse = f.http->Get("/api/experiments?limit=many");
  ASSERT_TRUE(worse);
  EXPECT_EQ(worse->status, 400);
  EXPECT_NE(worse->body.find("limit"), std::string::npos);
}

TEST(Dashboard, AnUnknownExperimentIsNotFoundWithAClearMessage) {
  Fixture f;
  auto res = f.http->Get("/api/experiment?id=exp-0123456789abcdef01234567");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_NE(res->body.find("\"error\""), std::string::npos);
  auto run = f.http->Get("/api/experiment?id=run:nope");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, 404);
  EXPECT_NE(run->body.find("no run directory run:nope"), std::string::npos) << run->body;
  auto missing = f.http->Get("/api/experiment");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 400);
}

TEST(Dashboard, TheEventStreamBringsEachGenerationAndEndsWithTheExperiment) {
  Fixture f;
  absl::Mutex mu;
  std::string stream;
  std::thread reader([&] {
    auto res = f.http->Get("/api/events?id=" + f.id + "&after=0", [&](const char* data, size_t n) {
      absl::MutexLock lock(&mu);
      stream.append(data, n);
      return true;
    });
    EXPECT_TRUE(res);
  });
  {
    // Before any generation ends, the stream sends the experiment as it is (no row yet).
    absl::MutexLock lock(&mu);
    mu.Await(absl::Condition(+[](std::string* s) { return !s->empty(); }, &stream));
  }
  client::Client worker(f.service.target());
  api::DriveWithFakeFitness(worker, f.id, "w", 4);
  reader.join();  // the stream ends once the experiment has
  auto full = f.service.client->GetExperiment(f.id, true);
  ASSERT_TRUE(full.ok());
  int rows = 0, events = 0;
  std::size_t at = 0;
  bool done = false;
  while ((at = stream.find("event: history\ndata: ", at)) != std::string::npos) {
    at += 21;
    const std::size_t end = stream.find("\n\n", at);
    ASSERT_NE(end, std::string::npos);
    HistoryPage page;
    ASSERT_TRUE(io::ParseMessage(stream.substr(at, end - at), io::FileFormat::kJson, "event", &page).ok());
    EXPECT_EQ(page.after(), static_cast<std::uint32_t>(rows)) << "each event follows the one before";
    for (const auto& s : page.series()) rows += s.generation_size();
    done = page.done();
    ++events;
  }
  EXPECT_TRUE(done);
  EXPECT_EQ(rows, full->history_size()) << "every row once";
  EXPECT_GE(events, 2);
}

TEST(Dashboard, DownloadsAreTheRunsFilesAndAReplayIsMadeOncePerBestPair) {
  Fixture f;
  auto csv = f.http->Get("/download/history.csv?id=run:study/r");
  ASSERT_TRUE(csv);
  ASSERT_EQ(csv->status, 200);
  std::string want;
  ASSERT_TRUE(io::ReadFile(f.root + "/study/r/history.csv", &want).ok());
  EXPECT_EQ(csv->body, want);
  auto spec = f.http->Get("/download/spec.json?id=run:study/r");
  ASSERT_TRUE(spec);
  EXPECT_NE(spec->body.find("worm5"), std::string::npos);
  for (int i = 0; i < 3; ++i) {
    auto replay = f.http->Get("/replay?id=run:study/r");
    ASSERT_TRUE(replay);
    EXPECT_EQ(replay->status, 200);
    EXPECT_NE(replay->body.find("<html>pair "), std::string::npos);
  }
  EXPECT_EQ(f.replays.load(), 1);
  auto none = f.http->Get("/replay?id=" + f.id);  // nothing evaluated yet
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 409);
  auto study = f.http->Get("/api/study?dir=study");
  ASSERT_TRUE(study);
  EXPECT_EQ(study->status, 200);
  EXPECT_NE(study->body.find("# Study"), std::string::npos);
}

TEST(Dashboard, IsReadOnlyUnlessAllowedAndThenOnlyFromItsOwnPages) {
  {
    Fixture f;
    auto res = f.http->Post("/api/cancel?id=" + f.id, httplib::Headers{{"X-Coevo-Dashboard", "1"}}, "", "text/plain");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403);
    EXPECT_NE(res->body.find("--allow-control"), std::string::npos);
  }
  Fixture f(/*allow_control=*/true);
  auto foreign = f.http->Post("/api/cancel?id=" + f.id, "", "text/plain");
  ASSERT_TRUE(foreign);
  EXPECT_EQ(foreign->status, 403) << "a request without the dashboard's header";
  auto cancel = f.http->Post("/api/cancel?id=" + f.id, httplib::Headers{{"X-Coevo-Dashboard", "1"}}, "", "text/plain");
  ASSERT_TRUE(cancel);
  EXPECT_EQ(cancel->status, 200) << cancel->body;
  auto e = f.service.client->GetExperiment(f.id);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->state(), v1::CANCELLED);
  auto run = f.http->Post("/api/delete?id=run:study/r", httplib::Headers{{"X-Coevo-Dashboard", "1"}}, "", "text/plain");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, 409);
  EXPECT_TRUE(std::filesystem::exists(f.root + "/study/r/spec.json"));
}

}  // namespace
}  // namespace coevo::dashboard
