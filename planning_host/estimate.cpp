#include "planning_host/estimate.hpp"

#include <algorithm>
#include <cmath>

namespace rig::planning {

std::string StateEstimate::to_string() const {
  const std::string mark = trusted ? "" : " untrusted";
  if (along_lo == along_hi) return route::to_string(at(along_lo)) + mark;
  const bool along_x = route::dx(from.dir) != 0;
  const route::State a = at(along_lo), b = at(along_hi);
  const int lo = along_x ? std::min(a.x, b.x) : std::min(a.y, b.y);
  const int hi = along_x ? std::max(a.x, b.x) : std::max(a.y, b.y);
  const std::string fixed = std::to_string(along_x ? from.y : from.x);
  const std::string d(1, route::dir_letter(from.dir));
  return (along_x ? "S(?," + fixed + "," + d + ") x in [" + std::to_string(lo) + "," + std::to_string(hi) + "]"
                  : "S(" + fixed + ",?," + d + ") y in [" + std::to_string(lo) + "," + std::to_string(hi) + "]") +
         mark;
}

namespace {

// The planner's best guess never stands on the decision point ahead on the line, nor on
// the one behind: the executor reports each decision point it passes, and a go-ahead ends
// at the next one, so a robot whose report still names `from` has reached neither.
// Rounding onto the junction would plan a turn where the robot cannot turn (issue 16: a
// control host killed 2.77 m into a 3.0 m go-ahead was placed on the junction; the planned
// turn-left lost the line and two free cells were recorded as blocked).
int short_of_the_next_decision_points(int along, int min_along, int max_along) {
  return std::clamp(along, min_along < 0 ? min_along + 1 : 0, max_along > 0 ? max_along - 1 : 0);
}

}  // namespace

StateEstimate estimate_state(const RouteModel& model, const route::ExecReport& r, OdometryTolerance tol) {
  StateEstimate e;
  e.from = {r.last_decision_point.x, r.last_decision_point.y, r.heading};
  // How far the line runs straight on from the decision point, ahead and behind
  // (ignoring obstacles).
  const auto ahead = model.lines().next_decision_point(e.from);
  const auto behind = model.lines().next_decision_point({e.from.x, e.from.y, route::turn_around(e.from.dir)});
  const int max_along = ahead ? ahead->cells : 0;
  const int min_along = behind ? -behind->cells : 0;
  e.trusted = r.position_trusted && !std::isnan(r.distance_since_dp_m);
  // A huge value is clamped by the line's ends below.
  const double d = std::isnan(r.distance_since_dp_m) ? 0.0 : std::clamp(r.distance_since_dp_m, -1e9, 1e9);
  const auto cells = [](double m) { return static_cast<int>(std::lround(m / route::kCellPitch_m)); };
  if (!e.trusted) {
    // Conservative: anywhere on the line; planning goes on from the executor's own guess
    // (go-ahead runs to the next decision point wherever on the line it starts).
    e.along_lo = min_along;
    e.along_hi = max_along;
    e.along_best = short_of_the_next_decision_points(cells(d), min_along, max_along);
    return e;
  }
  const double err = tol.fixed_m + tol.fraction * std::fabs(d);
  // The robot stands somewhere in [d - err, d + err] metres along, on the side of `from`
  // the sign says; a position belongs to the cell whose centre is nearest (cell centres
  // kCellPitch_m apart).
  const int lo_limit = d >= 0.0 ? 0 : min_along, hi_limit = d >= 0.0 ? max_along : 0;
  e.along_lo = std::clamp(cells(d - err), lo_limit, hi_limit);
  e.along_hi = std::clamp(cells(d + err), lo_limit, hi_limit);
  if (e.along_hi < e.along_lo) e.along_hi = e.along_lo;
  e.along_best = short_of_the_next_decision_points(std::clamp(cells(d), e.along_lo, e.along_hi), min_along, max_along);
  e.along_lo = std::min(e.along_lo, e.along_best);
  e.along_hi = std::max(e.along_hi, e.along_best);
  return e;
}

bool supports_finding(const route::ExecReport& r, const StateEstimate& e) {
  // Interrupted (the executor's own restart) and TargetNotAhead (its pose and the plan
  // disagree) say nothing about the route.
  return !r.ok && r.reason != route::FailReason::Interrupted &&
         r.reason != route::FailReason::TargetNotAhead && r.position_trusted && e.trusted;
}

route::ExecReport untrusted_at_dp(route::ExecReport r) {
  r.distance_since_dp_m = 0.0;
  r.position_trusted = false;
  return r;
}

}  // namespace rig::planning
