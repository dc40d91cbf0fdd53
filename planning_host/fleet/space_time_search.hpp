// space_time_search: one robot's cheapest plan in space and time, keeping clear of cells
// other robots hold (prioritised planning) or that it must not hold (CBS constraints).
//
// The motion graph is the decision-point graph (decision_graph.hpp) with the fleet's
// motions and durations (fleet_plan.hpp): a go-ahead along an open leg, a turn towards a
// passable route, a wait. A state is (node, tick); its cost is the tick, so the search is
// A* on arrival time with the lone-robot distance to the goal as its heuristic (admissible:
// other robots only add waits). Ties: earlier arrival, then fewer turns, then the state
// nearer the goal, then first generated (deterministic).
//
// Cost: O(nodes * horizon) states at worst, each checking the cells of up to 5 motions
// against the table (O(holds of that cell)). Memory: 24 bytes per generated state plus the
// per-goal heuristic tables (4 bytes per node, one table per goal seen, kept).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "planning_host/decision_graph.hpp"
#include "planning_host/fleet/fleet_plan.hpp"

namespace rig::planning::fleet {

// Closed tick intervals per cell during which the searching robot may not hold the cell.
class ReservationTable {
 public:
  ReservationTable(int width, int height);
  void hold(route::Cell c, Tick from, Tick to);  // to may be kForever; ignored outside the map
  void hold_plan(const RobotPlan& plan);         // every step's cells and the parking
  bool free(route::Cell c, Tick from, Tick to) const;
  Tick latest_finite_end() const { return latest_finite_end_; }  // [tick] 0 when none

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<std::vector<std::pair<Tick, Tick>>> held_;  // per cell, row-major
  Tick latest_finite_end_ = 0;
};

// Where a robot must end: a decision point, facing `dir` or any way.
struct Goal {
  route::Cell cell;
  std::optional<route::Dir> dir;
};
std::string to_string(const Goal& g);  // "(15,9)" or "S(15,9,E)"

struct SearchStats {
  std::uint64_t expansions = 0;
  std::uint64_t searches = 0;
};

class SpaceTimeSearch {
 public:
  // The model is referenced and must outlive the search; its passability is read once.
  explicit SpaceTimeSearch(const RouteModel& model);

  const RouteModel& model() const { return graph_.model(); }
  // Why a robot cannot start at `start` or end at `goal` on this map, or nullopt.
  std::optional<std::string> endpoint_error(route::State start, const Goal& goal) const;
  // Ticks from start to goal with no other robot about; nullopt: unreachable.
  std::optional<Tick> lone_cost(route::State start, const Goal& goal);
  // The plan with the earliest arrival by `horizon` that holds no cell the table reserves
  // and then parks at the goal for ever; nullopt when there is none.
  // Precondition: endpoint_error(start, goal) is nullopt.
  std::optional<RobotPlan> plan(route::State start, const Goal& goal, const ReservationTable& table, Tick horizon,
                                SearchStats* stats = nullptr);

 private:
  struct Edge {
    DecisionGraph::Node to = DecisionGraph::kNone;
    Motion motion = Motion::Wait;
    Tick ticks = 0;
    int cells = 0;  // go-ahead only
  };
  const std::vector<Tick>& heuristic(const Goal& goal);
  bool at_goal(DecisionGraph::Node n, const Goal& goal) const;

  DecisionGraph graph_;
  std::vector<std::vector<Edge>> edges_;  // per node, in motion order
  std::map<std::pair<int, int>, std::vector<Tick>> heuristics_;  // (goal cell, dir or -1) -> ticks per node
};

}  // namespace rig::planning::fleet
