// Planner: the planning host of PAPER.md §2 for the route domain — PSS (PFS global mode
// by incremental search on the decision-point graph, PFS local mode + SIM on the §2.2
// loop), DEQ_P/DEQ_E (§2.3),
// execution reports, the history map and re-planning (§3.1).
//
// The executor is a seam. Whoever executes — the offline simulated executor of the
// command line, or the control host behind the CAN link — drives the planner with:
//   request_actions(n)        the execution side asks for up to n actions; the oldest
//                             planned transitions are converted to (id, state, action)
//                             and handed over (DEQ_P -> DEQ_E). Planning runs inside this
//                             call as far as the mode needs: full = the whole route
//                             first, stream = as soon as one transition exists.
//   on_exec_report(id, r)     the result of the oldest handed action, in order.
//   pending_cancellations()   handed actions the planner wants back (backtracking, or
//                             the rest of the queue after a failure); the executor must
//                             answer each with on_cancel_confirmed(id) — or, if it had
//                             already run it, with on_exec_report(id, ...). Nothing new
//                             is handed out while a cancellation is open.
//   interrupt(entry)          operator input; taken in at the next safe point.
// Single-threaded and deterministic: the same calls give the same trace. Every call is
// bounded: at most config.max_steps planning steps per call.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "planning_host/estimate.hpp"
#include "planning_host/history_map.hpp"
#include "planning_host/dp_search.hpp"
#include "planning_host/route_domain.hpp"
#include "planning_host/trace.hpp"

namespace rig::planning {

enum class PlanMode : std::uint8_t { Full, Stream };

struct PlannerConfig {
  PlanMode mode = PlanMode::Full;
  bool global_mode = true;                // PFS global mode sets subgoals; off: goal = subgoal
  std::string criterion = "manhattan";    // see route_domain.hpp
  OdometryTolerance odometry{};
  std::size_t max_steps = 1'000'000;      // planning steps per call, a safety bound
  // Abnormal states ask the operator (--ask-operator): the goal unreachable on what is
  // known, an estimate S(?,y,d) wider than one cell, the robot lost (position untrusted),
  // a second failure at one place. The planner raises a question and hands nothing out
  // until it is answered. Off: it decides alone, as it always did (the question's
  // `automatic` choice).
  bool ask_operator = false;
  // A failure that teaches nothing (no finding changed the model, no operator answer
  // since) leaves re-planning the same input: the same present state gives the same plan
  // and the same action, for ever (issue 32: a go-ahead refused as target-not-ahead). The
  // planner tries one (state, action) this many times in all while its failures change
  // nothing (the retries are for a transient on the executor's side: its restart, a pose
  // it re-synchronises); the last such failure ends the run unreachable, with a reason
  // naming the state and the action. Counts start afresh whenever the model changes or
  // the operator answers. With ask_operator the repeated-failure question comes first.
  // 0 counts as 1.
  std::size_t tries_without_change = 3;
};

struct Command {
  std::uint32_t id = 0;
  route::State state{};     // where the action starts
  route::Action action{};
  route::State target{};    // the planned state after it
};

enum class PlannerStatus : std::uint8_t { Planning, AtGoal, Unreachable };

class Planner {
 public:
  // `clock` stamps history findings (default: UTC now). The history map's findings are
  // applied to the model before anything is planned.
  Planner(route::RouteMap map, HistoryMap history, PlannerConfig config,
          std::function<std::string()> clock = utc_now_iso8601);
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  // Step 0 for a new goal. Start and goal must lie on the map's routes; the goal must be
  // a decision point (the robot stops only there) with its heading along a line through
  // it (ahead or behind). Returns an error message otherwise.
  std::optional<std::string> start(route::State present, route::State goal);

  std::vector<Command> request_actions(std::size_t n);
  // Reports are taken in DEQ_E's order. A later action's report that comes first is Held
  // and taken, in order, right after the report it waits for (a planning host started
  // again hears the control host's latest report before the history behind it; the link
  // delivers each report once, so a refused one would never come again). Held reports of
  // actions that leave DEQ_E otherwise are dropped. At most one per DEQ_E entry.
  enum class ReportResult : std::uint8_t { Accepted, UnknownId, Held };
  ReportResult on_exec_report(std::uint32_t id, const route::ExecReport& report);
  std::vector<std::uint32_t> pending_cancellations() const { return pss_.pending_cancellations(); }
  bool on_cancel_confirmed(std::uint32_t id);
  void interrupt(RouteOperatorEntry entry);
  // Operator: retract every handed action (the executor confirms those it had not
  // started, reports the one it runs) and re-plan from the present state.
  void retract_handed(const std::string& why);
  // Operator input that does not enter DEQ_P (pause, resume, a new goal, a mode switch):
  // traced as an `operator` event so the trace shows when it happened.
  void note_operator(std::string what);
  // Operator: full <-> stream ("execute before planning completes") from the next request on.
  void set_mode(PlanMode mode) { config_.mode = mode; }
  PlanMode mode() const { return config_.mode; }

  // The question waiting for the operator's answer (only with config.ask_operator).
  const std::optional<OperatorQuestion>& open_question() const { return question_; }
  bool asks_operator() const { return config_.ask_operator; }
  // Why `choice` cannot answer question `id` now (nullopt: it can).
  std::optional<std::string> answer_refusal(std::uint32_t id, const std::string& choice) const;
  // The operator's answer: what the planner then uses (a candidate state is the present
  // state and places the finding; give-up ends the run unreachable; retry re-plans;
  // clear=X,Y forgets that history finding and re-plans). Refused as answer_refusal says.
  std::optional<std::string> answer(std::uint32_t id, const std::string& choice);

  // Runs up to max_steps planning steps (fewer if the plan is complete, a cancellation
  // is awaited, or the goal is unreachable). For look-ahead between executions and tests.
  void plan(std::size_t max_steps);

  PlannerStatus status() const { return status_; }
  const std::string& unreachable_reason() const { return unreachable_reason_; }
  route::State present_state() const { return present_; }
  route::State goal() const { return goal_; }
  bool plan_complete() const { return plan_complete_; }
  const std::vector<TraceEvent>& trace() const { return trace_; }
  const HistoryMap& history() const { return history_; }
  const RouteModel& model() const { return model_; }
  const RoutePss& pss() const { return pss_; }
  std::uint64_t global_expansions() const { return global_.total_expansions(); }

 private:
  enum class Run : std::uint8_t { Continue, Stop };
  using HandedAction = pss::DeqEEntry<RouteDomain>;
  Run step_once();
  Run continue_while_planning() const;  // Continue unless the status left Planning
  // The model changed at the last safe point: retract what was handed out, plan anew.
  Run replan_after_operator();
  // Traces the `entries` operator entries taken in, then applies their cell instructions.
  void take_in_operator(std::size_t entries);
  // Cell instructions to the model and the history map; any one schedules a re-plan.
  void apply_taken_instructions();
  void trace_possibilities(const RoutePss::Step& s);
  // Traces each cancellation backtracking awaits, once per id.
  void request_backtrack_cancellations();
  // Step 4 at the oldest end of DEQ_P: unreachable if nothing is new since the start,
  // else a re-plan that is planned through.
  Run on_exhausted();
  // The report with fields that cannot be believed replaced by what the plan says, the
  // distance clamped to the map's size.
  route::ExecReport sanitised_report(route::ExecReport r, const HandedAction& entry) const;
  void take_report(const HandedAction& entry, const route::ExecReport& report);
  void take_held_reports();  // those DEQ_E's front now allows, in order
  void on_executed(const HandedAction& entry);
  void on_execution_failed(const HandedAction& entry, const route::ExecReport& r);
  // Where the robot is after entry failed.
  StateEstimate locate_failure(const HandedAction& entry, const route::ExecReport& r) const;
  // The cell that stopped entry, with the robot at est.best().
  static route::Cell failure_cell(const HandedAction& entry, const StateEstimate& est);
  void unblock_cell(route::Cell c);
  // Hand out as soon as a prefix exists (stream mode, unless this episode is planned through).
  bool streaming() const { return config_.mode == PlanMode::Stream && !plan_through_; }
  void restart(std::string why);
  route::State subgoal_for(const route::State& current);
  bool compute_global(const route::State& from);
  void restrict_global_to_rule_book();
  void block_cell(const HistoryEntry& finding);
  void emit(TraceEvent e) { trace_.push_back(std::move(e)); }
  void set_unreachable(std::string why);
  // The goal is unreachable on what is known: ends the run, or asks the operator.
  void unreachable_or_ask(std::string why);
  // A failure the planner cannot place or judge alone, as a question (nullopt: none).
  // A repeated failure: a second one setting out from the same cell.
  std::optional<OperatorQuestion> failure_question(const HandedAction& entry, const StateEstimate& est) const;
  void ask(OperatorQuestion q);
  // The failure's finding (unless the report cannot support one), the robot at est.best().
  void record_failure_finding(const HandedAction& entry, const route::ExecReport& r, const StateEstimate& est);
  void drop_failed(const HandedAction& entry);
  void replan_after_failure(const HandedAction& entry, const route::ExecReport& r, route::State present);
  // A failure question's answer; `answered` traces it with the state the planner then uses.
  void take_failure_answer(const std::string& choice, const std::function<void(route::State)>& answered);

  RouteModel model_;
  HistoryMap history_;
  PlannerConfig config_;
  std::function<std::string()> clock_;
  RoutePss pss_;
  DecisionGraphSearch global_;  // PFS global mode: incremental search on the decision-point graph
  std::vector<route::State> global_path_;   // from the state it was computed for, to the goal
  std::vector<std::pair<std::uint32_t, route::ExecReport>> held_reports_;  // id, report
  route::State present_{}, goal_{};
  PlannerStatus status_ = PlannerStatus::Planning;
  std::string unreachable_reason_;
  bool started_ = false;
  bool plan_complete_ = false;
  bool model_changed_since_start_ = false;
  bool replan_after_operator_ = false;
  bool executed_since_start_ = false;
  // Set when backtracking reached the oldest end of DEQ_P after actions had been
  // executed: those actions took their untried alternatives with them, so the exhaustion
  // proves nothing. The next episode is planned through to the goal (or to exhaustion)
  // before anything is handed out, whatever the mode: an exhaustion with nothing
  // executed is a verdict. Cleared by every other restart.
  bool plan_through_ = false;
  std::vector<std::string> operator_notes_;     // descriptions of entries not yet taken in
  std::vector<CellInstruction> taken_instructions_;  // taken in, applied after tracing it
  std::vector<std::uint32_t> cancel_emitted_;   // cancel requests already traced
  std::vector<TraceEvent> trace_;
  std::optional<OperatorQuestion> question_;
  std::uint32_t questions_asked_ = 0;
  struct PendingFailure {  // a failure whose conclusion waits for the operator
    HandedAction entry;
    route::ExecReport report;
    StateEstimate estimate;
  };
  std::optional<PendingFailure> pending_failure_;
  std::vector<route::Cell> failure_places_;  // where each failed action set out from
  // Failures that changed nothing, per (state, action), since the model last changed or
  // the operator last answered (config.tries_without_change).
  struct FruitlessFailures {
    route::State state;
    route::Action action;
    std::size_t count = 0;
  };
  std::vector<FruitlessFailures> fruitless_;
  std::uint64_t model_changes_ = 0;  // cells whose passability changed, operator changes
  // Counts a failure of entry that changed nothing; true when it used the last try.
  bool another_fruitless_failure(const HandedAction& entry);
  void note_model_changed();
};

}  // namespace rig::planning
