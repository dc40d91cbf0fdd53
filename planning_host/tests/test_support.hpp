// Helpers shared by the planning_host tests.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "planning_host/planner.hpp"
#include "planning_host/route_model.hpp"
#include "planning_host/sim_executor.hpp"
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

}  // namespace rig::planning::testing
