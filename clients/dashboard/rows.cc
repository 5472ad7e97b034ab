#include "dashboard/rows.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "cpp/client.h"
#include "google/protobuf/descriptor.h"
#include "optimizers/controller_optimizers.h"

namespace coevo::dashboard {
namespace {

// "MODE_COEVOLUTION" -> "coevolution": an enum value's name without its prefix, in lower case.
std::string EnumLabel(const std::string& name, absl::string_view prefix) {
  return absl::AsciiStrToLower(absl::StripPrefix(name, prefix));
}

std::string SearchText(const ExperimentRow& row) {
  return absl::AsciiStrToLower(absl::StrJoin({row.id(), row.name(), row.owner(), row.robot(), row.mode(),
                                              row.controller_optimizer(), row.engine(), row.state(),
                                              row.group_label()},
                                             " "));
}

// Orders two rows by one field (numbers as numbers, unset optional numbers last).
bool Less(const ExperimentRow& a, const ExperimentRow& b, const google::protobuf::FieldDescriptor* field) {
  const auto* reflection = ExperimentRow::GetReflection();
  using Type = google::protobuf::FieldDescriptor::CppType;
  if (field->has_presence()) {
    const bool has_a = reflection->HasField(a, field), has_b = reflection->HasField(b, field);
    if (has_a != has_b) return has_a;
    if (!has_a) return false;
  }
  switch (field->cpp_type()) {
    case Type::CPPTYPE_STRING:
      return reflection->GetString(a, field) < reflection->GetString(b, field);
    case Type::CPPTYPE_DOUBLE:
      return reflection->GetDouble(a, field) < reflection->GetDouble(b, field);
    case Type::CPPTYPE_UINT32:
      return reflection->GetUInt32(a, field) < reflection->GetUInt32(b, field);
    case Type::CPPTYPE_UINT64:
      return reflection->GetUInt64(a, field) < reflection->GetUInt64(b, field);
    default:
      return false;
  }
}

const google::protobuf::FieldDescriptor* SortField(const std::string& name) {
  const auto* field = ExperimentRow::descriptor()->FindFieldByName(name);
  if (field == nullptr || field->is_repeated()) return nullptr;
  return field;
}

}  // namespace

std::string StateLabel(v1::ExperimentState state) {
  return state == v1::EXPERIMENT_STATE_UNSPECIFIED ? "unknown" : absl::AsciiStrToLower(v1::ExperimentState_Name(state));
}

bool Ended(const std::string& state) {
  return state == "completed" || state == "failed" || state == "cancelled";
}

void FillFromSpec(const v1::ExperimentSpec& spec, ExperimentRow* row) {
  row->set_name(spec.name());
  row->set_robot(spec.has_configuration() && spec.robot().empty()
                     ? (spec.configuration().name().empty() ? "inline" : spec.configuration().name())
                     : spec.robot());
  row->set_mode(EnumLabel(v1::ExperimentMode_Name(spec.mode()), "MODE_"));
  row->set_controller_optimizer(opt::ControllerOptimizerLabel(spec));
  row->set_engine(EnumLabel(v1::Engine_Name(spec.physics().engine()), "ENGINE_"));
  row->set_generations(spec.generations());
  row->set_evaluation_budget(static_cast<double>(spec.evaluations()));
  row->set_seed(spec.seed());
  v1::ExperimentSpec group = spec;
  group.clear_name();
  group.clear_seed();
  row->set_group(absl::StrCat(std::hash<std::string>{}(group.SerializeAsString())));
  // What tells groups apart where mode, optimizer and robot agree: the budget.
  row->set_group_label(absl::StrCat(row->mode(), " ", row->controller_optimizer(), " ", row->robot(), ", ",
                                    spec.generations(), " generations",
                                    spec.evaluations() > 0 ? absl::StrCat(", ", spec.evaluations(), " evaluations") : ""));
}

ExperimentRow RowFromExperiment(const v1::Experiment& e) {
  ExperimentRow spec_row;
  FillFromSpec(e.spec(), &spec_row);
  return RowFromExperiment(e, spec_row);
}

ExperimentRow RowFromExperiment(const v1::Experiment& e, const ExperimentRow& spec_row) {
  ExperimentRow row = spec_row;
  row.set_id(e.id());
  row.set_source("service");
  row.set_owner(e.owner());
  if (e.created_unix_s() > 0) row.set_started_unix_s(e.created_unix_s());
  row.set_state(StateLabel(e.state()));
  row.set_status_message(e.status_message());
  row.set_generation(client::GenerationsDone(e));
  row.set_evaluations(static_cast<double>(e.evaluations()));
  row.set_best_distance_cm(e.best_distance_cm());
  return row;
}

absl::Status ValidateQuery(const ListQuery& q) {
  if (!q.sort.empty() && SortField(q.sort) == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat("sort: no column \"", q.sort, "\""));
  }
  if (q.offset < 0) return absl::InvalidArgumentError("offset: must not be negative");
  if (q.limit < 1 || q.limit > 1000) return absl::InvalidArgumentError("limit: must be in 1..1000");
  return absl::OkStatus();
}

absl::StatusOr<ExperimentList> Query(const std::vector<ExperimentRow>& rows, const ListQuery& q) {
  if (auto s = ValidateQuery(q); !s.ok()) return s;
  const std::vector<std::string> words =
      absl::StrSplit(absl::AsciiStrToLower(q.filter), ' ', absl::SkipWhitespace());
  std::vector<const ExperimentRow*> kept;
  for (const auto& row : rows) {
    const std::string text = SearchText(row);
    if (std::all_of(words.begin(), words.end(), [&](const std::string& w) { return absl::StrContains(text, w); })) {
      kept.push_back(&row);
    }
  }
  if (const auto* field = SortField(q.sort)) {
    std::stable_sort(kept.begin(), kept.end(), [&](const ExperimentRow* a, const ExperimentRow* b) {
      return q.descending ? Less(*b, *a, field) : Less(*a, *b, field);
    });
  } else if (q.descending) {
    std::reverse(kept.begin(), kept.end());
  }
  ExperimentList list;
  list.set_total(static_cast<std::uint32_t>(rows.size()));
  list.set_matched(static_cast<std::uint32_t>(kept.size()));
  list.set_offset(static_cast<std::uint32_t>(q.offset));
  for (std::size_t i = q.offset; i < kept.size() && i < static_cast<std::size_t>(q.offset + q.limit); ++i) {
    *list.add_rows() = *kept[i];
  }
  return list;
}

void AppendSeries(const std::vector<v1::GenerationStats>& rows, int after, HistoryPage* page) {
  for (std::size_t i = std::max(after, 0); i < rows.size(); ++i) {
    const auto& r = rows[i];
    const std::string name = EnumLabel(v1::Population_Name(r.population()), "POPULATION_");
    PopulationSeries* series = nullptr;
    for (auto& s : *page->mutable_series()) {
      if (s.population() == name) series = &s;
    }
    if (series == nullptr) {
      series = page->add_series();
      series->set_population(name);
    }
    series->add_generation(r.generation());
    series->add_evaluations(static_cast<double>(r.evaluations()));
    series->add_best(r.best());
    series->add_mean(r.mean());
    series->add_stddev(r.stddev());
    series->add_best_so_far(r.best_so_far());
    series->add_failed(r.failed());
  }
}

void RateMeter::Add(double unix_s, double evaluations) {
  if (!window_.empty() && evaluations < window_.back().evaluations) window_.clear();  // restarted
  window_.push_back({unix_s, evaluations});
  while (window_.size() > 2 && window_.front().unix_s < unix_s - window_s_) window_.erase(window_.begin());
  if (auto rate = Rate()) {
    if (history_.empty() || history_.back().evaluations() != evaluations) {
      RateSample sample;
      sample.set_unix_s(unix_s);
      sample.set_evaluations(evaluations);
      sample.set_evaluations_per_s(*rate);
      history_.push_back(sample);
      if (static_cast<int>(history_.size()) > max_kept_) history_.erase(history_.begin());
    }
  }
}

std::optional<double> RateMeter::Rate() const {
  if (window_.size() < 2) return std::nullopt;
  const Sample& first = window_.front();
  const Sample& last = window_.back();
  if (last.unix_s <= first.unix_s || last.evaluations == first.evaluations) return std::nullopt;
  return (last.evaluations - first.evaluations) / (last.unix_s - first.unix_s);
}

std::optional<double> TimeLeft(const ExperimentRow& row, std::optional<double> rate) {
  if (Ended(row.state()) || !rate || *rate <= 0) return std::nullopt;
  double left = 0;
  if (row.evaluation_budget() > 0) {
    left = row.evaluation_budget() - row.evaluations();
  } else if (row.generation() > 0 && row.generations() > row.generation()) {
    left = (row.generations() - row.generation()) * (row.evaluations() / row.generation());
  } else {
    return std::nullopt;
  }
  return std::max(left, 0.0) / *rate;
}

}  // namespace coevo::dashboard
