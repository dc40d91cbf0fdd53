// trace_json: one trace event (trace.hpp) in its --trace-json form (TRACE.md) as a JSON
// object, for code that puts it into a document of its own (the console's event messages)
// instead of parsing to_json()'s text back. Needs nlohmann's headers (rig_json).
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "planning_host/trace.hpp"

namespace rig::planning {

nlohmann::ordered_json trace_event_json(const TraceEvent& e, std::size_t seq);

}  // namespace rig::planning
