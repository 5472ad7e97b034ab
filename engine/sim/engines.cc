#include "sim/engines.h"

#include "absl/strings/str_cat.h"
#include "sim/engine_table.h"  // generated: COEVO_ENGINE_ROWS and the engines' headers

namespace coevo::sim {

const std::vector<EngineInfo>& Engines() {
#define COEVO_ENGINE_ROW(row) row(),
  static const std::vector<EngineInfo> rows = {COEVO_ENGINE_ROWS(COEVO_ENGINE_ROW)};
#undef COEVO_ENGINE_ROW
  return rows;
}

const EngineInfo* FindEngine(v1::Engine engine) {
  if (engine == v1::ENGINE_UNSPECIFIED) engine = kDefaultEngine;
  for (const EngineInfo& e : Engines()) {
    if (e.engine == engine) return &e;
  }
  return nullptr;
}

const EngineInfo* FindEngineByName(const std::string& name) {
  for (const EngineInfo& e : Engines()) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

}  // namespace coevo::sim
