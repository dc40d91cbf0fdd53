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
  };
  FleetRobotSpec spec;
  Planner planner;
  PlannerLinkServer server;
  Phase phase = Phase::Between;
  std::size_t next_step = 0;      // steps of the current fleet plan ended so far
  std::uint64_t failures_seen = 0;  // the session's failures the fleet has taken in
  std::size_t findings_seen = 0;    // the planner's history entries taken into the shared map
  bool waiting_noted = false;       // "waits for" logged for this step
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
    robot->server.set_hand_out_gate([robot] {
      return robot->phase != Robot::Phase::Between && robot->server.stats().failures == robot->failures_seen;
    });
    robot->findings_seen = robot->planner.history().entries().size();
  }
}

FleetServer::~FleetServer() = default;

const FleetRobotSpec& FleetServer::spec(std::size_t i) const { return robots_[i]->spec; }
PlannerLinkServer& FleetServer::server(std::size_t i) { return robots_[i]->server; }
const PlannerLinkServer& FleetServer::server(std::size_t i) const { return robots_[i]->server; }
const Planner& FleetServer::planner(std::size_t i) const { return robots_[i]->planner; }
void FleetServer::attach(std::size_t i, link::LinkEndpoint& endpoint) { robots_[i]->server.attach(endpoint); }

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
std::optional<std::string> FleetServer::make_plan() {
  RouteModel model(map_);
  shared_history_.apply_to(model);
  SpaceTimeSearch search(model);
  const std::vector<RobotTask> all = tasks();
  if (auto why = task_error(search, all)) return why;
  const FleetResult result = plan_prioritised(search, all);
  if (!result.plan) return "no fleet plan: " + result.error;
  plan_ = *result.plan;
  deps_ = execution_dependencies(plan_);
  ++stats_.plans;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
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
  if (r.next_step >= plan_.robots[i].steps.size()) {
    r.phase = Robot::Phase::Between;
    return;
  }
  const route::State from = plan_.robots[i].steps[r.next_step].from;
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
  if (r.phase == Robot::Phase::Driving && stands_at(i, plan_.robots[i].steps[r.next_step].to)) {
    ++r.next_step;
    r.phase = Robot::Phase::Between;
    r.waiting_noted = false;
  } else if (r.phase == Robot::Phase::Returning && r.planner.status() == PlannerStatus::AtGoal && r.server.handed() == 0) {
    r.phase = Robot::Phase::Between;
    logf("robot %s: back at %s; waiting for the fleet's re-plan", r.spec.name.c_str(),
         route::to_string(r.planner.present_state()).c_str());
  }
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
    take_findings(r);
    if (r.server.stats().failures != r.failures_seen) take_failure(i);
    finish_step(i);
  }
  if (replan_due_ && !unreachable()) {
    bool all_between = true;
    for (const auto& r : robots_) all_between = all_between && r->phase == Robot::Phase::Between;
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
    if (!at_goal(i)) return false;
  return true;
}

std::string FleetServer::status_line() const {
  std::string s;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = *robots_[i];
    s += (i ? "; " : "") + r.spec.name + " " + route::to_string(r.planner.present_state()) + " step " +
         std::to_string(r.next_step) + "/" + std::to_string(plan_.robots.empty() ? 0 : plan_.robots[i].steps.size());
  }
  return s;
}

FleetServer::RobotProgress FleetServer::progress(std::size_t i) const {
  const Robot& r = *robots_[i];
  RobotProgress p;
  p.step = r.next_step;
  p.steps = i < plan_.robots.size() ? plan_.robots[i].steps.size() : 0;
  p.phase = r.phase == Robot::Phase::Driving ? "driving" : r.phase == Robot::Phase::Returning ? "returning" : "between";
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
