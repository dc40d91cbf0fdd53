#include "planning_host/fleet/fleet_serve.hpp"

#include <cstdarg>
#include <set>

#include "planning_host/fleet/fleet_planner.hpp"
#include "planning_host/fleet/space_time_search.hpp"

namespace rig::planning::fleet {

// One robot: its planner and session (what `planning_host serve` has for one robot) and
// where it is in the fleet plan.
struct FleetServer::Robot {
  Robot(const FleetRobotSpec& s, const route::RouteMap& map, const HistoryMap& history, const PlannerConfig& config,
        std::FILE* log, const std::function<std::string()>& clock)
      : spec(s), planner(map, history, config, clock), server(planner, nullptr, log) {
    server.set_log_name(s.name);
  }
  enum class Phase : std::uint8_t {
    Between,    // at a step boundary: nothing is handed out
    Driving,    // the planner's goal is the step's end
    Returning,  // after a failure: back to where the step set out, within the leg it holds
    Left,       // its link down for leave_after: planned around, nothing handed out
    Rejoining,  // back after leaving: finishing the step it was on (held)
  };
  static const char* phase_name(Phase p) {
    switch (p) {
      case Phase::Driving: return "driving";
      case Phase::Returning: return "returning";
      case Phase::Left: return "left";
      case Phase::Rejoining: return "rejoining";
      case Phase::Between: break;
    }
    return "between";
  }
  // Hand-out is open in a step, on the way back and while finishing the held step.
  bool in_motion() const { return phase == Phase::Driving || phase == Phase::Returning || phase == Phase::Rejoining; }
  FleetRobotSpec spec;
  Planner planner;
  PlannerLinkServer server;
  Phase phase = Phase::Between;
  std::size_t next_step = 0;      // steps of the current fleet plan ended so far
  std::uint64_t failures_seen = 0;  // the session's failures the fleet has taken in
  std::size_t findings_seen = 0;    // the planner's history entries taken into the shared map
  bool waiting_noted = false;       // "waits for" logged for this step
  link::Session* endpoint = nullptr;  // its node's session (attach)
  std::optional<std::uint64_t> down_since_us;  // its link down since then (unset: up)
  std::optional<Step> held;          // the step it was on when it left, until it ends
  route::State left_at;              // Left: where it is taken to stand (a decision point)
  std::vector<route::Cell> left_cells;  // Left: the cells its body may be on
};

FleetServer::FleetServer(const route::RouteMap& map, HistoryMap history, std::vector<FleetRobotSpec> robots,
                         PlannerConfig config, std::FILE* log, std::function<std::string()> clock)
    : map_(map), shared_history_(std::move(history)), config_(std::move(config)), log_(log), clock_(std::move(clock)) {
  for (const FleetRobotSpec& s : robots)
    robots_.push_back(std::make_unique<Robot>(s, map_, shared_history_, config_, log_, clock_));
  for (auto& r : robots_) {
    Robot* robot = r.get();
    // Hand out only inside a step, and not after a failure the fleet has yet to take in
    // (the robot's planner re-plans at once; its detour is not reserved for it).
    robot->server.set_hand_out_gate(
        [robot] { return robot->in_motion() && robot->server.stats().failures == robot->failures_seen; });
    robot->findings_seen = robot->planner.history().entries().size();
  }
}

FleetServer::~FleetServer() = default;

const FleetRobotSpec& FleetServer::spec(std::size_t i) const { return robots_[i]->spec; }
PlannerLinkServer& FleetServer::server(std::size_t i) { return robots_[i]->server; }
const PlannerLinkServer& FleetServer::server(std::size_t i) const { return robots_[i]->server; }
const Planner& FleetServer::planner(std::size_t i) const { return robots_[i]->planner; }
void FleetServer::attach(std::size_t i, link::Session& endpoint) {
  robots_[i]->endpoint = &endpoint;
  robots_[i]->server.attach(endpoint);
}
bool FleetServer::left(std::size_t i) const { return robots_[i]->phase == Robot::Phase::Left; }

void FleetServer::logf(const char* fmt, ...) {
  if (!log_) return;
  std::va_list ap;
  va_start(ap, fmt);
  std::fputs("[fleet] ", log_);
  std::vfprintf(log_, fmt, ap);
  std::fputc('\n', log_);
  va_end(ap);
  std::fflush(log_);
}

std::optional<std::string> FleetServer::begin() {
  std::set<std::string> names;
  std::set<int> nodes;
  for (const auto& r : robots_) {
    const FleetRobotSpec& s = r->spec;
    if (s.name.empty()) return std::string("a robot without a name");
    if (!names.insert(s.name).second) return "two robots are named " + s.name;
    if (s.node < 1 || s.node > link::kMaxNodeId)
      return "robot " + s.name + ": node id " + std::to_string(s.node) + " is not in 1..15";
    if (!nodes.insert(s.node).second)
      return "robot " + s.name + ": node id " + std::to_string(s.node) + " is another robot's too";
    // The robot's session starts at rest: its planner's goal is where it stands, until the
    // fleet plan gives it its first step.
    if (auto err = r->server.begin(s.start, s.start, {})) return "robot " + s.name + ": " + *err;
  }
  return make_plan();
}

// Plans every robot from where it stands (a decision point: a step's end, or where a step
// that failed set out) to its goal around the cells the earlier robots hold in time.
// A robot that has left is no task: its cells are obstacles of the model, and its plan is
// to stand where it is, with no step.
std::optional<std::string> FleetServer::make_plan() {
  RouteModel model(map_);
  shared_history_.apply_to(model);
  std::vector<RobotTask> tasks;
  std::vector<std::size_t> planned;  // tasks[k] is robot planned[k]
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    if (r.phase == Robot::Phase::Left) {
      for (const route::Cell& c : r.left_cells) model.set_blocked(c, true);
      continue;
    }
    r.held.reset();  // between steps: the step it held has ended
    tasks.push_back({r.spec.name, r.planner.present_state(), r.spec.goal});
    planned.push_back(i);
  }
  SpaceTimeSearch search(model);
  if (auto why = task_error(search, tasks)) return why;
  const FleetResult result = plan_prioritised(search, tasks);
  if (!result.plan) return "no fleet plan: " + result.error;
  plan_.robots.assign(robots_.size(), RobotPlan{});
  for (std::size_t i = 0; i < robots_.size(); ++i) plan_.robots[i].start = robots_[i]->left_at;
  for (std::size_t k = 0; k < planned.size(); ++k) plan_.robots[planned[k]] = result.plan->robots[k];
  deps_ = execution_dependencies(plan_);
  ++stats_.plans;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    if (r.phase == Robot::Phase::Left) {
      logf("plan %llu: robot %s has left: planned around, on %zu cells at %s", static_cast<unsigned long long>(stats_.plans),
           r.spec.name.c_str(), r.left_cells.size(), route::to_string(r.left_at).c_str());
      continue;
    }
    r.next_step = 0;
    r.phase = Robot::Phase::Between;
    r.waiting_noted = false;
    logf("plan %llu: robot %s %s -> %s: %zu steps, arrives at tick %d", static_cast<unsigned long long>(stats_.plans),
         r.spec.name.c_str(), route::to_string(r.planner.present_state()).c_str(),
         to_string(r.spec.goal).c_str(), plan_.robots[i].steps.size(), plan_.robots[i].arrival());
  }
  replan_due_ = false;
  return std::nullopt;
}

bool FleetServer::stands_at(std::size_t i, route::State s) const {
  const Robot& r = *robots_[i];
  return r.planner.status() == PlannerStatus::AtGoal && r.server.handed() == 0 && r.planner.present_state() == s;
}

std::vector<RobotTask> FleetServer::tasks() const {
  std::vector<RobotTask> out;
  for (const auto& r : robots_) out.push_back({r->spec.name, r->planner.present_state(), r->spec.goal});
  return out;
}

std::vector<StepRef> FleetServer::waiting_on(std::size_t i) const {
  const Robot& r = *robots_[i];
  std::vector<StepRef> out;
  if (i >= deps_.size() || r.next_step >= deps_[i].size()) return out;
  for (const StepRef& d : deps_[i][r.next_step])
    if (robots_[static_cast<std::size_t>(d.robot)]->next_step <= static_cast<std::size_t>(d.step)) out.push_back(d);
  return out;
}

// New findings of robot r's planner go into the shared map; the fleet re-plans around them.
void FleetServer::take_findings(Robot& r) {
  const auto& entries = r.planner.history().entries();
  for (; r.findings_seen < entries.size(); ++r.findings_seen) {
    const HistoryEntry& e = entries[r.findings_seen];
    if (shared_history_.records_blocked(e.cell)) continue;
    shared_history_.record(e);
    ++stats_.findings_shared;
    replan_due_ = true;
    logf("robot %s found (%d,%d) impassable: in the shared history map; the fleet re-plans around it",
         r.spec.name.c_str(), e.cell.x, e.cell.y);
  }
}

// A failed action: the robot goes back to where its step set out (it holds the whole leg
// until the step ends, so the way back is its own), and the fleet re-plans once every
// robot is between steps.
void FleetServer::take_failure(std::size_t i) {
  Robot& r = *robots_[i];
  r.failures_seen = r.server.stats().failures;
  replan_due_ = true;
  const route::State present = r.planner.present_state();
  const std::vector<Step>& steps = plan_.robots[i].steps;
  const Step* step = r.held ? &*r.held : r.next_step < steps.size() ? &steps[r.next_step] : nullptr;
  if (!step) {
    r.phase = Robot::Phase::Between;
    return;
  }
  const route::State from = step->from;
  if (present.cell() == from.cell()) {
    r.phase = Robot::Phase::Between;
    logf("robot %s: step %zu failed at its start %s; waiting for the fleet's re-plan", r.spec.name.c_str(), r.next_step,
         route::to_string(present).c_str());
    return;
  }
  const route::State back{from.x, from.y, route::turn_around(from.dir)};
  if (auto err = r.server.set_goal(back, "the step failed: back to where it set out")) {
    r.phase = Robot::Phase::Between;
    unreachable_reason_ = "robot " + r.spec.name + " cannot go back to " + route::to_string(back) + ": " + *err;
    logf("%s", unreachable_reason_.c_str());
    return;
  }
  r.phase = Robot::Phase::Returning;
  logf("robot %s: step %zu failed at %s; going back to %s", r.spec.name.c_str(), r.next_step,
       route::to_string(present).c_str(), route::to_string(back).c_str());
}

void FleetServer::finish_step(std::size_t i) {
  Robot& r = *robots_[i];
  const bool still = r.planner.status() == PlannerStatus::AtGoal && r.server.handed() == 0;
  if (r.phase == Robot::Phase::Driving && stands_at(i, plan_.robots[i].steps[r.next_step].to)) {
    ++r.next_step;
    r.phase = Robot::Phase::Between;
    r.waiting_noted = false;
  } else if ((r.phase == Robot::Phase::Returning || r.phase == Robot::Phase::Rejoining) && still) {
    logf("robot %s: %s at %s; waiting for the fleet's re-plan", r.spec.name.c_str(),
         r.phase == Robot::Phase::Returning ? "back" : "has ended the step it was on when it left",
         route::to_string(r.planner.present_state()).c_str());
    r.phase = Robot::Phase::Between;
    r.held.reset();
  }
}

// A robot's link down for leave_after (and not at its goal, where it stays parked either
// way) leaves the fleet; its link up again brings it back.
void FleetServer::watch_presence(std::size_t i, std::uint64_t now_us) {
  Robot& r = *robots_[i];
  const bool up = r.endpoint && r.endpoint->is_up();
  if (up) {
    r.down_since_us.reset();
    if (r.phase == Robot::Phase::Left) rejoin(i);
    return;
  }
  if (!r.down_since_us) r.down_since_us = now_us;
  const bool parked = r.phase == Robot::Phase::Between && r.next_step >= plan_.robots[i].steps.size() &&
                      r.server.handed() == 0;
  if (r.phase != Robot::Phase::Left && !parked && now_us - *r.down_since_us >= leave_after_us_)
    leave(i, now_us - *r.down_since_us);
}

void FleetServer::leave(std::size_t i, std::uint64_t down_us) {
  Robot& r = *robots_[i];
  const std::vector<Step>& steps = plan_.robots[i].steps;
  // On a step only when an action of it went out: a robot that has had none (one that never
  // joined) still stands where the step sets out.
  if (!r.held && r.in_motion() && r.next_step < steps.size() && r.server.handed() > 0) r.held = steps[r.next_step];
  r.left_at = r.held ? r.held->from : r.planner.present_state();
  r.left_cells.clear();
  if (r.held)
    for_each_held_cell(*r.held, [&](route::Cell c) { r.left_cells.push_back(c); });
  else
    r.left_cells.push_back(r.left_at.cell());
  r.phase = Robot::Phase::Left;
  ++stats_.leaves;
  replan_due_ = true;
  std::string cells;
  for (const route::Cell& c : r.left_cells) cells += "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")";
  logf("robot %s left: its link down for %.1f s; its body is an obstacle on %s; the others are planned around it",
       r.spec.name.c_str(), static_cast<double>(down_us) / 1e6, cells.c_str());
}

void FleetServer::rejoin(std::size_t i) {
  Robot& r = *robots_[i];
  r.phase = r.held ? Robot::Phase::Rejoining : Robot::Phase::Between;
  ++stats_.rejoins;
  replan_due_ = true;
  logf("robot %s is back (link up)%s", r.spec.name.c_str(),
       r.held ? ": it ends the step it was on, then the fleet is planned again with it" : ": the fleet is planned again with it");
}

// Starts robot i's next steps while their dependencies have ended (a wait ends at once:
// what it waited for in plan time, the next step's dependencies wait for in real time).
void FleetServer::start_steps(std::size_t i) {
  Robot& r = *robots_[i];
  const auto& steps = plan_.robots[i].steps;
  while (r.phase == Robot::Phase::Between && r.next_step < steps.size()) {
    if (!dependencies_ended(i)) {
      if (!r.waiting_noted) {
        ++stats_.waits_for_others;
        std::string on;
        for (const StepRef& d : waiting_on(i))
          on += (on.empty() ? "" : ", ") + robots_[static_cast<std::size_t>(d.robot)]->spec.name + "#" + std::to_string(d.step);
        logf("robot %s: step %zu waits for %s to leave its cells", r.spec.name.c_str(), r.next_step, on.c_str());
        r.waiting_noted = true;
      }
      return;
    }
    const Step& s = steps[r.next_step];
    ++stats_.steps_started;
    if (s.motion == Motion::Wait) {
      ++r.next_step;
      r.waiting_noted = false;
      continue;
    }
    const std::string why = "fleet step " + std::to_string(r.next_step) + " (" + motion_name(s.motion) + ")";
    if (auto err = r.server.set_goal(s.to, why)) {
      unreachable_reason_ = "robot " + r.spec.name + ": " + why + " refused: " + *err;
      logf("%s", unreachable_reason_.c_str());
      return;
    }
    r.phase = Robot::Phase::Driving;
  }
}

void FleetServer::pump(std::uint64_t now_us) {
  for (std::size_t i = 0; i < robots_.size() && !unreachable(); ++i) {
    Robot& r = *robots_[i];
    watch_presence(i, now_us);
    if (r.phase == Robot::Phase::Left) continue;
    take_findings(r);
    if (r.server.stats().failures != r.failures_seen) take_failure(i);
    finish_step(i);
  }
  if (replan_due_ && !unreachable()) {
    bool all_between = true;
    for (const auto& r : robots_)
      all_between = all_between && (r->phase == Robot::Phase::Between || r->phase == Robot::Phase::Left);
    if (all_between)
      if (auto err = make_plan()) {
        unreachable_reason_ = *err;
        logf("%s", err->c_str());
      }
  }
  if (!replan_due_ && !unreachable())
    for (std::size_t i = 0; i < robots_.size(); ++i) start_steps(i);
  for (auto& r : robots_) r->server.pump(now_us);
}

bool FleetServer::at_goal(std::size_t i) const {
  const Robot& r = *robots_[i];
  return !replan_due_ && r.phase == Robot::Phase::Between && r.next_step >= plan_.robots[i].steps.size() &&
         r.server.handed() == 0;
}

bool FleetServer::finished() const {
  if (unreachable()) return true;
  for (std::size_t i = 0; i < robots_.size(); ++i)
    if (!at_goal(i) && !left(i)) return false;
  return true;
}

std::string FleetServer::status_line() const {
  std::string s;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = *robots_[i];
    s += (i ? "; " : "") + r.spec.name + (r.phase == Robot::Phase::Left ? " (left)" : "") + " " +
         route::to_string(r.planner.present_state()) + " step " +
         std::to_string(r.next_step) + "/" + std::to_string(plan_.robots.empty() ? 0 : plan_.robots[i].steps.size());
  }
  return s;
}

FleetServer::RobotProgress FleetServer::progress(std::size_t i) const {
  const Robot& r = *robots_[i];
  RobotProgress p;
  p.step = r.next_step;
  p.steps = i < plan_.robots.size() ? plan_.robots[i].steps.size() : 0;
  p.phase = Robot::phase_name(r.phase);
  if (p.step < p.steps) p.current = plan_.robots[i].steps[p.step];
  if (r.phase == Robot::Phase::Between && !replan_due_) p.waits_for = waiting_on(i);
  return p;
}

std::optional<std::size_t> FleetServer::robot_index(const std::string& name) const {
  for (std::size_t i = 0; i < robots_.size(); ++i)
    if (robots_[i]->spec.name == name) return i;
  return std::nullopt;
}

std::string FleetServer::robot_names() const {
  std::string s;
  for (const auto& r : robots_) s += (s.empty() ? "" : ", ") + r->spec.name;
  return s;
}

// Every answer of the fleet's own is logged: "[fleet] operator COMMAND: accepted|refused: TEXT".
OperatorAnswer FleetServer::answered(const std::string& command, bool accepted, std::string text) {
  logf("operator %s: %s: %s", command.c_str(), accepted ? "accepted" : "refused", text.c_str());
  return {accepted, std::move(text)};
}

OperatorAnswer FleetServer::operate(const OperatorCommand& c) {
  const auto answer = [&](bool accepted, std::string text) { return answered(to_text(c), accepted, std::move(text)); };
  if (c.verb == OperatorVerb::Status && c.robot.empty()) return {true, status_line()};
  if (c.verb == OperatorVerb::Block || c.verb == OperatorVerb::Unblock) return operate_cell(c);
  if (c.robot.empty())
    return answer(false, "a fleet: name the robot first ('NAME: " + to_text(c) + "'; robots: " + robot_names() + ")");
  const auto i = robot_index(c.robot);
  if (!i) return answer(false, "no robot '" + c.robot + "' in the fleet (robots: " + robot_names() + ")");
  OperatorCommand unnamed = c;
  unnamed.robot.clear();
  switch (c.verb) {
    case OperatorVerb::Status:
    case OperatorVerb::Pause:
    case OperatorVerb::Resume: return robots_[*i]->server.operate(unnamed);  // logged by the session, named
    case OperatorVerb::Goal: return set_robot_goal(*i, c.goal);
    case OperatorVerb::Cancel:
      return answer(false, "cancel is not for a fleet's robot: its actions are its fleet plan's steps (pause " + c.robot +
                               " holds its hand-over; goal gives it another)");
    case OperatorVerb::Criterion:
    case OperatorVerb::RuleRemove:
    case OperatorVerb::RuleRestore:
    case OperatorVerb::Mode:
      return answer(false, "the fleet plan chooses every robot's route (prioritised planning over the shared model); "
                           "criterion, rules and mode are planning_host serve's");
    case OperatorVerb::Answer: return answer(false, "no question is open: fleet-serve asks the operator none");
    case OperatorVerb::Quit:
      return answer(false, "fleet-serve ends when every robot is at its goal; quit is planning_host serve --interactive's");
    case OperatorVerb::Block:
    case OperatorVerb::Unblock: break;  // above
  }
  return answer(false, "not a fleet command");
}

// The fleet's model is the shared history map: an operator's block is a finding of its own
// (source "operator"), an unblock forgets one. Like a robot's finding, the fleet re-plans once
// every robot has ended the step it is on (a robot already on a step through the cell ends
// it: the model is the planner's, the world is not changed).
OperatorAnswer FleetServer::operate_cell(const OperatorCommand& c) {
  const auto answer = [&](bool accepted, std::string text) { return answered(to_text(c), accepted, std::move(text)); };
  const std::string cell = "(" + std::to_string(c.cell.x) + "," + std::to_string(c.cell.y) + ")";
  if (!c.robot.empty() && !robot_index(c.robot))
    return answer(false, "no robot '" + c.robot + "' in the fleet (robots: " + robot_names() + ")");
  if (unreachable()) return answer(false, "the fleet cannot be planned any more: " + unreachable_reason_);
  if (!map_.is_route(c.cell)) return answer(false, cell + " is not on a route of the map");
  if (c.verb == OperatorVerb::Block) {
    if (shared_history_.records_blocked(c.cell)) return answer(false, cell + " is already impassable in the fleet's model");
    for (const auto& r : robots_)
      if (r->planner.present_state().cell() == c.cell) return answer(false, "robot " + r->spec.name + " stands on " + cell);
    shared_history_.record(HistoryEntry{c.cell, robots_.front()->planner.present_state(), 0, 0, route::FailReason::None,
                                        0.0, clock_(), "operator"});
    replan_due_ = true;
    return answer(true, cell + " impassable in the fleet's model (every robot's): each robot ends the step it is on, "
                        "then the fleet re-plans around it");
  }
  if (!shared_history_.records_blocked(c.cell)) return answer(false, cell + " is not impassable in the fleet's model");
  for (const auto& r : robots_)
    if (r->planner.model().blocked(c.cell))
      return answer(false, cell + " is in robot " + r->spec.name + "'s own planner's model (its finding or the history "
                           "it started from): the fleet cannot clear it there");
  shared_history_.forget(c.cell);
  replan_due_ = true;
  return answer(true, cell + " passable again in the fleet's model: the fleet re-plans once each robot has ended its step");
}

OperatorAnswer FleetServer::set_robot_goal(std::size_t i, route::State goal) {
  Robot& r = *robots_[i];
  const auto answer = [&](bool accepted, std::string text) {
    return answered(r.spec.name + ": goal " + route::to_string(goal), accepted, std::move(text));
  };
  if (unreachable()) return answer(false, "the fleet cannot be planned any more: " + unreachable_reason_);
  RouteModel model(map_);
  shared_history_.apply_to(model);
  const SpaceTimeSearch search(model);
  std::vector<RobotTask> all = tasks();
  all[i].goal = Goal{goal.cell(), goal.dir};
  if (auto why = task_error(search, all)) return answer(false, *why);
  r.spec.goal = all[i].goal;
  replan_due_ = true;
  return answer(true, "robot " + r.spec.name + "'s goal is " + route::to_string(goal) +
                          ": the fleet re-plans once each robot has ended the step it is on");
}

}  // namespace rig::planning::fleet
