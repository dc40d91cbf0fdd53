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
  Question,       // the planner cannot decide alone and asks the operator (--ask-operator)
  Answer,         // the operator's answer to a question, as the planner takes it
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

// A question to the operator (PAPER.md §2.1: the operator answers the system when the
// robot is in an abnormal state). Choices are single words, each one an `answer N CHOICE`.
struct OperatorQuestion {
  std::uint32_t id = 0;               // 1, 2, ... in the order asked
  std::string kind;                   // unreachable, wide-estimate, lost, repeated-failure
  std::string text;                   // what the planner cannot decide
  std::vector<std::string> choices;   // candidate states X,Y,D; retry; give-up; clear=X,Y
  std::string automatic;              // what the planner does alone (without --ask-operator)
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
  std::optional<OperatorQuestion> question; // Question, Answer (id = question.id)
  std::string note;                         // why (Replan, Cancel, Operator, Unreachable); Answer: the choice
};

std::string to_text(const TraceEvent& e);                  // one readable line
std::string to_json(const std::vector<TraceEvent>& events);  // JSON array, TRACE.md

}  // namespace rig::planning
