#include "planning_host/fleet/fleet_plan.hpp"

#include <algorithm>
#include <map>
#include <sstream>
#include <tuple>

namespace rig::planning::fleet {

using route::Cell;
using route::State;

const char* motion_name(Motion m) {
  switch (m) {
    case Motion::GoAhead: return "go-ahead";
    case Motion::TurnLeft: return "turn-left";
    case Motion::TurnRight: return "turn-right";
    case Motion::TurnAround: return "turn-around";
    case Motion::Wait: return "wait";
  }
  return "?";
}

Tick FleetPlan::sum_of_costs() const {
  Tick sum = 0;
  for (const RobotPlan& r : robots) sum += r.arrival();
  return sum;
}

Tick FleetPlan::makespan() const {
  Tick latest = 0;
  for (const RobotPlan& r : robots) latest = std::max(latest, r.arrival());
  return latest;
}

namespace {

struct Hold {
  int robot = 0;
  Tick from = 0;  // [tick] closed interval
  Tick to = 0;
};

using CellKey = std::pair<int, int>;  // (y, x): row-major order, deterministic

std::map<CellKey, std::vector<Hold>> holds_by_cell(const FleetPlan& plan) {
  std::map<CellKey, std::vector<Hold>> holds;
  for (int r = 0; r < static_cast<int>(plan.robots.size()); ++r) {
    const RobotPlan& robot = plan.robots[static_cast<std::size_t>(r)];
    for (const Step& s : robot.steps)
      for_each_held_cell(s, [&](Cell c) { holds[{c.y, c.x}].push_back({r, s.start, s.end}); });
    const Cell parked = robot.final_state().cell();
    holds[{parked.y, parked.x}].push_back({r, robot.arrival(), kForever});
  }
  return holds;
}

}  // namespace

std::optional<Conflict> first_conflict(const FleetPlan& plan) {
  std::optional<Conflict> first;
  for (const auto& [key, holds] : holds_by_cell(plan))
    for (std::size_t i = 0; i < holds.size(); ++i)
      for (std::size_t j = i + 1; j < holds.size(); ++j) {
        const Hold &a = holds[i], &b = holds[j];
        if (a.robot == b.robot || a.to < b.from || b.to < a.from) continue;
        const Conflict c{std::min(a.robot, b.robot), std::max(a.robot, b.robot), {key.second, key.first},
                         std::max(a.from, b.from)};
        auto rank = [](const Conflict& k) { return std::tuple(k.tick, k.cell.y, k.cell.x, k.robot_a, k.robot_b); };
        if (!first || rank(c) < rank(*first)) first = c;
      }
  return first;
}

namespace {

std::optional<route::Dir> turned(Motion m, route::Dir d) {
  switch (m) {
    case Motion::TurnLeft: return route::turn_left(d);
    case Motion::TurnRight: return route::turn_right(d);
    case Motion::TurnAround: return route::turn_around(d);
    default: return std::nullopt;
  }
}

// Why one step is not a legal motion from `at`, or the empty string.
std::string step_error(const RouteModel& model, const Step& s, State at, Tick at_tick) {
  if (!(s.from == at)) return "starts at " + route::to_string(s.from) + ", not where the robot is, " + route::to_string(at);
  if (s.start != at_tick) return "starts at tick " + std::to_string(s.start) + ", not " + std::to_string(at_tick);
  if (!model.lines().is_decision_point(s.from.cell())) return "starts between decision points";
  if (s.motion == Motion::GoAhead) {
    const auto leg = model.leg(s.from);
    if (!leg || leg->cells != s.cells || !(leg->end == s.to.cell()) || s.to.dir != s.from.dir)
      return "is not an open leg of the model";
    return s.end - s.start == s.cells ? "" : "lasts the wrong number of ticks";
  }
  if (s.cells != 0) return "holds cells beyond its own";
  if (s.motion == Motion::Wait)
    return s.to == s.from && s.end - s.start == kWaitTicks ? "" : "is not a wait in place";
  const route::Dir d = *turned(s.motion, s.from.dir);
  if (!(s.to == State{s.from.x, s.from.y, d})) return "does not end in the turned heading";
  if (!model.passable_towards(s.from.cell(), d)) return "turns towards no passable route";
  const Tick ticks = s.motion == Motion::TurnAround ? kTurnAroundTicks : kTurnTicks;
  return s.end - s.start == ticks ? "" : "lasts the wrong number of ticks";
}

}  // namespace

std::optional<std::string> illegal_motion(const RouteModel& model, const FleetPlan& plan) {
  for (std::size_t r = 0; r < plan.robots.size(); ++r) {
    const RobotPlan& robot = plan.robots[r];
    State at = robot.start;
    Tick tick = 0;
    for (std::size_t k = 0; k < robot.steps.size(); ++k) {
      const Step& s = robot.steps[k];
      if (const std::string why = step_error(model, s, at, tick); !why.empty()) {
        std::ostringstream out;
        out << "robot " << r << " step " << k << " (" << motion_name(s.motion) << " from " << route::to_string(s.from)
            << ") " << why;
        return out.str();
      }
      at = s.to;
      tick = s.end;
    }
  }
  return std::nullopt;
}

Dependencies execution_dependencies(const FleetPlan& plan) {
  struct StepHold {
    StepRef ref;
    Tick end = 0;
  };
  std::map<CellKey, std::vector<StepHold>> holders;  // per cell, in plan order per robot
  for (int r = 0; r < static_cast<int>(plan.robots.size()); ++r) {
    const auto& steps = plan.robots[static_cast<std::size_t>(r)].steps;
    for (int k = 0; k < static_cast<int>(steps.size()); ++k)
      for_each_held_cell(steps[static_cast<std::size_t>(k)], [&](Cell c) {
        holders[{c.y, c.x}].push_back({{r, k}, steps[static_cast<std::size_t>(k)].end});
      });
  }
  Dependencies deps(plan.robots.size());
  for (int r = 0; r < static_cast<int>(plan.robots.size()); ++r) {
    const auto& steps = plan.robots[static_cast<std::size_t>(r)].steps;
    auto& robot_deps = deps[static_cast<std::size_t>(r)];
    robot_deps.resize(steps.size());
    for (int k = 0; k < static_cast<int>(steps.size()); ++k) {
      std::map<int, int> latest;  // other robot -> its latest step to wait for
      const Tick start = steps[static_cast<std::size_t>(k)].start;
      for_each_held_cell(steps[static_cast<std::size_t>(k)], [&](Cell c) {
        for (const StepHold& h : holders[{c.y, c.x}])
          if (h.ref.robot != r && h.end < start) {
            auto [it, inserted] = latest.emplace(h.ref.robot, h.ref.step);
            if (!inserted) it->second = std::max(it->second, h.ref.step);
          }
      });
      for (const auto& [robot, step] : latest) robot_deps[static_cast<std::size_t>(k)].push_back({robot, step});
    }
  }
  return deps;
}

}  // namespace rig::planning::fleet
