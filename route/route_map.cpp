#include "route/route_map.hpp"

#include <cassert>

namespace rig::route {

RouteMap::RouteMap(int width, int height)
    : width_(width), height_(height),
      grid_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0),
      cells_(grid_.data()) {}

RouteMap RouteMap::view(int width, int height, const unsigned char* cells) {
  RouteMap m;
  m.width_ = width;
  m.height_ = height;
  m.cells_ = cells;
  return m;
}

// A copy of an owning map owns its own cells; a copy of a view is the same view.
RouteMap::RouteMap(const RouteMap& other)
    : width_(other.width_), height_(other.height_), grid_(other.grid_),
      cells_(other.is_view() ? other.cells_ : grid_.data()) {}

// The vector's buffer moves with it, so cells_ stays valid; the source is left empty.
RouteMap::RouteMap(RouteMap&& other) noexcept { *this = std::move(other); }

RouteMap& RouteMap::operator=(const RouteMap& other) {
  if (this != &other) *this = RouteMap(other);
  return *this;
}

RouteMap& RouteMap::operator=(RouteMap&& other) noexcept {
  if (this == &other) return *this;
  const bool view = other.is_view();
  width_ = other.width_;
  height_ = other.height_;
  grid_ = std::move(other.grid_);
  cells_ = view ? other.cells_ : grid_.data();
  other.width_ = other.height_ = 0;
  other.cells_ = nullptr;
  return *this;
}

void RouteMap::set_route(Cell c, bool route) {
  assert(!is_view() && "a RouteMap view is read-only");
  if (in_bounds(c) && !is_view()) grid_[index(c)] = route ? 1 : 0;
}

int RouteMap::route_degree(Cell c) const {
  int n = 0;
  for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W}) n += is_route(step(c, d)) ? 1 : 0;
  return n;
}

bool RouteMap::is_decision_point(Cell c) const {
  if (!is_route(c)) return false;
  if (route_degree(c) != 2) return true;
  // Two neighbours: a straight run unless they are not opposite (a corner).
  const bool ns = is_route(step(c, Dir::N)) && is_route(step(c, Dir::S));
  const bool ew = is_route(step(c, Dir::E)) && is_route(step(c, Dir::W));
  return !(ns || ew);
}

std::optional<Leg> RouteMap::next_decision_point(State s) const {
  Cell c = s.cell();
  if (!has_route_towards(c, s.dir)) return std::nullopt;
  Leg leg;
  do {
    c = step(c, s.dir);
    ++leg.cells;
  } while (!is_decision_point(c));
  leg.end = c;
  return leg;
}

}  // namespace rig::route
