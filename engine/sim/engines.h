// The engine table: one row per physics engine, in the order of their `coevo_engine(...)` calls
// (engine/sim/CMakeLists.txt). The engine of an evaluation is data (SimulationParams.engine). A row
// holds what the parameters need (names, knobs, defaults, checks, check physics) and no physics
// library: building an engine's world is sim/worlds.h.
#pragma once

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "coevo/v1/sim.pb.h"
#include "model/robot.h"
#include "sim/world.h"

namespace coevo::sim {

// The engine of a params message that names none and sets no engine's knobs (docs/PHYSICS.md:
// the convergence study chose it).
inline constexpr v1::Engine kDefaultEngine = v1::ENGINE_MUJOCO;

const std::vector<EngineInfo>& Engines();
// The row of `engine` (ENGINE_UNSPECIFIED: the default's), or null for a value no row has.
const EngineInfo* FindEngine(v1::Engine engine);
// The row whose name is `name`, or null.
const EngineInfo* FindEngineByName(const std::string& name);

}  // namespace coevo::sim
