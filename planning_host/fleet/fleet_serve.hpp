// FleetServer: one planning host driving several robots, each behind its own control host
// and link session (issue 13, link/fleet_link.hpp).
//
// Per robot, what one robot has in `planning_host serve`: its own Planner (DEQ_P/DEQ_E,
// present state, failure -> estimate -> re-plan, history findings) and its own
// PlannerLinkServer (requests, reports, cancellations, epochs and restarts of its node's
// session). What the fleet adds on top, and nothing else:
//   - the routes come from the fleet planner (plan_prioritised, a reservation table of
//     cells in time, fleet_planner.hpp), not from each robot's planner alone: a robot's
//     planner is given one step of its fleet plan at a time as its goal (a leg to the next
//     decision point, a turn), and plans and hands out just that;
//   - a step starts only when its execution dependencies (fleet_plan.hpp) have ended, i.e.
//     when the planner has the reports that every robot which held one of the step's cells
//     before has left it. A robot that is late makes the others wait, never collide;
//   - a blockage one robot finds (a history finding of its planner) enters the shared
//     history map. The robot goes back to where its step set out (within the leg it holds),
//     every other robot finishes the step it is on, and then the whole fleet is planned again
//     around the finding from where the robots stand.
// Hand-out is gated per robot (PlannerLinkServer::set_hand_out_gate): nothing is handed out
// between steps, nor after a failure until the robot is given its way back.
//
// A robot that leaves (its node's link down for leave_after, e.g. its control host killed
// and not restarted, or a cable pulled) or has not joined yet: its body is taken to stand
// where the planner last knew it, on every cell of the step it was on (a robot cannot stop
// mid-leg, so the whole leg), and the others are planned again around those cells once they
// have finished the steps they are on. The robot is left out of the plan. When its link
// comes up again it is back: it finishes the step it was on (or, after a failure its
// control host reports, goes back to where that step set out), and then the whole fleet,
// it included, is planned again. A robot at its goal is not taken to leave: it stays
// parked on its goal cell either way.
//
// Single-threaded, as PlannerLinkServer: the owner runs the FleetLink and calls pump()
// after every loop step. Log lines: "[plan NAME] ..." from each robot's session,
// "[fleet] ..." naming the robot for the fleet's own decisions.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/fleet/fleet_plan.hpp"
#include "planning_host/fleet/fleet_planner.hpp"
#include "planning_host/fleet/space_time_search.hpp"
#include "planning_host/history_map.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/planner.hpp"

namespace rig::planning::fleet {

struct FleetRobotSpec {
  std::string name;       // names the robot in every log line
  std::uint8_t node = 1;  // its control host's node id, 1..15
  route::State start;
  Goal goal;              // a decision point, facing a given way or any
};

struct FleetServeStats {
  std::uint64_t plans = 0;          // fleet plans made (the first and every re-plan)
  std::uint64_t steps_started = 0;  // steps handed to robots' planners (waits included)
  std::uint64_t waits_for_others = 0;  // times a robot's next step waited for another robot
  std::uint64_t findings_shared = 0;   // history findings entered into the shared map
  std::uint64_t leaves = 0;            // robots taken to have left (link down for leave_after)
  std::uint64_t rejoins = 0;           // robots back after leaving (or joining late)
};

// How long a robot's link may be down before the fleet plans around it: longer than a
// control host's restart from core memory takes (1-5 s on a loaded emulated machine), so a
// kill and restart is a restart, not a leave.
constexpr std::uint64_t kDefaultLeaveAfter_us = 15'000'000;

class FleetServer {
 public:
  // `history` is the shared history map (findings from earlier runs); every robot's planner
  // starts from it. `clock` stamps findings, as Planner's. `log` may be null.
  FleetServer(const route::RouteMap& map, HistoryMap history, std::vector<FleetRobotSpec> robots,
              PlannerConfig config, std::FILE* log, std::function<std::string()> clock = utc_now_iso8601);
  ~FleetServer();
  FleetServer(const FleetServer&) = delete;
  FleetServer& operator=(const FleetServer&) = delete;

  // Checks the robots (names, node ids, starts and goals: distinct, on decision points),
  // starts each session and makes the first fleet plan. An error names the robot.
  std::optional<std::string> begin();

  std::size_t size() const { return robots_.size(); }
  const FleetRobotSpec& spec(std::size_t i) const;
  // Robot i's session: the LinkListener of its node on the FleetLink.
  PlannerLinkServer& server(std::size_t i);
  const PlannerLinkServer& server(std::size_t i) const;
  const Planner& planner(std::size_t i) const;
  // The session of robot i's node: its link state tells the fleet whether the robot is there.
  void attach(std::size_t i, link::Session& session);
  void set_leave_after(std::uint64_t us) { leave_after_us_ = us; }

  // Starts the steps whose dependencies have ended, takes in failures and findings,
  // re-plans the fleet when due, then pumps every session.
  void pump(std::uint64_t now_us);

  // Every robot at its goal with nothing handed out or left, or the fleet cannot be planned.
  bool finished() const;
  // Robot i has left (and is not back): planned around, not for.
  bool left(std::size_t i) const;
  bool unreachable() const { return !unreachable_reason_.empty(); }
  const std::string& unreachable_reason() const { return unreachable_reason_; }
  bool at_goal(std::size_t i) const;
  const FleetPlan& plan() const { return plan_; }
  const HistoryMap& history() const { return shared_history_; }
  const FleetServeStats& stats() const { return stats_; }
  std::string status_line() const;
  // A re-plan waits for every robot to end the step it is on (a finding, a new goal).
  bool replan_due() const { return replan_due_; }

  // An operator command (console, tools/operator), on the loop's thread at its safe point
  // (between two pump()s). A robot's command names it ("a: pause"):
  //   status, pause, resume   that robot's session, as `planning_host serve`;
  //   goal X,Y,D              that robot's goal; the fleet re-plans once every robot has
  //                           ended the step it is on;
  //   block X,Y | unblock X,Y the fleet's model (the shared history map), with or
  //                           without a name; re-planned as a shared finding;
  //   status (no name)        the fleet's status line.
  // Everything else is refused with the reason (the fleet plan chooses the routes: no
  // criterion, rules, mode or cancel per robot; no questions, no quit); a command for a
  // robot without its name is refused naming the robots.
  OperatorAnswer operate(const OperatorCommand& c);

  // Robot i's place in the fleet plan, as the console shows it.
  struct RobotProgress {
    std::size_t step = 0;             // steps of the current plan ended
    std::size_t steps = 0;            // steps in the current plan
    const char* phase = "between";    // between (a step boundary), driving, returning, left, rejoining
    std::optional<Step> current;      // the step it is on, or waits to start
    std::vector<StepRef> waits_for;   // the other robots' steps that step waits for
  };
  RobotProgress progress(std::size_t i) const;

 private:
  struct Robot;
  std::optional<std::string> make_plan();
  void take_findings(Robot& r);
  void take_failure(std::size_t i);
  void finish_step(std::size_t i);
  void watch_presence(std::size_t i, std::uint64_t now_us);
  void leave(std::size_t i, std::uint64_t down_us);
  void rejoin(std::size_t i);
  void start_steps(std::size_t i);
  bool dependencies_ended(std::size_t i) const { return waiting_on(i).empty(); }
  std::vector<StepRef> waiting_on(std::size_t i) const;  // dependencies of i's next step not yet ended
  std::vector<RobotTask> tasks() const;                  // every robot from where it stands to its goal
  std::optional<std::size_t> robot_index(const std::string& name) const;
  std::string robot_names() const;
  OperatorAnswer answered(const std::string& command, bool accepted, std::string text);
  OperatorAnswer operate_cell(const OperatorCommand& c);
  OperatorAnswer set_robot_goal(std::size_t i, route::State goal);
  bool stands_at(std::size_t i, route::State s) const;
  void logf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));

  route::RouteMap map_;
  HistoryMap shared_history_;
  PlannerConfig config_;
  std::FILE* log_;
  std::function<std::string()> clock_;
  std::vector<std::unique_ptr<Robot>> robots_;
  FleetPlan plan_;
  Dependencies deps_;
  bool replan_due_ = false;
  std::uint64_t leave_after_us_ = kDefaultLeaveAfter_us;
  std::string unreachable_reason_;
  FleetServeStats stats_;
};

}  // namespace rig::planning::fleet
