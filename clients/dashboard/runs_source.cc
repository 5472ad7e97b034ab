#include "dashboard/runs_source.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "io/message_file.h"
#include "io/history_csv.h"

namespace coevo::dashboard {
namespace {

namespace fs = std::filesystem;

constexpr char kRunPrefix[] = "run:";
constexpr int kMaxDepth = 8;

double Now() { return absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()); }

// The file's modification time (seconds since the epoch); 0 when it is missing.
double ModifiedAt(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<double>(st.st_mtim.tv_sec) + st.st_mtim.tv_nsec * 1e-9;
}

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string StudyFile(const fs::path& dir) {
  for (const char* name : {"paper.md", "compare.md"}) {
    if (IsFile(dir / name)) return name;
  }
  return "";
}

}  // namespace

absl::StatusOr<std::unique_ptr<RunsSource>> RunsSource::Open(const std::string& root, RunsSourceOptions options) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return absl::NotFoundError(absl::StrCat("--runs ", root, ": not a directory"));
  return std::unique_ptr<RunsSource>(new RunsSource(fs::path(root).lexically_normal().string(), options));
}

bool RunsSource::Owns(const std::string& id) const { return absl::StartsWith(id, kRunPrefix); }

void RunsSource::Stop() {
  absl::MutexLock lock(&mu_);
  stopped_ = true;
}

RunsSource::Scan RunsSource::Rescan() {
  {
    absl::MutexLock lock(&mu_);
    if (Now() - scanned_at_ < options_.rescan_s) return scan_;
  }
  Scan scan;
  const fs::path root(root_);
  auto visit = [&](const fs::path& dir) {
    std::error_code ec;
    std::string rel = fs::relative(dir, root, ec).generic_string();
    if (ec || rel.empty()) rel = ".";
    if (IsFile(dir / "spec.json")) {
      scan.runs[absl::StrCat(kRunPrefix, rel)] = dir.string();
      return false;  // a run directory holds no other runs
    }
    if (!StudyFile(dir).empty()) scan.studies[rel] = dir.string();
    return true;
  };
  if (visit(root)) {
    std::error_code ec;
    fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
      if (!it->is_directory(ec) || it->is_symlink(ec)) {
        if (it->is_symlink(ec)) it.disable_recursion_pending();
        continue;
      }
      const std::string name = it->path().filename().string();
      if (it.depth() >= kMaxDepth || name == "node_modules" || absl::StartsWith(name, ".") || !visit(it->path())) {
        it.disable_recursion_pending();
      }
    }
  }
  absl::MutexLock lock(&mu_);
  scan_ = scan;
  scanned_at_ = Now();
  return scan;
}

absl::StatusOr<std::string> RunsSource::RunDir(const std::string& id) {
  Scan scan = Rescan();
  auto it = scan.runs.find(id);
  if (it == scan.runs.end()) return absl::NotFoundError(absl::StrCat("no run directory ", id, " under --runs ", root_));
  return it->second;
}

absl::StatusOr<ExperimentRow> RunsSource::ReadRow(const std::string& id, const std::string& dir) {
  v1::ExperimentSpec spec;
  if (auto s = io::ReadMessageFile(dir + "/spec.json", &spec); !s.ok()) return s;
  if (options_.resolve_spec) {
    if (auto resolved = options_.resolve_spec(spec); resolved.ok()) spec = *std::move(resolved);
  }
  ExperimentRow row;
  row.set_id(id);
  row.set_source("runs");
  FillFromSpec(spec, &row);
  row.set_started_unix_s(ModifiedAt(dir + "/spec.json"));
  v1::RunSummary summary;
  const bool has_summary = io::ReadMessageFile(dir + "/summary.json", &summary).ok();
  std::string history;
  std::vector<v1::GenerationStats> rows;
  if (io::ReadFile(dir + "/history.csv", &history).ok()) {
    auto parsed = io::ParseHistoryCsv(history, dir + "/history.csv");
    if (parsed.ok()) rows = *std::move(parsed);
  }
  if (!rows.empty()) {
    row.set_generation(rows.back().generation() + 1);
    row.set_evaluations(static_cast<double>(rows.back().evaluations()));
    for (const auto& r : rows) row.set_best_distance_cm(std::max(row.best_distance_cm(), r.best_so_far()));
  }
  const double changed = std::max(ModifiedAt(dir + "/history.csv"), ModifiedAt(dir + "/summary.json"));
  const std::string reason = has_summary ? summary.stop_reason() : "";
  if (reason == "generation_budget" || reason == "evaluation_budget" || reason == "converged") {
    row.set_state("completed");
  } else if (reason == "error") {
    row.set_state("failed");
    row.set_status_message(summary.stop_message());
  } else if (reason != "cancelled" && Now() - std::max(changed, row.started_unix_s()) < options_.running_s) {
    row.set_state("running");
  } else {
    row.set_state("stopped");
    row.set_status_message("interrupted: coevo run --resume continues it");
  }
  if (has_summary) {
    if (summary.best_distance_cm() > row.best_distance_cm()) row.set_best_distance_cm(summary.best_distance_cm());
    if (summary.has_best_kept_fraction()) row.set_kept_fraction(summary.best_kept_fraction());
    if (summary.best_peak_contact_impulse() > 0) row.set_peak_contact_impulse(summary.best_peak_contact_impulse());
    if (summary.wall_s() > 0) {
      absl::MutexLock lock(&mu_);
      rates_[id].Add(row.started_unix_s() + summary.wall_s(), static_cast<double>(summary.evaluations()));
      if (row.state() == "running" && summary.evaluations_per_s() > 0) {
        row.set_evaluations_per_s(summary.evaluations_per_s());
        if (auto left = TimeLeft(row, summary.evaluations_per_s())) row.set_time_left_s(*left);
      }
    }
  }
  return row;
}

absl::StatusOr<std::vector<ExperimentRow>> RunsSource::List() {
  Scan scan = Rescan();
  std::vector<ExperimentRow> rows;
  for (const auto& [id, dir] : scan.runs) {
    auto row = ReadRow(id, dir);
    if (row.ok()) rows.push_back(*std::move(row));
  }
  std::stable_sort(rows.begin(), rows.end(),
                   [](const ExperimentRow& a, const ExperimentRow& b) { return a.started_unix_s() < b.started_unix_s(); });
  return rows;
}

absl::StatusOr<ExperimentDetail> RunsSource::Detail(const std::string& id) {
  auto dir = RunDir(id);
  if (!dir.ok()) return dir.status();
  auto row = ReadRow(id, *dir);
  if (!row.ok()) return row.status();
  ExperimentDetail detail;
  *detail.mutable_row() = *row;
  if (auto s = io::ReadMessageFile(*dir + "/spec.json", detail.mutable_spec()); !s.ok()) return s;
  if (options_.resolve_spec) {
    if (auto resolved = options_.resolve_spec(detail.spec()); resolved.ok()) *detail.mutable_spec() = *std::move(resolved);
  }
  v1::RunBest best;
  if (io::ReadMessageFile(*dir + "/best.json", &best).ok()) *detail.mutable_best() = best;
  absl::MutexLock lock(&mu_);
  if (auto it = rates_.find(id); it != rates_.end()) {
    for (const auto& sample : it->second.history()) *detail.add_rates() = sample;
  }
  return detail;
}

absl::StatusOr<HistoryPage> RunsSource::History(const std::string& id, int after, absl::Duration wait) {
  if (after < 0) return absl::InvalidArgumentError("after: must not be negative");
  auto dir = RunDir(id);
  if (!dir.ok()) return dir.status();
  const absl::Time deadline = absl::Now() + wait;
  for (;;) {
    auto row = ReadRow(id, *dir);
    if (!row.ok()) return row.status();
    std::string text;
    std::vector<v1::GenerationStats> rows;
    if (io::ReadFile(*dir + "/history.csv", &text).ok()) {
      auto parsed = io::ParseHistoryCsv(text, *dir + "/history.csv");
      if (!parsed.ok()) return parsed.status();
      rows = *std::move(parsed);
    }
    const bool done = row->state() != "running";
    bool stopped;
    {
      absl::MutexLock lock(&mu_);
      stopped = stopped_;
    }
    if (static_cast<int>(rows.size()) > after || done || stopped || absl::Now() >= deadline) {
      HistoryPage page;
      page.set_id(id);
      page.set_after(static_cast<std::uint32_t>(after));
      page.set_next(static_cast<std::uint32_t>(std::max<std::size_t>(rows.size(), after)));
      AppendSeries(rows, after, &page);
      *page.mutable_experiment() = *row;
      // A stopped run may be resumed: the page keeps listening; a finished one is done.
      page.set_done(Ended(row->state()));
      return page;
    }
    absl::SleepFor(std::min(absl::Seconds(options_.poll_s), deadline - absl::Now()));
  }
}

absl::StatusOr<std::string> RunsSource::HistoryCsv(const std::string& id) {
  auto dir = RunDir(id);
  if (!dir.ok()) return dir.status();
  std::string text;
  if (auto s = io::ReadFile(*dir + "/history.csv", &text); !s.ok()) return s;
  return text;
}

absl::StatusOr<BestPairToReplay> RunsSource::Best(const std::string& id) {
  auto dir = RunDir(id);
  if (!dir.ok()) return dir.status();
  BestPairToReplay replay;
  if (auto s = io::ReadMessageFile(*dir + "/spec.json", &replay.spec); !s.ok()) return s;
  if (!IsFile(*dir + "/best.json")) {
    return absl::FailedPreconditionError(absl::StrCat(id, " has no best pair yet (best.json)"));
  }
  if (auto s = io::ReadMessageFile(*dir + "/best.json", &replay.best); !s.ok()) return s;
  replay.title = absl::StrCat(absl::StripPrefix(id, kRunPrefix), ": best pair, ", replay.best.evaluation().distance_cm(), " cm");
  return replay;
}

absl::Status RunsSource::Cancel(const std::string& id) {
  return absl::FailedPreconditionError(absl::StrCat(id, " is a run directory: stop its coevo run with Ctrl-C"));
}

absl::Status RunsSource::Delete(const std::string& id) {
  return absl::FailedPreconditionError(absl::StrCat(id, " is a run directory: the dashboard never deletes files"));
}

absl::StatusOr<std::vector<std::string>> RunsSource::Studies() {
  Scan scan = Rescan();
  std::vector<std::string> dirs;
  for (const auto& [rel, dir] : scan.studies) dirs.push_back(rel);
  return dirs;
}

absl::StatusOr<Study> RunsSource::ReadStudy(const std::string& rel) {
  Scan scan = Rescan();
  auto it = scan.studies.find(rel);
  if (it == scan.studies.end()) return absl::NotFoundError(absl::StrCat("no study directory ", rel, " under --runs ", root_));
  Study study;
  study.set_dir(rel);
  const fs::path dir(it->second);
  if (auto s = io::ReadFile((dir / StudyFile(dir)).string(), study.mutable_markdown()); !s.ok()) return s;
  std::error_code ec;
  std::vector<std::string> images;
  for (fs::directory_iterator f(dir, ec), end; !ec && f != end; f.increment(ec)) {
    if (f->is_regular_file(ec) && f->path().extension() == ".png") images.push_back(f->path().filename().string());
  }
  std::sort(images.begin(), images.end());
  for (auto& name : images) study.add_images(name);
  for (const auto& [id, run_dir] : scan.runs) {
    if (fs::path(run_dir).parent_path() == dir) study.add_runs(id);
  }
  return study;
}

absl::StatusOr<std::string> RunsSource::StudyImage(const std::string& rel, const std::string& name) {
  auto study = ReadStudy(rel);
  if (!study.ok()) return study.status();
  if (std::find(study->images().begin(), study->images().end(), name) == study->images().end()) {
    return absl::NotFoundError(absl::StrCat("no figure ", name, " in study ", rel));
  }
  const Scan scan = Rescan();
  auto dir = scan.studies.find(rel);
  if (dir == scan.studies.end()) return absl::NotFoundError(absl::StrCat("no study directory ", rel));
  std::string bytes;
  if (auto s = io::ReadFile((fs::path(dir->second) / name).string(), &bytes); !s.ok()) return s;
  return bytes;
}

}  // namespace coevo::dashboard
