// estimate: where the real robot stands after a failed execution, from what the executor
// knows (ExecReport: last decision point, heading, signed odometry displacement along the
// heading from it). PAPER.md §3.1's S(?, 9, E): the coordinate along the heading is an
// interval, not a number.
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
  int along_lo = 0;        // robot position, cells from `from` along from.dir [cells];
  int along_hi = 0;        // negative = behind it (it turned round after passing it)
  int along_best = 0;      // odometry rounded to the nearest cell, clamped into [lo, hi]
                           // and short of the decision points ahead and behind
  // false: the executor could not vouch for its position. [lo, hi] is then the whole
  // straight line through `from` (to the neighbouring decision points both ways) and no
  // finding may be drawn from the failure.
  bool trusted = true;
  route::State at(int along) const {
    return {from.x + route::dx(from.dir) * along, from.y + route::dy(from.dir) * along, from.dir};
  }
  route::State best() const { return at(along_best); }
  // "S(?,9,E) x in [5,7]" (or y in [..] when heading N/S; S(x,y,d) when the interval is one
  // cell), followed by " untrusted" when !trusted
  std::string to_string() const;
};

// Positions are clamped to the straight line of route cells through `from`: ahead of it up
// to the next decision point for a displacement >= 0, behind it back to the previous one
// for a negative one (the robot cannot have passed a decision point without reporting it).
// A report whose position is not trusted spans both sides (see StateEstimate::trusted).
// NaN counts as 0 and untrusted. Pure function.
StateEstimate estimate_state(const RouteModel& model, const route::ExecReport& report, OdometryTolerance tol);

// Whether a failure may be recorded in the history map. Never from an action cut short by
// the executor's own restart (it says nothing about the route), nor from a failure whose
// position is not trusted (the finding would be placed by a guess, and a false finding
// outlives the run in the persisted history map).
bool supports_finding(const route::ExecReport& report, const StateEstimate& estimate);
// `r` with a position that cannot be used: displacement 0, untrusted.
route::ExecReport untrusted_at_dp(route::ExecReport r);

}  // namespace rig::planning
