// RouteModel: the planning host's model of the environment (PAPER.md §2: "planning is
// simulation on a model of the environment"): the route lines of the map plus the cells
// known to be impassable (history map, execution reports, operator instructions).
//
// Decision points are those of the route lines: an obstacle on a line does not change
// where the real robot's line follower stops, it only makes the line impassable there.
// Memory: the map plus width*height bytes. Queries O(1) except leg(), O(cells followed).
#pragma once

#include <optional>
#include <vector>

#include "route/route_map.hpp"

namespace rig::planning {

class RouteModel {
 public:
  RouteModel() = default;
  explicit RouteModel(route::RouteMap lines)
      : lines_(std::move(lines)),
        blocked_(static_cast<std::size_t>(lines_.width()) * static_cast<std::size_t>(lines_.height()), 0) {}

  const route::RouteMap& lines() const { return lines_; }
  int width() const { return lines_.width(); }
  int height() const { return lines_.height(); }

  bool blocked(route::Cell c) const { return lines_.in_bounds(c) && blocked_[index(c)] != 0; }
  bool passable(route::Cell c) const { return lines_.is_route(c) && !blocked(c); }
  bool passable_towards(route::Cell c, route::Dir d) const { return passable(c) && passable(route::step(c, d)); }
  // Marks a cell impassable (or passable again). True when the model changed.
  bool set_blocked(route::Cell c, bool is_blocked) {
    if (!lines_.in_bounds(c) || (blocked_[index(c)] != 0) == is_blocked) return false;
    blocked_[index(c)] = is_blocked ? 1 : 0;
    return true;
  }

  // Following the line from s to the next decision point of the lines; nullopt when
  // there is no passable route ahead or a blocked cell lies on the way (end included).
  std::optional<route::Leg> leg(route::State s) const {
    if (!passable_towards(s.cell(), s.dir)) return std::nullopt;
    route::Leg l;
    route::Cell c = s.cell();
    do {
      c = route::step(c, s.dir);
      if (!passable(c)) return std::nullopt;
      ++l.cells;
    } while (!lines_.is_decision_point(c));
    l.end = c;
    return l;
  }

 private:
  std::size_t index(route::Cell c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(lines_.width()) + static_cast<std::size_t>(c.x);
  }
  route::RouteMap lines_;
  std::vector<unsigned char> blocked_;  // 1 = known impassable, row-major
};

}  // namespace rig::planning
