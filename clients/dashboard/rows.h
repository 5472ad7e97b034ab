// The experiments table: rows made from the service's messages or from run directories, and the
// filter, sort and page the experiments page asks for. Pure functions, tested alone.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/service.pb.h"
#include "dashboard/dashboard.pb.h"

namespace coevo::dashboard {

// The row's fields that depend on the spec alone: name, robot, mode, optimizer, engine, budget,
// seed, group and its label.
void FillFromSpec(const v1::ExperimentSpec& resolved, ExperimentRow* row);
// A row of the service's experiment (without the fields only the dashboard measures: the rate,
// the time left, the best pair's check).
ExperimentRow RowFromExperiment(const v1::Experiment& experiment);
// The same, its spec's fields taken from `spec_row` (FillFromSpec of the same spec, made once:
// a spec never changes, and a followed experiment's row is made at every generation).
ExperimentRow RowFromExperiment(const v1::Experiment& experiment, const ExperimentRow& spec_row);
// "running" from RUNNING, and so on.
std::string StateLabel(v1::ExperimentState state);
bool Ended(const std::string& state_label);

// What the experiments page asks: rows whose text holds every word of `filter` (any case, in the
// id, name, owner, robot, mode, optimizer, engine or state), sorted by `sort` (a field of
// ExperimentRow; empty: creation order), `descending`, then `limit` rows from `offset`.
struct ListQuery {
  std::string filter;
  std::string sort;
  bool descending = false;
  int offset = 0;
  int limit = 50;
};
// INVALID_ARGUMENT names the query field: an unknown sort column, a negative offset, a limit
// outside 1..1000.
absl::StatusOr<ExperimentList> Query(const std::vector<ExperimentRow>& rows, const ListQuery& query);
absl::Status ValidateQuery(const ListQuery& query);

// History rows `after` onwards, as a column per field and population.
void AppendSeries(const std::vector<v1::GenerationStats>& rows, int after, HistoryPage* page);

// The rate over a window of (time, evaluations) samples, the dashboard's own observations.
struct Sample {
  double unix_s = 0;
  double evaluations = 0;
};
class RateMeter {
 public:
  // Keeps samples within `window_s` of the newest, and at most `max_kept` for the page's chart.
  explicit RateMeter(double window_s = 60, int max_kept = 600) : window_s_(window_s), max_kept_(max_kept) {}
  void Add(double unix_s, double evaluations);
  // Evaluations per second over the window; unset while no evaluation was seen in it (an
  // experiment just started, or stalled waiting for a client).
  std::optional<double> Rate() const;
  const std::vector<RateSample>& history() const { return history_; }

 private:
  double window_s_;
  int max_kept_;
  std::vector<Sample> window_;
  std::vector<RateSample> history_;
};

// Seconds left at `rate` for the evaluations or generations the row still has to go.
std::optional<double> TimeLeft(const ExperimentRow& row, std::optional<double> rate);

}  // namespace coevo::dashboard
