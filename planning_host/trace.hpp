// trace: the planner's events, for the readable trace and --trace-json (schema in
// planning_host/TRACE.md). One event per thing that happened, in order; the planner
// appends, nothing else writes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "planning_host/estimate.hpp"
#include "planning_host/history_map.hpp"
#include "planning_host/route_domain.hpp"

namespace rig::planning {

enum class TraceType : std::uint8_t {
  Possibilities,  // a possibility list P_i was built and ranked
  DeqPPush,       // a state was pushed on DEQ_P
  Transfer,       // a (state, action) pair went from DEQ_P to DEQ_E / the executor
  Exec,           // the executor reported an action: ok or fail
  Estimate,       // the state at a failure was estimated, S(?, y, dir)
  History,        // a finding was written into the history map
  Backtrack,      // the newest DEQ_P state was popped
  Cancel,         // a DEQ_E entry was retracted (cancel requested, or confirmed)
  Replan,         // planning restarted from the present state (step 0)
  Operator,       // operator entries were taken in at a safe point
  Goal,           // the real robot reached the goal
  Unreachable,    // the goal cannot be reached on what is known
};
std::string_view trace_type_name(TraceType t);

struct RankedPossibility {
  std::string rule;
  route::Action action{};
  route::State state{};     // P_ij
  route::Cell enters{};     // the cell the robot enters next (the paper's "(3,4)")
  route::State reached{};   // where SIM takes it
  pss::Score score{};
};

struct TraceEvent {
  TraceType type{};
  route::State state{};                     // the event's state (see TRACE.md per type)
  std::optional<route::State> other;        // subgoal / previous state / target
  std::vector<RankedPossibility> ranked;    // Possibilities
  std::optional<route::Action> action;
  std::uint32_t id = 0;                     // DEQ_E entry id
  bool ok = true;                           // Exec
  route::ExecReport report{};               // Exec
  std::optional<StateEstimate> estimate;    // Estimate
  std::optional<HistoryEntry> finding;      // History
  std::string note;                         // why (Replan, Cancel, Operator, Unreachable)
};

std::string to_text(const TraceEvent& e);                  // one readable line
std::string to_json(const std::vector<TraceEvent>& events);  // JSON array, TRACE.md

}  // namespace rig::planning
