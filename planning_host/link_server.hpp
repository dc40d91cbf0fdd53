// PlannerLinkServer: the planner behind the CAN data channel — the CS of PAPER.md Fig. 1
// on the planning side. It answers the control host's requests from DEQ_E, takes in its
// execution reports, carries the planner's cancellations down and their confirmations up,
// and keeps the write-ahead journal a restarted planning host resumes from.
//
// Exactly-once across restarts: the link session delivers exactly once within one pair of
// epochs; across a restart of either end (LinkEvent::PeerRestarted) this layer makes the
// actions and reports idempotent instead. After a restart every handed, unreported action
// is sent again (the control host ignores ids it already holds or ran) and the control host
// sends its recent reports again (this side ignores ids already taken in).
//
// Single-threaded: the owner runs the endpoint and calls pump() after every loop step.
// Ids on the link: planner id + a skip that grows by link::kFailureIdGap at every failure,
// and never more than link::kMaxUnreportedActions handed out, so the control host can tell
// an action planned before a failure from one planned after it (messages.hpp).
//
// Memory: handed_ holds at most link::kMaxUnreportedActions entries; everything else is
// the Planner's.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "link/session.hpp"
#include "planning_host/journal.hpp"
#include "planning_host/operator_command.hpp"
#include "planning_host/planner.hpp"

namespace rig::planning {

struct LinkServerStats {
  std::uint64_t requests = 0;           // ActionRequest messages taken in
  std::uint64_t assigns_sent = 0;       // ActionAssign messages accepted by the session
  std::uint64_t assigns_resent = 0;     // of those, sent again after a restart
  std::uint64_t reports = 0;            // execution reports taken in
  std::uint64_t failures = 0;           // of those, failures
  std::uint64_t duplicate_reports = 0;  // reports for ids already taken in (after a restart)
  std::uint64_t cancels_sent = 0;       // Cancel messages
  std::uint64_t cancelled = 0;          // actions confirmed cancelled
  std::uint64_t peer_restarts = 0;
  std::uint64_t resyncs = 0;            // ResyncState messages
};

// The planner's answer to an operator command.
struct OperatorAnswer {
  bool accepted = false;
  std::string text;  // what was done, or why not
};

class PlannerLinkServer final : public link::LinkListener {
 public:
  // `planner` must already be constructed; `journal` may be null (no resume). `log` gets
  // one line per event (may be null). All must outlive the server.
  PlannerLinkServer(Planner& planner, PlanJournal* journal, std::FILE* log);

  // Either starts the planner (fresh journal) or replays the journal's events into it.
  // Returns an error message when the journal does not fit the requested run.
  std::optional<std::string> begin(route::State present, route::State goal,
                                   const std::vector<JournalEvent>& replay);

  // The session it sends on: a LinkEndpoint on this thread, or a LinkThread.
  void attach(link::Session& session) { endpoint_ = &session; }

  void on_message(const link::AppMessage& m) override;
  void on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) override;
  void on_link_event(const link::LinkEvent& e) override;

  // Sends what is due: actions not yet sent, cancellations the planner wants. O(handed).
  void pump(std::uint64_t now_us);

  // An operator command (operator_command.hpp), at the planner's safe point: between link
  // loop steps, never inside a planning call. Accepted commands are journalled first
  // (write-ahead) and take effect at once; plan-changing ones enter the planner through
  // interrupt() or start() and are planned through before the next pump().
  OperatorAnswer operate(const OperatorCommand& c);
  // Hand-over paused: requests are held, nothing unsent goes on the wire.
  bool paused() const { return paused_; }
  // An interactive run (serve --interactive) outlives its goal until the operator quits;
  // `quit` is refused in any other run.
  void set_interactive(bool on) { interactive_ = on; }
  bool quit_requested() const { return quit_requested_; }

  // A fleet's robot (planning_host/fleet/fleet_serve.hpp). The robot's name opens every
  // log line ("[plan NAME] ..."; unset: "[plan] ...").
  void set_log_name(const std::string& name) { log_prefix_ = "[plan " + name + "] "; }
  // Actions are handed out only while gate() is true; a request meanwhile is held, as
  // in a pause, and served by the first pump() after the gate opens. Unset: always open.
  void set_hand_out_gate(std::function<bool()> gate) { gate_ = std::move(gate); }
  // A new goal from the present state (the fleet's next leg for this robot): the planner
  // starts on it and the request held at the last goal is served at the next pump().
  // Journalled as an operator goal, so a replay sets it again. Error: the planner's refusal.
  std::optional<std::string> set_goal(route::State goal, const std::string& why);

  // The run is over: the goal was reached and reported, or it is unreachable.
  bool finished() const;
  // The control host has asked for actions since its last report. At the end of a run it
  // does so once it has reported the last action: a planner that leaves the bus before
  // that request is in leaves it repeating the request to nobody (seen 445 ms after the
  // last report in the loaded VM, 145 ms after the planner's 300 ms drain).
  bool asked_since_last_report() const { return asked_since_report_; }
  // [us] the longest a serve command waits at the end for that request (a control host
  // that died meanwhile is not waited for longer); serve and fleet-serve alike.
  static constexpr std::uint64_t kLastRequestWait_us = 5'000'000;
  const LinkServerStats& stats() const { return stats_; }
  std::size_t handed() const { return handed_.size(); }
  // The link id of a handed action the control host holds (sent in this session).
  std::optional<link::ActionId> on_wire(std::uint32_t planner_id) const;
  std::string status_line() const;
  // Every (planner id, link id) pair handed out in this incarnation, in order: the control
  // host and the robot's truth log know actions by their link id.
  const std::vector<std::pair<std::uint32_t, link::ActionId>>& wire_ids() const { return wire_ids_; }

 private:
  struct Handed {
    Command command;
    link::ActionId wire = 0; // its id on the link (see link::kFailureIdGap)
    bool sent = false;       // in the current session
    bool ever_sent = false;  // in any session (then a send is a resend)
  };
  void take_request(std::uint32_t want);
  void hand_out(std::uint32_t want);
  std::optional<std::string> refusal(const OperatorCommand& c) const;  // why c cannot be done now
  std::string apply(const OperatorCommand& c);                         // does it; what was done
  void take_report(const link::ExecReportMsg& m);
  void take_report(Handed& h, route::ExecReport r);
  void take_cancel_confirm(const link::CancelConfirmMsg& m);
  Handed* find_wire(link::ActionId wire_id);
  bool record(const JournalEvent& e);
  // Journals and logs the planner's open question once ("question N (KIND): ...").
  void note_question();
  void logf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));

  Planner& planner_;
  PlanJournal* journal_;
  std::FILE* log_;
  link::Session* endpoint_ = nullptr;
  std::deque<Handed> handed_;                  // oldest first
  std::vector<std::uint32_t> cancel_sent_;     // planner ids a Cancel went out for
  std::uint64_t now_us_ = 0;
  std::optional<link::ExecReportMsg> far_report_;  // waiting for its ResyncState
  std::uint32_t id_skip_ = 0;
  bool paused_ = false;
  bool interactive_ = false;
  bool quit_requested_ = false;
  bool live_goal_started_ = false;
  bool asked_since_report_ = false;  // an ActionRequest came after the last new report  // operate() has already started the new goal
  std::uint32_t held_want_ = 0;  // the last request that came in during a pause or an open question
  std::uint32_t questions_recorded_ = 0;  // the planner's questions journalled so far
  std::vector<std::pair<std::uint32_t, link::ActionId>> wire_ids_;  // wire id = planner id + id_skip_; grows by the gap per failure
  LinkServerStats stats_;
  std::string log_prefix_ = "[plan] ";
  std::function<bool()> gate_;
  bool gate_open() const { return !gate_ || gate_(); }
};

}  // namespace rig::planning
