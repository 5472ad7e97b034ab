// The experiments of a coevo service, read through its gRPC API as any client does.
//
// The experiments list is refreshed every `refresh_s` while a page asked for it in the last
// `idle_s` (no page open: no call), and an experiment is followed while a page asked about it in
// the last `unfollow_s`. An experiment whose page is open is followed by one Watch
// stream, whatever the number of pages showing it: the stream brings each generation's row once,
// and pages take the rows after their cursor from memory, never the whole history again.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "cpp/client.h"
#include "dashboard/rows.h"
#include "dashboard/source.h"

namespace coevo::dashboard {

// Re-simulates a best pair at the check physics (half the timestep, three times the solver
// iterations) and returns it with `check` and `kept_fraction` set: what `coevo run` writes into
// best.json when a run ends, and what the service does not keep. Given by the program that
// assembles the dashboard (it holds the physics); unset: no kept share for the service's rows.
using CheckBest = std::function<absl::StatusOr<v1::RunBest>(const v1::ExperimentSpec& resolved, const v1::RunBest& best)>;

struct ServiceSourceOptions {
  std::string target;  // for messages: "the coevo service at TARGET"
  double refresh_s = 1;
  double idle_s = 15;
  // A followed experiment that no page asked about for this long is no longer watched (its next
  // page follows it again): a dashboard left open for days does not hold a stream per
  // experiment ever shown.
  double unfollow_s = 120;
  // The Watch streams' WatchRequest.min_interval_s: rows come in batches at most this often, so
  // the service takes one snapshot of a fast experiment per batch, not one per generation.
  double watch_interval_s = 0.25;
  CheckBest check_best;
};

class ServiceSource : public Source {
 public:
  ServiceSource(std::unique_ptr<client::Client> client, ServiceSourceOptions options);
  ~ServiceSource() override;

  bool Owns(const std::string& id) const override;
  absl::StatusOr<std::vector<ExperimentRow>> List() override;
  absl::StatusOr<ExperimentDetail> Detail(const std::string& id) override;
  absl::StatusOr<HistoryPage> History(const std::string& id, int after, absl::Duration wait) override;
  absl::StatusOr<std::string> HistoryCsv(const std::string& id) override;
  absl::StatusOr<BestPairToReplay> Best(const std::string& id) override;
  absl::Status Cancel(const std::string& id) override;
  absl::Status Delete(const std::string& id) override;
  void Stop() override;

 private:
  // One experiment followed by a Watch stream.
  struct Watched {
    std::vector<v1::GenerationStats> rows;
    ExperimentRow row;  // from the stream's latest experiment, made once for every page
    bool has_row = false;
    bool done = false;
    bool seeded = false;     // the history so far is in (one GetExperiment), the stream follows it
    bool streaming = false;  // a watcher thread is on it
    double asked_at = 0;     // the last page request for it: unasked for `unfollow_s`, it is let go
    bool letting_go = false;  // the stream is being let go: a request now follows it again after
    bool asked_while_letting_go = false;
    int waiting = 0;  // page requests waiting for its rows now: it is asked for, never let go
    absl::Status error;      // the stream's end, when it ended badly
  };
  struct BestSeen {
    double distance_cm = -1;
    bool ended = false;
    v1::RunBest best;
  };

  absl::Status Explain(const absl::Status& status) const;
  absl::Status RefreshList();
  void RefreshLoop();
  void WatchLoop(std::string id);
  // Starts a watcher for `id` unless one runs; one that ended badly is started anew.
  void Follow(const std::string& id) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void StartWatching(const std::string& id, Watched& w) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The row with what the dashboard measured (rate, time left, the best pair's figures).
  ExperimentRow Enrich(ExperimentRow row) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // RowFromExperiment with the spec's fields made once per experiment.
  ExperimentRow Row(const v1::Experiment& experiment) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Fetches the best pair (and its check once the experiment ended) when it changed.
  void UpdateBest(const v1::Experiment& experiment);
  static double Now();

  std::unique_ptr<client::Client> client_;
  const ServiceSourceOptions options_;

  absl::Mutex mu_;
  bool stopped_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<ExperimentRow> rows_ ABSL_GUARDED_BY(mu_);
  bool listed_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status list_status_ ABSL_GUARDED_BY(mu_);
  double list_wanted_at_ ABSL_GUARDED_BY(mu_) = -1e300;
  std::map<std::string, RateMeter> rates_ ABSL_GUARDED_BY(mu_);
  std::map<std::string, BestSeen> best_ ABSL_GUARDED_BY(mu_);
  std::map<std::string, ExperimentRow> spec_rows_ ABSL_GUARDED_BY(mu_);  // FillFromSpec, by id
  std::map<std::string, std::shared_ptr<Watched>> watched_ ABSL_GUARDED_BY(mu_);
  std::vector<std::thread> watchers_ ABSL_GUARDED_BY(mu_);
  std::thread refresher_;
};

}  // namespace coevo::dashboard
