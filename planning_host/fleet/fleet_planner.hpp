// fleet_planner: plans for several robots on one route map that never hold one cell at
// one tick (fleet_plan.hpp), by two methods and a lower bound:
//   - prioritised planning (Erdmann & Lozano-Perez 1987; Silver 2005): robots are planned
//     one after another, each keeping clear of the cells the earlier ones hold in time (a
//     reservation table, as Open-RMF's traffic schedule keeps). Fast, not complete: an
//     earlier robot parked on a later one's only way makes the later one fail. On a failure
//     the failing robot moves to the front and planning starts again, at most once per
//     robot;
//   - conflict-based search (CBS, Sharon et al. 2015): a best-first search over sets of
//     constraints "robot r must not hold cell c at tick t", one single-robot search per
//     node; it returns a plan with the least sum of arrival ticks (optimal) if it finds
//     one within max_cbs_nodes high-level nodes;
//   - each robot alone (the lower bound of every robot's arrival; its plans may conflict).
// Robots are given in priority order. Every robot starts and ends at a decision point;
// starts must differ and goal cells must differ (each robot parks on its own).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/fleet/fleet_plan.hpp"
#include "planning_host/fleet/space_time_search.hpp"

namespace rig::planning::fleet {

struct RobotTask {
  std::string name;  // names the robot in errors
  route::State start;
  Goal goal;
};

struct FleetOptions {
  // The last tick a plan may use; 0: automatic (the sum of the lone costs plus two ticks
  // per motion-graph node, enough for every robot to wait out all the others).
  Tick horizon = 0;
  std::uint64_t max_cbs_nodes = 20000;  // CBS gives up after expanding this many nodes
};

struct FleetResult {
  std::optional<FleetPlan> plan;  // nullopt: see error
  std::string error;              // why there is no plan (names the robot)
  SearchStats low_level;          // single-robot searches and their expansions
  std::uint64_t high_level_nodes = 0;  // CBS nodes expanded; prioritised: planning rounds
};

// `robots` tasks with distinct start cells and distinct goal cells drawn from the map's
// decision points (starts facing a passable route, goals facing any way), reproducibly
// from `seed`; fewer when the map has too few decision points. For benchmarks, tests and
// the demo's seeded random assignment.
std::vector<RobotTask> draw_tasks(const RouteModel& model, int robots, std::uint64_t seed);

// Why the tasks cannot be planned at all (an endpoint not at a decision point, two robots
// with one start or one goal cell), or nullopt.
std::optional<std::string> task_error(const SpaceTimeSearch& search, const std::vector<RobotTask>& tasks);

FleetResult plan_prioritised(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options = {});
FleetResult plan_cbs(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options = {});
// CBS within options.max_cbs_nodes, else prioritised planning: the optimum where it can be
// found in time, a conflict-free plan otherwise. The result's error names both failures.
FleetResult plan_fleet(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options = {});
// Each robot's lone cheapest plan, ignoring the others; may conflict.
FleetResult plan_each_alone(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options = {});

}  // namespace rig::planning::fleet
