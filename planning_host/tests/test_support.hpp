// Helpers shared by the planning_host tests.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "planning_host/planner.hpp"
#include "planning_host/route_model.hpp"
#include "planning_host/sim_executor.hpp"
#include "route/map_generator.hpp"
#include "route/route_map.hpp"

namespace rig::planning::testing {

inline route::RouteMap load_map(const std::string& name) {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/" + name);
  if (auto* e = std::get_if<route::MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(r);
}

inline route::RouteMap parse_map(const std::string& text) {
  auto r = route::RouteMap::parse(text, "test.map");
  if (auto* e = std::get_if<route::MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(r);
}

inline std::string fixed_clock() { return "2026-12-14T00:00:00Z"; }

// Every step of a path is a legal motion on passable cells: one cell ahead, or a turn
// where the robot can stand (a decision point, or the start) towards a passable cell.
inline bool valid_path(const RouteModel& m, const std::vector<route::State>& path) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const route::State a = path[i], b = path[i + 1];
    if (!m.passable(a.cell()) || !m.passable(b.cell())) return false;
    const bool forward = a.dir == b.dir && b.cell() == route::step(a.cell(), a.dir);
    const bool turn = a.cell() == b.cell() && a.dir != b.dir &&
                      (m.lines().is_decision_point(a.cell()) || i == 0) && m.passable(route::step(b.cell(), b.dir));
    if (!forward && !turn) return false;
  }
  return true;
}

inline std::vector<TraceEvent> events_of(const Planner& p, TraceType t) {
  std::vector<TraceEvent> out;
  for (const auto& e : p.trace())
    if (e.type == t) out.push_back(e);
  return out;
}

inline std::vector<route::Cell> entered(const TraceEvent& possibilities) {
  std::vector<route::Cell> out;
  for (const auto& r : possibilities.ranked) out.push_back(r.enters);
  return out;
}

// A state on a route with its heading along a line through the cell (a goal the planner
// accepts); a decision point when asked. Precondition: the map has such a cell.
inline route::State random_state(const route::RouteMap& m, route::SplitMix64& rng, bool decision_point) {
  for (;;) {
    const route::Cell c{rng.below(m.width()), rng.below(m.height())};
    if (!m.is_route(c) || (decision_point && !m.is_decision_point(c))) continue;
    const auto d = static_cast<route::Dir>(rng.below(4));
    if (m.is_route(route::step(c, d)) || m.is_route(route::step(c, route::turn_around(d)))) return {c.x, c.y, d};
  }
}

// Up to n obstacles on route cells, none on or next to the start or the goal (a goal
// facing an obstacle is reachable only while the planner does not know it: a race, not a
// verdict). A cell may be drawn twice.
inline std::vector<route::Cell> random_obstacles(const route::RouteMap& m, route::SplitMix64& rng, route::State start,
                                                 route::State goal, int n) {
  const auto near = [](route::Cell a, route::Cell b) { return route::manhattan(a, b) <= 1; };
  std::vector<route::Cell> out;
  for (int tries = 0; static_cast<int>(out.size()) < n && tries < 1000; ++tries) {
    const route::Cell c{rng.below(m.width()), rng.below(m.height())};
    if (m.is_route(c) && !near(c, start.cell()) && !near(c, goal.cell())) out.push_back(c);
  }
  return out;
}

}  // namespace rig::planning::testing
