// The back ends a flag names: --evaluator (every command that evaluates) and --store (coevo
// serve), each a table generated from its coevo_*_backend calls (cmake/CoevoTables.cmake).
#include <functional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/evaluator_backend_table.h"  // generated: the coevo_evaluator_backend calls
#include "cli/store_backend_table.h"      // generated: the coevo_store_backend calls

namespace coevo::cli {
namespace {

// "a", "a or b", "a, b or c": the rows, each as `item` writes it.
template <typename Row>
std::string JoinRows(const std::vector<Row>& rows, const std::function<std::string(const Row&)>& item) {
  std::string out;
  for (size_t i = 0; i < rows.size(); ++i) {
    absl::StrAppend(&out, i == 0 ? "" : i + 1 == rows.size() ? " or " : ", ", item(rows[i]));
  }
  return out;
}

template <typename Row>
std::string Names(const std::vector<Row>& rows) {
  return JoinRows<Row>(rows, [](const Row& row) { return std::string(row.name); });
}

template <typename Row>
std::string Help(const std::vector<Row>& rows) {
  return JoinRows<Row>(rows, [](const Row& row) { return absl::StrCat(row.name, " (", row.description, ")"); });
}

}  // namespace

const std::vector<eval::EvaluatorBackendInfo>& EvaluatorBackends() {
  static const auto* table = new std::vector<eval::EvaluatorBackendInfo>{
#define COEVO_ROW(row) row(),
      COEVO_EVALUATOR_BACKEND_ROWS(COEVO_ROW)
#undef COEVO_ROW
  };
  return *table;
}

absl::StatusOr<eval::EvaluatorFactory> EvaluatorBackend(const std::string& name) {
  for (const auto& row : EvaluatorBackends()) {
    if (name != row.name) continue;
    if (row.usable != nullptr) {
      if (absl::Status s = row.usable(); !s.ok()) {
        return absl::Status(s.code(), absl::StrCat("--evaluator ", name, ": ", s.message()));
      }
    }
    return row.factory();
  }
  return absl::InvalidArgumentError(
      absl::StrCat("--evaluator: unknown back end \"", name, "\"; expected ", Names(EvaluatorBackends())));
}

std::string DefaultEvaluatorBackend() {
  return EvaluatorBackends().empty() ? std::string() : std::string(EvaluatorBackends().front().name);
}

std::string EvaluatorFlagHelp() { return absl::StrCat("Where pairs are evaluated: ", Help(EvaluatorBackends())); }

const std::vector<api::StoreBackendInfo>& StoreBackends() {
  static const auto* table = new std::vector<api::StoreBackendInfo>{
#define COEVO_ROW(row) row(),
      COEVO_STORE_BACKEND_ROWS(COEVO_ROW)
#undef COEVO_ROW
  };
  return *table;
}

absl::StatusOr<api::StoreFactory> StoreBackend(const std::string& name) {
  for (const auto& row : StoreBackends()) {
    if (name == row.name) return row.factory();
  }
  return absl::InvalidArgumentError(
      absl::StrCat("--store: unknown store \"", name, "\"; expected ", Names(StoreBackends())));
}

std::string StoreFlagHelp() { return absl::StrCat("Where the experiments are kept: ", Help(StoreBackends())); }

}  // namespace coevo::cli
