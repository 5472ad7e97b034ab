// Run directories under a folder, as TensorBoard reads a log directory: every directory below
// --runs that holds a spec.json (written first by `coevo run`, `paper` and `compare`), finished or
// still being written, and every study directory (one holding paper.md or compare.md).
// The files are read again when they change; a run still being written shows its new
// generations as `coevo run` rewrites its history.csv (atomically: never half a file).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "dashboard/rows.h"
#include "dashboard/source.h"

namespace coevo::dashboard {

struct RunsSourceOptions {
  double rescan_s = 1;   // the folder is walked again at most this often
  double running_s = 60; // a run whose files changed this recently, and that has not stopped, runs
  double poll_s = 0.2;   // how often a waiting History looks at history.csv
  // Fills a spec.json's defaults as this version resolves them (a run directory written before a
  // field existed lacks it, e.g. its physics engine); given by the program, which holds the
  // resolution rules. Unset, or failing: the spec as stored.
  std::function<absl::StatusOr<v1::ExperimentSpec>(const v1::ExperimentSpec&)> resolve_spec;
};


class RunsSource : public Source {
 public:
  // NOT_FOUND when `root` is not a readable directory.
  static absl::StatusOr<std::unique_ptr<RunsSource>> Open(const std::string& root, RunsSourceOptions options = {});

  bool Owns(const std::string& id) const override;
  absl::StatusOr<std::vector<ExperimentRow>> List() override;
  absl::StatusOr<ExperimentDetail> Detail(const std::string& id) override;
  absl::StatusOr<HistoryPage> History(const std::string& id, int after, absl::Duration wait) override;
  absl::StatusOr<std::string> HistoryCsv(const std::string& id) override;
  absl::StatusOr<BestPairToReplay> Best(const std::string& id) override;
  absl::Status Cancel(const std::string& id) override;
  absl::Status Delete(const std::string& id) override;
  void Stop() override;

  // Study directories under the root, by their path below it.
  absl::StatusOr<std::vector<std::string>> Studies();
  // NOT_FOUND for a directory that is not one of Studies().
  absl::StatusOr<Study> ReadStudy(const std::string& dir);
  // A figure of a study (a PNG its Study lists); NOT_FOUND otherwise.
  absl::StatusOr<std::string> StudyImage(const std::string& dir, const std::string& name);

 private:
  RunsSource(std::string root, RunsSourceOptions options) : root_(std::move(root)), options_(options) {}
  struct Scan {
    std::map<std::string, std::string> runs;     // id -> directory
    std::map<std::string, std::string> studies;  // path below the root -> directory
  };
  Scan Rescan() ABSL_LOCKS_EXCLUDED(mu_);
  // The directory of a run id this source listed; NOT_FOUND names the id otherwise.
  absl::StatusOr<std::string> RunDir(const std::string& id);
  absl::StatusOr<ExperimentRow> ReadRow(const std::string& id, const std::string& dir);

  const std::string root_;
  const RunsSourceOptions options_;
  absl::Mutex mu_;
  Scan scan_ ABSL_GUARDED_BY(mu_);
  double scanned_at_ ABSL_GUARDED_BY(mu_) = -1e300;
  bool stopped_ ABSL_GUARDED_BY(mu_) = false;
  std::map<std::string, RateMeter> rates_ ABSL_GUARDED_BY(mu_);
};

}  // namespace coevo::dashboard
