#include "dashboard/service_source.h"

#include <cstdio>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "io/history_csv.h"

namespace coevo::dashboard {
namespace {

// Best pairs fetched per refresh: a first list of thousands of experiments is not held up.
constexpr int kBestFetchesPerRefresh = 40;

}  // namespace

ServiceSource::ServiceSource(std::unique_ptr<client::Client> client, ServiceSourceOptions options)
    : client_(std::move(client)), options_(std::move(options)) {
  refresher_ = std::thread([this] { RefreshLoop(); });
}

ServiceSource::~ServiceSource() { Stop(); }

void ServiceSource::Stop() {
  std::vector<std::thread> watchers;
  {
    absl::MutexLock lock(&mu_);
    if (stopped_ && !refresher_.joinable()) return;
    stopped_ = true;
    watchers.swap(watchers_);
  }
  client_->CancelStreams();
  if (refresher_.joinable()) refresher_.join();
  for (auto& t : watchers) t.join();
}

double ServiceSource::Now() { return absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()); }

bool ServiceSource::Owns(const std::string& id) const { return !absl::StartsWith(id, "run:"); }

absl::Status ServiceSource::Explain(const absl::Status& status) const {
  if (status.code() == absl::StatusCode::kUnavailable || status.code() == absl::StatusCode::kDeadlineExceeded) {
    return absl::UnavailableError(
        absl::StrCat("the coevo service at ", options_.target, " cannot be reached: ", status.message()));
  }
  return status;
}

absl::Status ServiceSource::RefreshList() {
  std::vector<v1::Experiment> experiments;
  v1::ListExperimentsRequest request;
  for (;;) {
    auto page = client_->ListExperimentsPage(request);
    if (!page.ok()) {
      absl::MutexLock lock(&mu_);
      list_status_ = Explain(page.status());
      listed_ = true;
      return list_status_;
    }
    for (auto& e : *page->mutable_experiments()) experiments.push_back(std::move(e));
    if (page->next_page_token().empty()) break;
    request.set_page_token(page->next_page_token());
  }
  int fetched = 0;
  for (const auto& e : experiments) {
    bool changed;
    {
      absl::MutexLock lock(&mu_);
      auto it = best_.find(e.id());
      changed = it == best_.end() || it->second.distance_cm != e.best_distance_cm() ||
                it->second.ended != Ended(StateLabel(e.state()));
    }
    if (changed && e.best_distance_cm() > 0 && fetched < kBestFetchesPerRefresh) {
      UpdateBest(e);
      ++fetched;
    }
  }
  const double now = Now();
  absl::MutexLock lock(&mu_);
  std::vector<ExperimentRow> rows;
  rows.reserve(experiments.size());
  std::map<std::string, RateMeter> rates;
  for (const auto& e : experiments) {
    auto meter = rates_.find(e.id());
    RateMeter& kept = rates[e.id()] = meter == rates_.end() ? RateMeter() : std::move(meter->second);
    if (!Ended(StateLabel(e.state()))) kept.Add(now, static_cast<double>(e.evaluations()));
    rows.push_back(Row(e));
  }
  rates_ = std::move(rates);  // deleted experiments drop out
  for (auto it = spec_rows_.begin(); it != spec_rows_.end();) {
    it = rates_.count(it->first) ? std::next(it) : spec_rows_.erase(it);
  }
  for (auto& row : rows) row = Enrich(std::move(row));
  rows_ = std::move(rows);
  list_status_ = absl::OkStatus();
  listed_ = true;
  return absl::OkStatus();
}

void ServiceSource::UpdateBest(const v1::Experiment& e) {
  BestSeen seen;
  seen.distance_cm = e.best_distance_cm();
  seen.ended = Ended(StateLabel(e.state()));
  auto best = client_->GetBest(e.id());
  if (!best.ok() || !best->has_best()) return;
  seen.best = best->best();
  if (seen.ended && options_.check_best) {
    auto checked = options_.check_best(e.spec(), seen.best);
    if (checked.ok()) {
      seen.best = *std::move(checked);
    } else {
      std::fprintf(stderr, "coevo dashboard: %s: the best pair at the check physics: %s\n", e.id().c_str(),
                   std::string(checked.status().message()).c_str());
    }
  }
  absl::MutexLock lock(&mu_);
  best_[e.id()] = std::move(seen);
}

ExperimentRow ServiceSource::Row(const v1::Experiment& e) {
  auto it = spec_rows_.find(e.id());
  if (it == spec_rows_.end()) {
    ExperimentRow spec_row;
    FillFromSpec(e.spec(), &spec_row);
    it = spec_rows_.emplace(e.id(), std::move(spec_row)).first;
  }
  return RowFromExperiment(e, it->second);
}

ExperimentRow ServiceSource::Enrich(ExperimentRow row) {
  std::optional<double> rate;
  if (auto it = rates_.find(row.id()); it != rates_.end()) rate = it->second.Rate();
  if (rate && !Ended(row.state())) row.set_evaluations_per_s(*rate);
  if (auto left = TimeLeft(row, rate)) row.set_time_left_s(*left);
  if (auto it = best_.find(row.id()); it != best_.end()) {
    const v1::RunBest& best = it->second.best;
    if (best.has_evaluation()) row.set_peak_contact_impulse(best.evaluation().peak_contact_impulse());
    if (best.has_kept_fraction()) row.set_kept_fraction(best.kept_fraction());
  }
  return row;
}

void ServiceSource::RefreshLoop() {
  for (;;) {
    bool wanted;
    {
      absl::MutexLock lock(&mu_);
      if (mu_.AwaitWithTimeout(absl::Condition(&stopped_), absl::Seconds(options_.refresh_s))) return;
      wanted = Now() - list_wanted_at_ < options_.idle_s;
    }
    if (wanted) (void)RefreshList();
  }
}

absl::StatusOr<std::vector<ExperimentRow>> ServiceSource::List() {
  bool first;
  {
    absl::MutexLock lock(&mu_);
    first = !listed_ || Now() - list_wanted_at_ >= options_.idle_s;  // the cache is stale
    list_wanted_at_ = Now();
  }
  if (first) (void)RefreshList();
  absl::MutexLock lock(&mu_);
  if (!list_status_.ok()) return list_status_;
  return rows_;
}

void ServiceSource::Follow(const std::string& id) {
  auto& w = watched_[id];
  if (w == nullptr) w = std::make_shared<Watched>();
  w->asked_at = Now();
  if (w->streaming && w->letting_go) w->asked_while_letting_go = true;  // WatchLoop follows it again
  if (w->streaming || stopped_ || w->done) return;
  if (!w->error.ok() && w->error.code() == absl::StatusCode::kNotFound) return;
  StartWatching(id, *w);
}

void ServiceSource::StartWatching(const std::string& id, Watched& w) {
  w.rows.clear();  // read again, in the same order
  w.seeded = false;
  w.error = absl::OkStatus();
  w.streaming = true;
  w.letting_go = w.asked_while_letting_go = false;
  watchers_.emplace_back([this, id] { WatchLoop(id); });
}

void ServiceSource::WatchLoop(std::string id) {
  std::shared_ptr<Watched> w;
  {
    absl::MutexLock lock(&mu_);
    w = watched_[id];
  }
  // The history so far in one reply, then the stream, whose first rows repeat it (the same rows in
  // the same order): they are skipped. An experiment that has ended is never watched.
  std::size_t skip = 0;
  auto seeded = client_->GetExperiment(id, /*include_history=*/true);
  {
    absl::MutexLock lock(&mu_);
    if (seeded.ok()) {
      w->rows.assign(seeded->history().begin(), seeded->history().end());
      skip = w->rows.size();
      w->row = Enrich(Row(*seeded));
      w->has_row = true;
      w->done = Ended(w->row.state());
    } else if (seeded.status().code() != absl::StatusCode::kResourceExhausted) {  // too large: the stream brings it
      w->error = Explain(seeded.status());
    }
    w->seeded = true;
    if (w->done || !w->error.ok()) {
      w->streaming = false;
      return;
    }
  }
  absl::Status status = client_->Watch(id, [&](const v1::Progress& progress) {
    const double now = Now();
    absl::MutexLock lock(&mu_);
    if (progress.has_row()) {
      if (skip > 0) {
        --skip;
      } else {
        w->rows.push_back(progress.row());
      }
    }
    if (progress.has_experiment()) {
      rates_[id].Add(now, static_cast<double>(progress.experiment().evaluations()));
      w->row = Enrich(Row(progress.experiment()));
      w->has_row = true;
    }
    if (progress.done()) w->done = true;
    if (!w->done && w->waiting == 0 && now - w->asked_at > options_.unfollow_s) {  // (an ended one keeps its rows)
      w->seeded = false;  // let go: the next page request follows it again from its history
      w->letting_go = true;
      return false;
    }
    return !stopped_;
  }, absl::Seconds(options_.watch_interval_s));
  absl::MutexLock lock(&mu_);
  w->streaming = false;
  if (!status.ok() && !w->done) w->error = Explain(status);
  // A page asked for it while the stream closed, found it streaming and waits for its history.
  if (w->asked_while_letting_go && !stopped_ && !w->done && w->error.ok()) StartWatching(id, *w);
}

absl::StatusOr<ExperimentDetail> ServiceSource::Detail(const std::string& id) {
  auto experiment = client_->GetExperiment(id);
  if (!experiment.ok()) return Explain(experiment.status());
  {
    absl::MutexLock lock(&mu_);
    Follow(id);
  }
  UpdateBest(*experiment);
  ExperimentDetail detail;
  absl::MutexLock lock(&mu_);
  *detail.mutable_row() = Enrich(Row(*experiment));
  *detail.mutable_spec() = experiment->spec();
  *detail.mutable_awaiting_proposals() = experiment->awaiting_proposals();
  *detail.mutable_leases() = experiment->leases();
  if (auto it = best_.find(id); it != best_.end() && it->second.best.has_pair()) *detail.mutable_best() = it->second.best;
  if (auto it = rates_.find(id); it != rates_.end()) {
    for (const auto& sample : it->second.history()) *detail.add_rates() = sample;
  }
  return detail;
}

absl::StatusOr<HistoryPage> ServiceSource::History(const std::string& id, int after, absl::Duration wait) {
  if (after < 0) return absl::InvalidArgumentError("after: must not be negative");
  std::shared_ptr<Watched> w;
  {
    absl::MutexLock lock(&mu_);
    Follow(id);
    w = watched_[id];
    // A page's first request waits for the history so far, whatever its `wait`.
    auto seeded = [&]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return stopped_ || w->seeded; };
    mu_.AwaitWithTimeout(absl::Condition(&seeded), absl::Seconds(30));
    auto ready = [&]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return stopped_ || w->done || !w->error.ok() || static_cast<int>(w->rows.size()) > after;
    };
    ++w->waiting;
    mu_.AwaitWithTimeout(absl::Condition(&ready), wait);
    --w->waiting;
    if (!w->error.ok()) return w->error;
    HistoryPage page;
    page.set_id(id);
    page.set_after(static_cast<std::uint32_t>(after));
    page.set_next(static_cast<std::uint32_t>(std::max<std::size_t>(w->rows.size(), after)));
    AppendSeries(w->rows, after, &page);
    if (w->has_row) {
      *page.mutable_experiment() = w->row;
    } else {
      page.mutable_experiment()->set_id(id);
    }
    page.set_done(w->done);
    return page;
  }
}

absl::StatusOr<std::string> ServiceSource::HistoryCsv(const std::string& id) {
  auto experiment = client_->GetExperiment(id, /*include_history=*/true);
  if (!experiment.ok()) return Explain(experiment.status());
  return io::HistoryCsv({experiment->history().begin(), experiment->history().end()});
}

absl::StatusOr<BestPairToReplay> ServiceSource::Best(const std::string& id) {
  auto experiment = client_->GetExperiment(id);
  if (!experiment.ok()) return Explain(experiment.status());
  auto best = client_->GetBest(id);
  if (!best.ok()) return Explain(best.status());
  if (!best->has_best()) {
    return absl::FailedPreconditionError(absl::StrCat("experiment ", id, " has no successful evaluation yet"));
  }
  BestPairToReplay replay;
  replay.spec = experiment->spec();
  replay.best = best->best();
  replay.title = absl::StrCat(experiment->spec().name().empty() ? id : experiment->spec().name(), ": best pair, ",
                              best->best().evaluation().distance_cm(), " cm");
  return replay;
}

absl::Status ServiceSource::Cancel(const std::string& id) { return Explain(client_->CancelExperiment(id).status()); }

absl::Status ServiceSource::Delete(const std::string& id) { return Explain(client_->DeleteExperiment(id)); }

}  // namespace coevo::dashboard
