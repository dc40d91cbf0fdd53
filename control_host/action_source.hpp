// ActionSource: where the executive gets its actions — the DEQ_E end of the plan
// (PAPER.md §2.3: the robot takes (state, action) pairs one by one and executes them in
// order, asking for more when it runs low). Offline: OfflineActionSource (a fixed list).
// Online (integration): the planner over the CAN link.
//
// Real-time contract: the executive calls these from inside its tick. Every call must
// return promptly (never wait on the link) and must not allocate in steady state; a source
// that has nothing yet returns 0 and is asked again next tick.
//
// Protocol, per action id (ids are the source's; unique within a run):
//   request_actions -> [cancel -> on_cancel_result(true)]  (never started), or
//   request_actions -> on_action_started -> on_action_finished(report), or
//   request_actions -> on_action_discarded  (dropped unstarted after an earlier failure).
// Exactly one of on_action_finished / on_cancel_result(true) / on_action_discarded ends
// every id the executive accepted. A cancel for an id that already started, finished or
// was never accepted is answered on_cancel_result(id, false).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "route/route.hpp"

namespace rig::control {

struct ActionItem {
  std::uint16_t id = 0;
  route::Action action = route::Action::Stop;
  route::State from;  // the planner's state before the action (DEQ_E pair)
  route::State to;    // the planner's expected state after it: for go-ahead, the decision
                      // point to stop at; for turns, the new heading
};

class ActionSource {
 public:
  virtual ~ActionSource() = default;
  // Called each tick while the local queue holds fewer than its low-water mark of actions.
  // Writes up to out.size() actions, oldest first; returns how many.
  virtual std::size_t request_actions(std::span<ActionItem> out) = 0;
  // Called each tick: ids of not-yet-started actions the planner retracts; returns count.
  virtual std::size_t poll_cancellations(std::span<std::uint16_t> /*out*/) { return 0; }
  virtual void on_cancel_result(std::uint16_t /*id*/, bool /*cancelled*/) {}
  virtual void on_action_started(std::uint16_t /*id*/) {}
  virtual void on_action_finished(std::uint16_t id, const route::ExecReport& report) = 0;
  virtual void on_action_discarded(std::uint16_t /*id*/) {}
  // True once no action will ever come again (the executive may then end its run).
  virtual bool exhausted() const = 0;
};

}  // namespace rig::control
