#include "planning_host/estimate.hpp"

#include <algorithm>
#include <cmath>

namespace rig::planning {

std::string StateEstimate::to_string() const {
  if (along_lo == along_hi) return route::to_string(at(along_lo));
  const bool along_x = route::dx(from.dir) != 0;
  const route::State a = at(along_lo), b = at(along_hi);
  const int lo = along_x ? std::min(a.x, b.x) : std::min(a.y, b.y);
  const int hi = along_x ? std::max(a.x, b.x) : std::max(a.y, b.y);
  const std::string fixed = std::to_string(along_x ? from.y : from.x);
  const std::string d(1, route::dir_letter(from.dir));
  return along_x ? "S(?," + fixed + "," + d + ") x in [" + std::to_string(lo) + "," + std::to_string(hi) + "]"
                 : "S(" + fixed + ",?," + d + ") y in [" + std::to_string(lo) + "," + std::to_string(hi) + "]";
}

StateEstimate estimate_state(const RouteModel& model, const route::ExecReport& r, OdometryTolerance tol) {
  StateEstimate e;
  e.from = {r.last_decision_point.x, r.last_decision_point.y, r.heading};
  // How far the line runs straight on from the decision point (ignoring obstacles).
  const auto leg = model.lines().next_decision_point(e.from);
  const int max_along = leg ? leg->cells : 0;
  // NaN and negative odometry count as 0; a huge value is clamped by max_along below.
  const double d = std::min(std::max(0.0, r.distance_since_dp_m), 1e9);
  const double err = tol.fixed_m + tol.fraction * d;
  // The robot stands somewhere in [d - err, d + err] metres along; a position belongs to
  // the cell whose centre is nearest (cell centres kCellPitch_m apart).
  e.along_lo = std::clamp(static_cast<int>(std::lround(std::max(0.0, d - err) / route::kCellPitch_m)), 0, max_along);
  e.along_hi = std::clamp(static_cast<int>(std::lround((d + err) / route::kCellPitch_m)), 0, max_along);
  if (e.along_hi < e.along_lo) e.along_hi = e.along_lo;
  e.along_best = std::clamp(static_cast<int>(std::lround(d / route::kCellPitch_m)), e.along_lo, e.along_hi);
  return e;
}

}  // namespace rig::planning
