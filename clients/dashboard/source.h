// Where the dashboard's experiments come from: the gRPC service (ServiceSource) or run directories
// under a folder (RunsSource). Each keeps what the pages need in memory and refreshes it, so that
// a page asks the source, never the service or the disk directly: ten open pages cost the service
// one Watch stream per experiment shown, not ten.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "coevo/v1/experiment.pb.h"
#include "dashboard/dashboard.pb.h"

namespace coevo::dashboard {

// A best pair and what it needs to be re-simulated (the replay in 3D).
struct BestPairToReplay {
  v1::ExperimentSpec spec;  // resolved
  v1::RunBest best;
  std::string title;
};

class Source {
 public:
  virtual ~Source() = default;

  // Whether `id` is one of this source's ("run:..." for run directories).
  virtual bool Owns(const std::string& id) const = 0;
  // Every experiment, as last refreshed. UNAVAILABLE (the message says why, e.g. the server went
  // away) when the source cannot be read now.
  virtual absl::StatusOr<std::vector<ExperimentRow>> List() = 0;
  // NOT_FOUND names the id.
  virtual absl::StatusOr<ExperimentDetail> Detail(const std::string& id) = 0;
  // The history rows from `after` on (as columns), waiting up to `wait` for one when there is
  // none yet and the experiment has not ended: the cursor of a live page.
  virtual absl::StatusOr<HistoryPage> History(const std::string& id, int after, absl::Duration wait) = 0;
  // history.csv's text (the same columns as `coevo run` writes).
  virtual absl::StatusOr<std::string> HistoryCsv(const std::string& id) = 0;
  // FAILED_PRECONDITION while nothing succeeded.
  virtual absl::StatusOr<BestPairToReplay> Best(const std::string& id) = 0;
  // The service's CancelExperiment and DeleteExperiment (its ownership rules apply);
  // FAILED_PRECONDITION for a run directory, which the dashboard never changes.
  virtual absl::Status Cancel(const std::string& id) = 0;
  virtual absl::Status Delete(const std::string& id) = 0;
  // Ends background work (watch streams, refreshes): a waiting History returns.
  virtual void Stop() = 0;
};

}  // namespace coevo::dashboard
