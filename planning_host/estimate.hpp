// estimate: where the real robot stands after a failed execution, from what the executor
// knows (ExecReport: last decision point, heading, odometry since it). PAPER.md §3.1's
// S(?, 9, E): the coordinate along the heading is an interval, not a number.
#pragma once

#include <string>

#include "planning_host/route_model.hpp"
#include "route/route.hpp"

namespace rig::planning {

// Odometry error bound: |true - measured| <= fixed_m + fraction * measured.
struct OdometryTolerance {
  double fixed_m = 0.30;   // [m]
  double fraction = 0.05;  // [1]
};

struct StateEstimate {
  route::State from;       // last decision point passed, with the heading at the failure
  int along_lo = 0;        // robot position, cells travelled from `from` [cells]
  int along_hi = 0;
  int along_best = 0;      // odometry rounded to the nearest cell, clamped into [lo, hi]
  route::State at(int along) const {
    return {from.x + route::dx(from.dir) * along, from.y + route::dy(from.dir) * along, from.dir};
  }
  route::State best() const { return at(along_best); }
  // "S(?,9,E) x in [5,7]" (or y in [..] when heading N/S; S(x,y,d) when the interval is one cell)
  std::string to_string() const;
};

// Positions are clamped to the straight line of route cells from `from` (the robot cannot
// have passed the next decision point without reporting it). Pure function.
StateEstimate estimate_state(const RouteModel& model, const route::ExecReport& report, OdometryTolerance tol);

}  // namespace rig::planning
