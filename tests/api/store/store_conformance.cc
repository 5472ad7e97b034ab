#include "store_conformance.h"

#include <stdlib.h>  // mkdtemp

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "api/store/experiment_id.h"
#include "google/protobuf/message.h"

namespace coevo::api::testing {

std::string StoreKindName(const ::testing::TestParamInfo<StoreKind>& info) { return info.param.name; }

void StoreConformance::SetUp() {
  // mkdtemp replaces the six X that end the name.
  std::string dir = (std::filesystem::path(::testing::TempDir()) / ("coevo-store-" + std::string(6, 'X'))).string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr) << dir << ": " << std::strerror(errno);
  dir_ = dir;
  auto opened = GetParam().open(dir_);
  ASSERT_TRUE(opened.ok()) << opened.status();
  store_ = *std::move(opened);
}

void StoreConformance::TearDown() {
  store_.reset();
  std::error_code ignored;
  if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
}

absl::Status StoreConformance::Reopen() {
  if (!GetParam().durable) return absl::OkStatus();
  store_.reset();  // closed before the new one opens: a store owns its storage
  auto opened = GetParam().open(dir_);
  if (!opened.ok()) return opened.status();
  store_ = *std::move(opened);
  return store_->LoadAll().status();
}

namespace {

constexpr std::size_t kMiB = 1 << 20;

v1::ExperimentSpec Spec(const std::string& name) {
  v1::ExperimentSpec spec;
  spec.set_name(name);
  spec.set_robot("worm5");
  spec.set_mode(v1::MODE_COEVOLUTION);
  spec.set_generations(7);
  spec.set_seed(42);
  spec.mutable_configuration_ga()->set_mutation_rate(0.15);
  return spec;
}

StoredExperiment NewExperiment(const std::string& name, v1::ExperimentState state = v1::CREATED,
                               const std::string& message = "", bool server_driven = false,
                               const std::string& owner = "") {
  StoredExperiment e;
  e.spec = Spec(name);
  e.owner = owner;
  e.state = state;
  e.status_message = message;
  e.server_driven = server_driven;
  return e;
}

// A tell whose evaluation is different for every seq; every third one failed.
StoredTell Tell(std::int64_t seq, std::uint64_t pair_id) {
  StoredTell t;
  t.seq = seq;
  t.pair_id = pair_id;
  t.evaluation.set_distance_cm(1.5 * static_cast<double>(seq) + 0.1);
  t.evaluation.set_simulated_s(12.5);
  t.evaluation.set_module_count(5);
  t.evaluation.add_sample_distances_cm(static_cast<double>(seq));
  t.evaluation.add_sample_distances_cm(-0.0);
  if (seq % 3 == 0) {
    t.evaluation.set_failed(true);
    t.evaluation.set_failure_reason("exploded");
  }
  return t;
}

Checkpoint MakeCheckpoint(std::int64_t after_seq) {
  Checkpoint c;
  c.after_seq = after_seq;
  c.state.set_seed(42);
  c.state.set_mode("coevolution");
  c.state.set_generation(static_cast<std::uint32_t>(after_seq));
  c.state.set_evaluations(static_cast<std::uint64_t>(after_seq));
  c.state.add_best_so_far(0.5 * static_cast<double>(after_seq));
  c.state.add_best_so_far(1e-300);
  return c;
}

// `c` with a history of `rows` rows, the same rows whatever `rows` (so a longer one extends a shorter).
Checkpoint WithHistory(Checkpoint c, int rows) {
  for (int i = 0; i < rows; ++i) {
    v1::GenerationStats* r = c.state.add_history();
    r->set_population(i % 2 == 0 ? v1::POPULATION_CONFIGURATION : v1::POPULATION_CONTROLLERS);
    r->set_generation(static_cast<std::uint32_t>(i / 2));
    r->set_evaluations(static_cast<std::uint64_t>(10 * (i + 1)));
    r->set_best(1.0 / (i + 3));
    r->set_mean(-0.0);
    r->set_best_so_far(1e-300 * i);
  }
  return c;
}

std::string Brief(const google::protobuf::Message& m) {
  std::string s = m.ShortDebugString();
  return s.size() > 300 ? s.substr(0, 300) + "..." : s;
}

// Bit for bit: the same serialization.
::testing::AssertionResult SameMessage(const google::protobuf::Message& want, const google::protobuf::Message& got) {
  if (want.SerializeAsString() == got.SerializeAsString()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "want " << Brief(want) << "\n got " << Brief(got);
}

void ExpectExperiment(const StoredExperiment& want, const StoredExperiment& got) {
  SCOPED_TRACE(want.id);
  EXPECT_EQ(got.id, want.id);
  EXPECT_EQ(got.created, want.created);
  EXPECT_TRUE(SameMessage(want.spec, got.spec));
  EXPECT_EQ(got.owner, want.owner);
  EXPECT_EQ(got.created_unix_s, want.created_unix_s);  // bit for bit
  EXPECT_EQ(got.state, want.state);
  EXPECT_EQ(got.status_message, want.status_message);
  EXPECT_EQ(got.server_driven, want.server_driven);
  ASSERT_EQ(got.checkpoint.has_value(), want.checkpoint.has_value());
  if (want.checkpoint) {
    EXPECT_EQ(got.checkpoint->after_seq, want.checkpoint->after_seq);
    EXPECT_TRUE(SameMessage(want.checkpoint->state, got.checkpoint->state));
  }
}

void ExpectTells(const std::vector<StoredTell>& want, const std::vector<StoredTell>& got) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("tell ", i));
    EXPECT_EQ(got[i].seq, want[i].seq);
    EXPECT_EQ(got[i].pair_id, want[i].pair_id);
    EXPECT_TRUE(SameMessage(want[i].evaluation, got[i].evaluation));
  }
}

std::vector<StoredExperiment> All(ExperimentStore& store) {
  auto all = store.LoadAll();
  EXPECT_TRUE(all.ok()) << all.status();
  return all.ok() ? *std::move(all) : std::vector<StoredExperiment>{};
}

std::vector<StoredTell> Tells(ExperimentStore& store, const std::string& id, std::int64_t after_seq = 0) {
  auto tells = store.LoadTells(id, after_seq);
  EXPECT_TRUE(tells.ok()) << tells.status();
  return tells.ok() ? *std::move(tells) : std::vector<StoredTell>{};
}

std::vector<std::int64_t> Seqs(const std::vector<StoredTell>& tells) {
  std::vector<std::int64_t> seqs;
  for (const auto& t : tells) seqs.push_back(t.seq);
  return seqs;
}

StoredExperiment Created(ExperimentStore& store, StoredExperiment e) {
  auto s = store.Create(&e);
  EXPECT_TRUE(s.ok()) << s;
  return e;
}

// Commits to `e` its own state, message and flag, which the caller set as it wants them stored.
absl::Status CommitTo(ExperimentStore& store, const StoredExperiment& e, const std::vector<StoredTell>& tells,
                      const std::optional<Checkpoint>& checkpoint = std::nullopt) {
  return store.Commit(e.id, tells, checkpoint, e.state, e.status_message, e.server_driven);
}

}  // namespace

void StoreConformance::ExpectSameAfterReopen() {
  const auto before = All(store());
  std::vector<std::vector<StoredTell>> tells;
  for (const auto& e : before) tells.push_back(Tells(store(), e.id));
  auto reopened = Reopen();
  ASSERT_TRUE(reopened.ok()) << reopened;
  const auto after = All(store());
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    ExpectExperiment(before[i], after[i]);
    ExpectTells(tells[i], Tells(store(), after[i].id));
  }
}

// -- Create and ids ---------------------------------------------------------------------------

TEST_P(StoreConformance, StartsEmpty) {
  EXPECT_TRUE(All(store()).empty());
  EXPECT_TRUE(Tells(store(), "exp-1").empty());
}

TEST_P(StoreConformance, CreateGivesRandomIdsAndCreationNumbersCountingFromOne) {
  std::set<std::string> ids;
  for (int n = 1; n <= 3; ++n) {
    auto e = NewExperiment(absl::StrCat("e", n));
    ASSERT_TRUE(store().Create(&e).ok());
    EXPECT_EQ(e.created, n);
    EXPECT_TRUE(IsRandomExperimentId(e.id)) << e.id;
    ids.insert(e.id);
  }
  EXPECT_EQ(ids.size(), 3u);
}

TEST_P(StoreConformance, TwoFreshStoresGiveDifferentIds) {
  // The same creations on fresh storage elsewhere: same creation numbers, other ids, so that an
  // id learnt from one server (or a guess from the order of creation) names nothing on another.
  std::string dir = (std::filesystem::path(::testing::TempDir()) / ("coevo-store-" + std::string(6, 'X'))).string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr) << dir << ": " << std::strerror(errno);
  auto other = GetParam().open(dir);
  ASSERT_TRUE(other.ok()) << other.status();
  std::vector<StoredExperiment> mine, theirs;
  for (int n = 1; n <= 3; ++n) {
    mine.push_back(Created(store(), NewExperiment("same")));
    theirs.push_back(Created(**other, NewExperiment("same")));
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(mine[i].created, theirs[i].created);
    for (int j = 0; j < 3; ++j) EXPECT_NE(mine[i].id, theirs[j].id);
  }
  other->reset();
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

TEST_P(StoreConformance, IdsAreNeverReusedAfterDelete) {
  std::set<std::string> given;
  std::vector<StoredExperiment> e;
  auto create = [&] {
    e.push_back(Created(store(), NewExperiment("e")));
    EXPECT_TRUE(given.insert(e.back().id).second) << e.back().id << " given twice";
    return e.back();
  };
  for (int n = 1; n <= 3; ++n) create();
  // The latest one too: its number must not come back.
  ASSERT_TRUE(store().Delete(e[2].id).ok());
  ASSERT_TRUE(store().Delete(e[0].id).ok());
  EXPECT_EQ(create().created, 4);
  ASSERT_TRUE(Reopen().ok());
  EXPECT_EQ(create().created, 5);
  // Not even once the storage holds no experiment at all.
  for (int i : {1, 3, 4}) ASSERT_TRUE(store().Delete(e[i].id).ok());
  ASSERT_TRUE(All(store()).empty());
  ASSERT_TRUE(Reopen().ok());
  const auto last = create();
  EXPECT_EQ(last.created, 6);
  // The deleted ones are gone for good: nothing is found under their ids.
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(Tells(store(), e[i].id).empty());
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].id, last.id);
}

TEST_P(StoreConformance, CreateStoresTheRecordButNoCheckpoint) {
  auto e = NewExperiment("x", v1::RUNNING, "given at creation", true, "alice");
  e.created_unix_s = 1798070400.123456789;  // a creation time with every digit of a double
  e.checkpoint = MakeCheckpoint(5);
  e = Created(store(), e);
  StoredExperiment want = e;
  want.checkpoint.reset();
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(want, all[0]);
  EXPECT_TRUE(Tells(store(), e.id).empty());
  ExpectSameAfterReopen();
}

// -- LoadAll ----------------------------------------------------------------------------------

TEST_P(StoreConformance, LoadAllGivesEveryExperimentInCreationOrderAsLastCommitted) {
  // Twelve with random ids: creation order is not the order of the ids (as strings or otherwise).
  std::vector<StoredExperiment> want;
  for (int n = 1; n <= 12; ++n) {
    want.push_back(Created(store(), NewExperiment(absl::StrCat("e", n), n % 2 ? v1::CREATED : v1::RUNNING,
                                                  absl::StrCat("message ", n), n % 3 == 0,
                                                  n % 4 == 0 ? "" : absl::StrCat("owner ", n % 3))));
  }
  ASSERT_TRUE(store().Delete(want[4].id).ok());
  want.erase(want.begin() + 4);
  // Last committed: state, message (UTF-8), flag and checkpoint.
  StoredExperiment& e = want[1];
  e.state = v1::FAILED;
  e.status_message = "arrêté : génome — invalide";
  e.server_driven = true;
  e.checkpoint = MakeCheckpoint(2);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 11), Tell(2, 12)}, e.checkpoint).ok());

  const auto all = All(store());
  ASSERT_EQ(all.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) ExpectExperiment(want[i], all[i]);
  ExpectSameAfterReopen();
}

// -- Commit -----------------------------------------------------------------------------------

TEST_P(StoreConformance, CommitStoresTellsCheckpointAndStateTogether) {
  auto e = Created(store(), NewExperiment("x"));
  const std::vector<StoredTell> tells = {Tell(1, 101), Tell(2, 102), Tell(3, 103)};
  e.state = v1::RUNNING;
  e.status_message = "generation 1";
  e.server_driven = true;
  e.checkpoint = MakeCheckpoint(3);
  auto s = CommitTo(store(), e, tells, e.checkpoint);
  ASSERT_TRUE(s.ok()) << s;
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(e, all[0]);
  ExpectTells(tells, Tells(store(), e.id));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, ACommitOfStateAloneKeepsTellsAndCheckpoint) {
  auto e = Created(store(), NewExperiment("x", v1::RUNNING, "", true, "bob"));
  e.checkpoint = MakeCheckpoint(2);
  const std::vector<StoredTell> tells = {Tell(1, 101), Tell(2, 102)};
  ASSERT_TRUE(CommitTo(store(), e, tells, e.checkpoint).ok());
  // Each mutable field alone, then all three, then a change undone.
  auto expect_stored = [&] {
    const auto all = All(store());
    ASSERT_EQ(all.size(), 1u);
    ExpectExperiment(e, all[0]);
    ExpectTells(tells, Tells(store(), e.id));
  };
  e.state = v1::CANCELLED;
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  expect_stored();
  e.status_message = "cancelled by a client";
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  expect_stored();
  e.server_driven = false;
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  expect_stored();
  e.state = v1::COMPLETED;
  e.status_message = "";
  e.server_driven = true;
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  expect_stored();
  // A change and, with no load in between, back to the values before it.
  e.state = v1::FAILED;
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  e.state = v1::COMPLETED;
  ASSERT_TRUE(CommitTo(store(), e, {}).ok());
  expect_stored();
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, ACommitThatChangesNothingIsOk) {
  auto e = Created(store(), NewExperiment("x"));
  EXPECT_TRUE(CommitTo(store(), e, {}).ok());
  e.state = v1::RUNNING;
  e.checkpoint = MakeCheckpoint(1);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 7)}, e.checkpoint).ok());
  EXPECT_TRUE(CommitTo(store(), e, {}).ok());
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(e, all[0]);
  ExpectTells({Tell(1, 7)}, Tells(store(), e.id));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, TheLatestCheckpointWins) {
  auto e = Created(store(), NewExperiment("x", v1::RUNNING));
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1), Tell(2, 2)}, MakeCheckpoint(2)).ok());
  ASSERT_TRUE(CommitTo(store(), e, {Tell(3, 3), Tell(4, 4)}, MakeCheckpoint(4)).ok());
  e.checkpoint = MakeCheckpoint(4);
  ExpectExperiment(e, All(store()).at(0));
  // A commit without one keeps it.
  ASSERT_TRUE(CommitTo(store(), e, {Tell(5, 5)}).ok());
  ExpectExperiment(e, All(store()).at(0));
  ExpectSameAfterReopen();
  // One without tells replaces it too.
  e.checkpoint = MakeCheckpoint(5);
  ASSERT_TRUE(CommitTo(store(), e, {}, e.checkpoint).ok());
  ExpectExperiment(e, All(store()).at(0));
  EXPECT_EQ(Seqs(Tells(store(), e.id)), (std::vector<std::int64_t>{1, 2, 3, 4, 5}));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, AFailedCommitStoresNothingOfIt) {
  auto e = Created(store(), NewExperiment("x"));
  e.state = v1::RUNNING;
  e.status_message = "generation 1";
  e.checkpoint = MakeCheckpoint(2);
  const std::vector<StoredTell> tells = {Tell(1, 101), Tell(2, 102)};
  ASSERT_TRUE(CommitTo(store(), e, tells, e.checkpoint).ok());
  auto expect_unchanged = [&] {
    const auto all = All(store());
    ASSERT_EQ(all.size(), 1u);
    ExpectExperiment(e, all[0]);
    ExpectTells(tells, Tells(store(), e.id));
  };
  // Each commit carries a good tell, a new checkpoint and a new state along with the bad tell.
  const struct {
    const char* what;
    std::vector<StoredTell> tells;
  } bad[] = {
      {"a stored seq", {Tell(3, 103), Tell(2, 999)}},
      {"a stored pair id", {Tell(3, 103), Tell(4, 101)}},
      {"a seq twice in the commit", {Tell(3, 103), Tell(3, 104)}},
      {"a pair id twice in the commit", {Tell(3, 103), Tell(4, 103)}},
  };
  for (const auto& b : bad) {
    SCOPED_TRACE(b.what);
    EXPECT_FALSE(store().Commit(e.id, b.tells, MakeCheckpoint(4), v1::COMPLETED, "done", true).ok());
    expect_unchanged();
  }
  // The store goes on.
  e.state = v1::COMPLETED;
  e.checkpoint = MakeCheckpoint(3);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(3, 103)}, e.checkpoint).ok());
  ExpectExperiment(e, All(store()).at(0));
  EXPECT_EQ(Seqs(Tells(store(), e.id)), (std::vector<std::int64_t>{1, 2, 3}));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, CommitToAnExperimentNeverCreatedIsNotFound) {
  Created(store(), NewExperiment("x"));
  for (const char* id : {"exp-2", "exp-0", "", "nonsense"}) {
    SCOPED_TRACE(id);
    EXPECT_EQ(store().Commit(id, {Tell(1, 1)}, MakeCheckpoint(1), v1::RUNNING, "", false).code(),
              absl::StatusCode::kNotFound);
    // Even one that would change nothing.
    EXPECT_EQ(store().Commit(id, {}, std::nullopt, v1::CREATED, "", false).code(), absl::StatusCode::kNotFound);
    EXPECT_TRUE(Tells(store(), id).empty());
  }
  EXPECT_EQ(All(store()).size(), 1u);
  EXPECT_EQ(Created(store(), NewExperiment("y")).created, 2);
}

TEST_P(StoreConformance, CommitToADeletedExperimentIsNotFound) {
  auto e = Created(store(), NewExperiment("x"));
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1)}).ok());
  ASSERT_TRUE(store().Delete(e.id).ok());
  EXPECT_EQ(CommitTo(store(), e, {Tell(2, 2)}).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(CommitTo(store(), e, {}).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(CommitTo(store(), e, {}, MakeCheckpoint(1)).code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Tells(store(), e.id).empty());
  EXPECT_TRUE(All(store()).empty());
}

// -- LoadTells --------------------------------------------------------------------------------

TEST_P(StoreConformance, LoadTellsGivesTheTellsAfterASeqInSeqOrder) {
  auto a = Created(store(), NewExperiment("a", v1::RUNNING));
  auto b = Created(store(), NewExperiment("b", v1::RUNNING));
  // Interleaved commits; b uses a's pair ids (unique within an experiment only); a's last
  // commit lists its tells out of order.
  ASSERT_TRUE(CommitTo(store(), a, {Tell(1, 101), Tell(2, 102)}).ok());
  ASSERT_TRUE(CommitTo(store(), b, {Tell(1, 101)}).ok());
  ASSERT_TRUE(CommitTo(store(), a, {Tell(3, 103)}).ok());
  ASSERT_TRUE(CommitTo(store(), a, {Tell(5, 105), Tell(4, 104)}).ok());
  ASSERT_TRUE(CommitTo(store(), b, {Tell(2, 102)}).ok());

  ExpectTells({Tell(1, 101), Tell(2, 102), Tell(3, 103), Tell(4, 104), Tell(5, 105)}, Tells(store(), a.id));
  ExpectTells({Tell(3, 103), Tell(4, 104), Tell(5, 105)}, Tells(store(), a.id, 2));
  EXPECT_TRUE(Tells(store(), a.id, 5).empty());
  EXPECT_TRUE(Tells(store(), a.id, 99).empty());
  ExpectTells({Tell(1, 101), Tell(2, 102)}, Tells(store(), b.id));
  ExpectTells({Tell(2, 102)}, Tells(store(), b.id, 1));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, LoadTellsOfAnIdWithoutExperimentIsEmpty) {
  EXPECT_TRUE(Tells(store(), "exp-99").empty());
  auto e = Created(store(), NewExperiment("x"));
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1), Tell(2, 2)}).ok());
  ASSERT_TRUE(store().Delete(e.id).ok());
  EXPECT_TRUE(Tells(store(), e.id).empty());
}

// -- History ----------------------------------------------------------------------------------

TEST_P(StoreConformance, ACheckpointsHistoryComesBackWholeAsItGrows) {
  auto a = Created(store(), NewExperiment("a", v1::RUNNING));
  auto b = Created(store(), NewExperiment("b", v1::RUNNING));
  b.checkpoint = WithHistory(MakeCheckpoint(1), 2);
  ASSERT_TRUE(CommitTo(store(), b, {Tell(1, 1)}, b.checkpoint).ok());
  for (auto [seq, rows] : {std::pair{2, 3}, {4, 7}, {5, 7}, {6, 8}}) {
    SCOPED_TRACE(rows);
    a.checkpoint = WithHistory(MakeCheckpoint(seq), rows);
    ASSERT_TRUE(CommitTo(store(), a, {Tell(seq, seq)}, a.checkpoint).ok());
    const auto all = All(store());
    ASSERT_EQ(all.size(), 2u);
    ExpectExperiment(a, all[0]);
    ExpectExperiment(b, all[1]);  // the other's rows stay its own
    ExpectSameAfterReopen();
  }
  // A commit without a checkpoint keeps the history with the checkpoint.
  ASSERT_TRUE(CommitTo(store(), a, {Tell(7, 7)}).ok());
  ExpectExperiment(a, All(store()).at(0));
}

TEST_P(StoreConformance, ACheckpointWithFewerHistoryRowsThanTheStoredOneFailsWhole) {
  auto e = Created(store(), NewExperiment("x", v1::RUNNING));
  e.checkpoint = WithHistory(MakeCheckpoint(2), 5);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1), Tell(2, 2)}, e.checkpoint).ok());
  auto s = store().Commit(e.id, {Tell(3, 3)}, WithHistory(MakeCheckpoint(3), 4), v1::COMPLETED, "done", true);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
  ExpectExperiment(e, All(store()).at(0));
  EXPECT_EQ(Seqs(Tells(store(), e.id)), (std::vector<std::int64_t>{1, 2}));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, ACheckpointMayLeaveOutTheHistoryRowsStoredAlready) {
  auto e = Created(store(), NewExperiment("x", v1::RUNNING));
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1)}, WithHistory(MakeCheckpoint(1), 3)).ok());
  // `whole` with only its rows from `from` on.
  auto from_row = [](Checkpoint whole, int from) {
    whole.state.mutable_history()->DeleteSubrange(0, from);
    whole.history_from = from;
    return whole;
  };
  // Rows 3 to 5 only, then rows 2 to 7 (row 2 again, as stored).
  e.checkpoint = WithHistory(MakeCheckpoint(2), 6);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(2, 2)}, from_row(*e.checkpoint, 3)).ok());
  ExpectExperiment(e, All(store()).at(0));
  e.checkpoint = WithHistory(MakeCheckpoint(3), 8);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(3, 3)}, from_row(*e.checkpoint, 2)).ok());
  ExpectExperiment(e, All(store()).at(0));
  EXPECT_EQ(All(store()).at(0).checkpoint->history_from, 0);
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, ACheckpointWhoseHistoryStartsPastTheStoredRowsFailsWhole) {
  auto e = Created(store(), NewExperiment("x", v1::RUNNING));
  e.checkpoint = WithHistory(MakeCheckpoint(1), 2);
  ASSERT_TRUE(CommitTo(store(), e, {Tell(1, 1)}, e.checkpoint).ok());
  Checkpoint gap = WithHistory(MakeCheckpoint(2), 2);
  gap.history_from = 3;  // row 2 would be missing
  auto s = store().Commit(e.id, {Tell(2, 2)}, gap, v1::COMPLETED, "done", true);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
  ExpectExperiment(e, All(store()).at(0));
  EXPECT_EQ(Seqs(Tells(store(), e.id)), (std::vector<std::int64_t>{1}));
}

TEST_P(StoreConformance, ADeletedExperimentTakesItsHistoryWithIt) {
  auto a = Created(store(), NewExperiment("a", v1::RUNNING));
  ASSERT_TRUE(CommitTo(store(), a, {Tell(1, 1)}, WithHistory(MakeCheckpoint(1), 6)).ok());
  ASSERT_TRUE(store().Delete(a.id).ok());
  auto b = Created(store(), NewExperiment("b", v1::RUNNING));
  b.checkpoint = WithHistory(MakeCheckpoint(1), 2);
  ASSERT_TRUE(CommitTo(store(), b, {Tell(1, 1)}, b.checkpoint).ok());
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(b, all[0]);
  ExpectSameAfterReopen();
}

// -- Delete -----------------------------------------------------------------------------------

TEST_P(StoreConformance, DeleteRemovesTheExperimentItsTellsAndItsCheckpoint) {
  auto a = Created(store(), NewExperiment("a", v1::RUNNING));
  auto b = Created(store(), NewExperiment("b", v1::RUNNING));
  b.checkpoint = MakeCheckpoint(2);
  for (auto* e : {&a, &b}) ASSERT_TRUE(CommitTo(store(), *e, {Tell(1, 1), Tell(2, 2)}, MakeCheckpoint(2)).ok());
  ASSERT_TRUE(store().Delete(a.id).ok());
  auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(b, all[0]);
  EXPECT_TRUE(Tells(store(), a.id).empty());
  ExpectTells({Tell(1, 1), Tell(2, 2)}, Tells(store(), b.id));
  ExpectSameAfterReopen();
  // A new experiment starts with nothing of the deleted one.
  const auto c = Created(store(), NewExperiment("c"));
  all = All(store());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_FALSE(all[1].checkpoint.has_value());
  EXPECT_TRUE(Tells(store(), c.id).empty());
}

TEST_P(StoreConformance, DeleteOfAnIdWithoutExperimentIsOk) {
  EXPECT_TRUE(store().Delete("exp-7").ok());
  const auto e = Created(store(), NewExperiment("x"));
  EXPECT_TRUE(store().Delete(e.id).ok());
  EXPECT_TRUE(store().Delete(e.id).ok());
  EXPECT_TRUE(All(store()).empty());
}

// -- Size --------------------------------------------------------------------------------------

TEST_P(StoreConformance, SizeGrowsWithTheRecordsCommittedAndADeleteFreesRoomForNewOnes) {
  const auto empty = store().SizeBytes();
  ASSERT_TRUE(empty.ok()) << empty.status();
  auto a = Created(store(), NewExperiment("a", v1::RUNNING));
  std::vector<StoredTell> tells;
  for (int i = 1; i <= 10000; ++i) tells.push_back(Tell(i, static_cast<std::uint64_t>(i)));
  ASSERT_TRUE(CommitTo(store(), a, tells).ok());
  const auto full = store().SizeBytes();
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_GT(*full, *empty + 10000 * 8) << "10000 tells of at least two 8-byte numbers each";
  // Once a is deleted, the same records again take no more than they did.
  ASSERT_TRUE(store().Delete(a.id).ok());
  auto b = Created(store(), NewExperiment("b", v1::RUNNING));
  ASSERT_TRUE(CommitTo(store(), b, tells).ok());
  const auto again = store().SizeBytes();
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_LE(*again, *full + *full / 10);
}

// -- Reopening, sizes, threads ----------------------------------------------------------------

TEST_P(StoreConformance, AReopenedStoreGoesOnWhereTheOldOneStopped) {
  auto a = Created(store(), NewExperiment("a", v1::RUNNING, "", true));
  Created(store(), NewExperiment("b"));
  ASSERT_TRUE(CommitTo(store(), a, {Tell(1, 1), Tell(2, 2)}, MakeCheckpoint(2)).ok());
  ASSERT_TRUE(CommitTo(store(), a, {Tell(3, 3)}).ok());
  ExpectSameAfterReopen();
  // Loaded, the experiments of the earlier session take commits.
  a.state = v1::COMPLETED;
  a.status_message = "budget spent";
  a.checkpoint = MakeCheckpoint(4);
  auto s = CommitTo(store(), a, {Tell(4, 4)}, a.checkpoint);
  ASSERT_TRUE(s.ok()) << s;
  ExpectExperiment(a, All(store()).at(0));
  EXPECT_EQ(Seqs(Tells(store(), a.id)), (std::vector<std::int64_t>{1, 2, 3, 4}));
  EXPECT_EQ(Created(store(), NewExperiment("c")).created, 3);
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, LargeRecordsRoundTrip) {
  // Just under the 64 MiB of the contract for the checkpoint, 8 MiB for the spec and a tell.
  auto e = NewExperiment(std::string(8 * kMiB, 'n'), v1::RUNNING);
  e = Created(store(), e);
  e.checkpoint = MakeCheckpoint(1);
  const int values = static_cast<int>(8 * kMiB - 1024);  // doubles, packed
  e.checkpoint->state.mutable_best_so_far()->Reserve(values);
  for (int i = 0; i < values; ++i) e.checkpoint->state.add_best_so_far(i * 0.25);
  StoredTell tell = Tell(1, 1);
  for (std::size_t i = 0; i < kMiB; ++i) tell.evaluation.add_sample_distances_cm(static_cast<double>(i));
  ASSERT_GT(e.checkpoint->state.ByteSizeLong(), 63 * kMiB);
  auto s = CommitTo(store(), e, {tell}, e.checkpoint);
  ASSERT_TRUE(s.ok()) << s;
  const auto all = All(store());
  ASSERT_EQ(all.size(), 1u);
  ExpectExperiment(e, all[0]);
  ExpectTells({tell}, Tells(store(), e.id));
  ExpectSameAfterReopen();
}

TEST_P(StoreConformance, CallsFromSeveralThreadsAtOnce) {
  constexpr int kThreads = 4;
  constexpr int kCommits = 20;
  std::vector<std::string> ids(kThreads);
  std::vector<std::vector<absl::Status>> failures(kThreads);
  std::atomic<bool> writing{true};
  std::vector<absl::Status> reader_failures;
  // A reader loads everything meanwhile, as the registry does after a failed commit.
  std::thread reader([&] {
    while (writing.load()) {
      if (auto all = store().LoadAll(); !all.ok()) reader_failures.push_back(all.status());
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // lets the writers have the store
    }
  });
  std::vector<std::thread> writers;
  for (int t = 0; t < kThreads; ++t) {
    writers.emplace_back([&, t] {
      auto e = NewExperiment(absl::StrCat("thread ", t), v1::RUNNING, "", t % 2 == 1);
      if (auto s = store().Create(&e); !s.ok()) {
        failures[t].push_back(s);
        return;
      }
      ids[t] = e.id;
      for (int i = 1; i <= kCommits; ++i) {
        std::optional<Checkpoint> checkpoint;
        if (i % 5 == 0) checkpoint = MakeCheckpoint(i);
        if (auto s = CommitTo(store(), e, {Tell(i, 1000 + i)}, checkpoint); !s.ok()) failures[t].push_back(s);
        if (auto tells = store().LoadTells(e.id, i - 1); !tells.ok() || tells->size() != 1) {
          failures[t].push_back(absl::InternalError(absl::StrCat("tell ", i, " not read back")));
        }
      }
    });
  }
  for (auto& w : writers) w.join();
  writing = false;
  reader.join();
  for (const auto& s : reader_failures) ADD_FAILURE() << "LoadAll: " << s;
  for (int t = 0; t < kThreads; ++t) {
    for (const auto& s : failures[t]) ADD_FAILURE() << "thread " << t << ": " << s;
  }
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), static_cast<std::size_t>(kThreads));
  const auto all = All(store());
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kThreads));
  for (const auto& e : all) {
    SCOPED_TRACE(e.id);
    ASSERT_TRUE(e.checkpoint.has_value());
    EXPECT_EQ(e.checkpoint->after_seq, kCommits);
    EXPECT_EQ(Tells(store(), e.id).size(), static_cast<std::size_t>(kCommits));
  }
  ExpectSameAfterReopen();
}

}  // namespace coevo::api::testing
