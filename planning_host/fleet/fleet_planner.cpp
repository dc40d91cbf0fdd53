#include "planning_host/fleet/fleet_planner.hpp"

#include <algorithm>
#include <memory>
#include <queue>
#include <set>

#include "route/map_generator.hpp"
#include <tuple>

namespace rig::planning::fleet {

using route::Cell;

std::optional<std::string> task_error(const SpaceTimeSearch& search, const std::vector<RobotTask>& tasks) {
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (auto why = search.endpoint_error(tasks[i].start, tasks[i].goal)) return "robot " + tasks[i].name + ": " + *why;
    for (std::size_t j = 0; j < i; ++j) {
      if (tasks[j].start.cell() == tasks[i].start.cell())
        return "robots " + tasks[j].name + " and " + tasks[i].name + " start on the same cell";
      if (tasks[j].goal.cell == tasks[i].goal.cell)
        return "robots " + tasks[j].name + " and " + tasks[i].name + " have the same goal cell (each parks on its own)";
    }
  }
  return std::nullopt;
}

std::vector<RobotTask> draw_tasks(const RouteModel& model, int robots, std::uint64_t seed) {
  std::vector<route::State> states;
  for (int y = 0; y < model.height(); ++y)
    for (int x = 0; x < model.width(); ++x)
      if (model.lines().is_decision_point({x, y}))
        for (route::Dir d : {route::Dir::N, route::Dir::E, route::Dir::S, route::Dir::W})
          if (model.passable_towards({x, y}, d)) states.push_back({x, y, d});
  std::vector<RobotTask> tasks;
  if (states.empty()) return tasks;
  route::SplitMix64 rng(seed);
  std::set<std::pair<int, int>> starts, goals;
  for (int draws = 0; static_cast<int>(tasks.size()) < robots && draws < 100 * robots; ++draws) {
    const route::State s = states[static_cast<std::size_t>(rng.below(static_cast<int>(states.size())))];
    const route::State g = states[static_cast<std::size_t>(rng.below(static_cast<int>(states.size())))];
    if (starts.count({s.x, s.y}) || goals.count({g.x, g.y})) continue;
    starts.insert({s.x, s.y});
    goals.insert({g.x, g.y});
    tasks.push_back({"r" + std::to_string(tasks.size() + 1), s, {g.cell(), {}}});
  }
  return tasks;
}

namespace {

// The automatic horizon (FleetOptions::horizon), or nullopt with the unreachable robot.
std::optional<Tick> horizon_for(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks,
                                const FleetOptions& options, std::string& error) {
  Tick lone_sum = 0;
  for (const RobotTask& t : tasks) {
    const auto lone = search.lone_cost(t.start, t.goal);
    if (!lone) {
      error = "robot " + t.name + ": goal " + to_string(t.goal) + " is unreachable from " + route::to_string(t.start);
      return std::nullopt;
    }
    lone_sum += *lone;
  }
  if (options.horizon > 0) return options.horizon;
  const Tick nodes = static_cast<Tick>(search.model().width()) * search.model().height() / 4 + 16;
  return lone_sum + 2 * nodes;
}

ReservationTable empty_table(const SpaceTimeSearch& s) { return {s.model().width(), s.model().height()}; }

// One prioritised round in `order`; the index (into tasks) of the robot that failed, or -1.
int prioritised_round(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const std::vector<int>& order,
                      Tick horizon, FleetPlan& plan, SearchStats& stats) {
  ReservationTable table = empty_table(search);
  plan.robots.assign(tasks.size(), RobotPlan{});
  for (int r : order) {
    const RobotTask& t = tasks[static_cast<std::size_t>(r)];
    // The later robots' starts are held until they move: at tick 0 each stands there.
    ReservationTable with_starts = table;
    for (int other : order)
      if (plan.robots[static_cast<std::size_t>(other)].steps.empty() && other != r)
        with_starts.hold(tasks[static_cast<std::size_t>(other)].start.cell(), 0, 0);
    auto planned = search.plan(t.start, t.goal, with_starts, horizon, &stats);
    if (!planned) return r;
    table.hold_plan(*planned);
    plan.robots[static_cast<std::size_t>(r)] = std::move(*planned);
  }
  return -1;
}

}  // namespace

FleetResult plan_prioritised(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options) {
  FleetResult result;
  if (auto why = task_error(search, tasks)) return {std::nullopt, *why, {}, 0};
  const auto horizon = horizon_for(search, tasks, options, result.error);
  if (!horizon) return result;
  std::vector<int> order(tasks.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  for (std::size_t round = 0; round <= tasks.size(); ++round) {
    FleetPlan plan;
    ++result.high_level_nodes;
    const int failed = prioritised_round(search, tasks, order, *horizon, plan, result.low_level);
    if (failed < 0) {
      result.plan = std::move(plan);
      return result;
    }
    result.error = "robot " + tasks[static_cast<std::size_t>(failed)].name + " found no way past the robots planned before it";
    order.erase(std::find(order.begin(), order.end(), failed));
    order.insert(order.begin(), failed);
  }
  return result;
}

FleetResult plan_each_alone(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options) {
  FleetResult result;
  if (auto why = task_error(search, tasks)) return {std::nullopt, *why, {}, 0};
  const auto horizon = horizon_for(search, tasks, options, result.error);
  if (!horizon) return result;
  FleetPlan plan;
  const ReservationTable none = empty_table(search);
  for (const RobotTask& t : tasks) plan.robots.push_back(*search.plan(t.start, t.goal, none, *horizon, &result.low_level));
  result.plan = std::move(plan);
  return result;
}

namespace {

struct Constraint {
  int robot = 0;
  Cell cell;
  Tick tick = 0;
};

// Plans are shared between a node and its children (a child replans one robot): memory per
// node is its constraints plus one pointer per robot.
struct CbsNode {
  std::vector<Constraint> constraints;
  std::vector<std::shared_ptr<const RobotPlan>> robots;
  Tick cost = 0;
  FleetPlan plan() const {
    FleetPlan p;
    for (const auto& r : robots) p.robots.push_back(*r);
    return p;
  }
};

// Replans `robot` of `node` under its constraints; false when it cannot.
bool replan(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, Tick horizon, CbsNode& node, int robot,
            SearchStats& stats) {
  ReservationTable table = empty_table(search);
  for (const Constraint& c : node.constraints)
    if (c.robot == robot) table.hold(c.cell, c.tick, c.tick);
  const RobotTask& t = tasks[static_cast<std::size_t>(robot)];
  auto planned = search.plan(t.start, t.goal, table, horizon, &stats);
  if (!planned) return false;
  node.robots[static_cast<std::size_t>(robot)] = std::make_shared<const RobotPlan>(std::move(*planned));
  node.cost = 0;
  for (const auto& r : node.robots) node.cost += r ? r->arrival() : 0;
  return true;
}

}  // namespace

FleetResult plan_cbs(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options) {
  FleetResult result;
  if (auto why = task_error(search, tasks)) return {std::nullopt, *why, {}, 0};
  const auto horizon = horizon_for(search, tasks, options, result.error);
  if (!horizon) return result;
  std::vector<CbsNode> nodes;  // every generated node; the queue holds indices
  CbsNode root;
  root.robots.resize(tasks.size());
  for (int r = 0; r < static_cast<int>(tasks.size()); ++r)
    if (!replan(search, tasks, *horizon, root, r, result.low_level)) {
      result.error = "robot " + tasks[static_cast<std::size_t>(r)].name + " has no plan";
      return result;
    }
  nodes.push_back(std::move(root));
  // (sum of costs, newest first): among nodes of equal cost the deepest is expanded first,
  // which on these maps, with many equal-cost symmetric conflicts, finds a conflict-free
  // node in far fewer expansions than oldest-first (measured in fleet_bench).
  using Item = std::tuple<Tick, std::int64_t>;  // (sum of costs, -generation order)
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  open.emplace(nodes[0].cost, 0);
  while (!open.empty()) {
    const auto index = static_cast<std::size_t>(-std::get<1>(open.top()));
    open.pop();
    if (++result.high_level_nodes > options.max_cbs_nodes) {
      result.error = "conflict-based search gave up after " + std::to_string(options.max_cbs_nodes) + " nodes";
      return result;
    }
    FleetPlan plan = nodes[index].plan();
    const auto conflict = first_conflict(plan);
    if (!conflict) {
      result.plan = std::move(plan);
      return result;
    }
    for (int robot : {conflict->robot_a, conflict->robot_b}) {
      CbsNode child{nodes[index].constraints, nodes[index].robots, nodes[index].cost};
      child.constraints.push_back({robot, conflict->cell, conflict->tick});
      if (!replan(search, tasks, *horizon, child, robot, result.low_level)) continue;
      nodes.push_back(std::move(child));
      open.emplace(nodes.back().cost, -static_cast<std::int64_t>(nodes.size() - 1));
    }
  }
  result.error = "no conflict-free plan exists within the horizon of " + std::to_string(*horizon) + " ticks";
  return result;
}

FleetResult plan_fleet(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options) {
  FleetResult cbs = plan_cbs(search, tasks, options);
  if (cbs.plan) return cbs;
  FleetResult prio = plan_prioritised(search, tasks, options);
  prio.low_level.expansions += cbs.low_level.expansions;
  prio.low_level.searches += cbs.low_level.searches;
  prio.high_level_nodes += cbs.high_level_nodes;
  if (!prio.plan) prio.error = cbs.error + "; prioritised planning: " + prio.error;
  return prio;
}

}  // namespace rig::planning::fleet
