// The service's experiments as the dashboard reads them, against a real coevo server: the list,
// one experiment with the workers holding its pairs, its history live from one Watch stream, an
// unknown id, and a server that went away.
#include "dashboard/service_source.h"

#include <thread>

#include <gtest/gtest.h>

#include "api/service/service_test_support.h"

namespace coevo::dashboard {
namespace {

std::unique_ptr<ServiceSource> SourceOf(const api::TestServer& server, double unfollow_s = 120) {
  ServiceSourceOptions options;
  options.target = server.target();
  options.refresh_s = 0.05;
  options.unfollow_s = unfollow_s;
  return std::make_unique<ServiceSource>(std::make_unique<client::Client>(server.target(), 5), options);
}

TEST(ServiceSource, ListsTheServersExperimentsWithWhenTheyWereCreated) {
  api::TestServer server;
  auto created = server.client->CreateExperiment(api::SmallSpec());
  ASSERT_TRUE(created.ok()) << created.status();
  auto source = SourceOf(server);
  auto rows = source->List();
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].id(), created->id());
  EXPECT_EQ((*rows)[0].state(), "created");
  EXPECT_GT((*rows)[0].started_unix_s(), 1.7e9) << "the server's creation time";
  EXPECT_TRUE(source->Owns(created->id()));
  EXPECT_FALSE(source->Owns("run:a/b"));
}

TEST(ServiceSource, NamesTheWorkersHoldingPairs) {
  api::TestServer server;
  auto created = server.client->CreateExperiment(api::SmallSpec());
  ASSERT_TRUE(created.ok());
  ASSERT_TRUE(server.client->AskPairs(created->id(), 3, "worker-7").ok());
  ASSERT_TRUE(server.client->AskPairs(created->id(), 2, "worker-9").ok());
  auto source = SourceOf(server);
  auto detail = source->Detail(created->id());
  ASSERT_TRUE(detail.ok()) << detail.status();
  ASSERT_EQ(detail->leases_size(), 2);
  EXPECT_EQ(detail->leases(0).client_key(), "worker-7");
  EXPECT_EQ(detail->leases(0).pairs(), 3u);
  EXPECT_EQ(detail->leases(1).client_key(), "worker-9");
  EXPECT_EQ(detail->leases(1).pairs(), 2u);
  EXPECT_EQ(detail->spec().robot(), "worm5");
}

class ServiceSourceFollowing : public ::testing::TestWithParam<double> {};

// unfollow_s 0: the stream is let go at every message and followed again at the next request,
// from the history so far: the rows are still every row once.
INSTANTIATE_TEST_SUITE_P(UnfollowAfter, ServiceSourceFollowing, ::testing::Values(120.0, 0.0));

TEST_P(ServiceSourceFollowing, AWaitingHistoryGetsEachGenerationAsItEndsAndEveryRowOnce) {
  api::TestServer server;
  auto created = server.client->CreateExperiment(api::SmallSpec(/*generations=*/5));
  ASSERT_TRUE(created.ok());
  const std::string id = created->id();
  auto source = SourceOf(server, GetParam());
  auto first = source->History(id, 0, absl::ZeroDuration());
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->done());

  client::Client worker(server.target());
  std::thread driver([&] { api::DriveWithFakeFitness(worker, id, "w", 4); });
  int cursor = 0, pages = 0;
  bool done = false;
  while (!done && pages < 1000) {
    auto page = source->History(id, cursor, absl::Seconds(30));
    ASSERT_TRUE(page.ok()) << page.status();
    ASSERT_EQ(page->after(), static_cast<std::uint32_t>(cursor));
    ASSERT_GE(page->next(), page->after());
    cursor = static_cast<int>(page->next());
    done = page->done();
    ++pages;
  }
  driver.join();
  ASSERT_TRUE(done);
  auto full = server.client->GetExperiment(id, /*include_history=*/true);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(cursor, full->history_size());
  // The whole history again from the cursor 0: the same rows, in columns.
  auto all = source->History(id, 0, absl::ZeroDuration());
  ASSERT_TRUE(all.ok());
  int points = 0;
  for (const auto& s : all->series()) points += s.generation_size();
  EXPECT_EQ(points, full->history_size());
  EXPECT_EQ(all->experiment().state(), "completed");
  auto csv = source->HistoryCsv(id);
  ASSERT_TRUE(csv.ok());
  EXPECT_EQ(std::count(csv->begin(), csv->end(), '\n'), full->history_size() + 1);
}

TEST(ServiceSource, AnUnknownIdIsNotFound) {
  api::TestServer server;
  auto source = SourceOf(server);
  EXPECT_EQ(source->Detail("exp-0123456789abcdef01234567").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(source->History("exp-0123456789abcdef01234567", 0, absl::Seconds(5)).status().code(),
            absl::StatusCode::kNotFound);
}

TEST(ServiceSource, AServerThatWentAwayIsSaidSoNamingItsAddress) {
  auto server = std::make_unique<api::TestServer>();
  const std::string target = server->target();
  ASSERT_TRUE(server->client->CreateExperiment(api::SmallSpec()).ok());
  auto source = SourceOf(*server);
  ASSERT_TRUE(source->List().ok());
  server.reset();
  absl::Status status;
  for (int i = 0; i < 200 && status.ok(); ++i) {
    status = source->List().status();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(status.message().find("cannot be reached"), std::string::npos) << status;
  EXPECT_NE(status.message().find(target), std::string::npos) << status;
}

}  // namespace
}  // namespace coevo::dashboard
