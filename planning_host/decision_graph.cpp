#include "planning_host/decision_graph.hpp"

#include <algorithm>

namespace rig::planning {

using route::Cell;
using route::Dir;

bool cells_passable(const RouteModel& m, Cell from, Dir d, int cells) {
  Cell c = from;
  for (int i = 0; i < cells; ++i) {
    c = route::step(c, d);
    if (!m.passable(c)) return false;
  }
  return true;
}

// One row-major pass. A leg east from a decision point ends at the next decision point
// of the row, a leg south at the next one of the column: walking along a line passes
// only cells between decision points, each with route on both sides along the line.
// `above` holds, per column, the last decision point seen in it.
DecisionGraph::DecisionGraph(const RouteModel& model) : model_(model) {
  const auto& lines = model.lines();
  for (int y = 0; y < model.height(); ++y)
    for (int x = 0; x < model.width(); ++x)
      if (lines.is_decision_point({x, y})) dp_cells_.push_back(linear({x, y}));
  legs_.assign(static_cast<std::size_t>(nodes()), Leg{});
  std::vector<std::uint32_t> above(static_cast<std::size_t>(model.width()), kNone);
  std::uint32_t left = kNone;  // the last decision point seen in this row
  for (std::uint32_t dp = 0; dp < decision_points(); ++dp) {
    const Cell c = cell(dp);
    if (left != kNone && cell(left).y != c.y) left = kNone;
    auto link = [&](std::uint32_t from, Dir d, std::uint32_t to, int cells) {
      legs_[node(from, d)] = {to, static_cast<std::uint16_t>(cells), 0, 0};
      legs_[node(to, route::turn_around(d))] = {from, static_cast<std::uint16_t>(cells), 0, 0};
    };
    if (left != kNone && lines.is_route(route::step(c, Dir::W))) link(left, Dir::E, dp, c.x - cell(left).x);
    const std::uint32_t up = above[static_cast<std::size_t>(c.x)];
    if (up != kNone && lines.is_route(route::step(c, Dir::N))) link(up, Dir::S, dp, c.y - cell(up).y);
    left = dp;
    above[static_cast<std::size_t>(c.x)] = dp;
  }
  refresh_all();
}

Cell DecisionGraph::cell(std::uint32_t dp) const {
  const std::uint32_t i = dp_cells_[dp], w = static_cast<std::uint32_t>(model_.width());
  return {static_cast<int>(i % w), static_cast<int>(i / w)};
}

std::uint32_t DecisionGraph::dp_at(Cell c) const {
  if (!model_.lines().in_bounds(c)) return kNone;
  const std::uint32_t i = linear(c);
  const auto it = std::lower_bound(dp_cells_.begin(), dp_cells_.end(), i);
  return it != dp_cells_.end() && *it == i ? static_cast<std::uint32_t>(it - dp_cells_.begin()) : kNone;
}

void DecisionGraph::refresh_leg(Node n) {
  Leg& l = legs_[n];
  l.open = l.end_dp != kNone && cells_passable(model_, cell(dp_of(n)), dir_of(n), l.cells) ? 1 : 0;
}

void DecisionGraph::refresh_all() {
  for (Node n = 0; n < nodes(); ++n) refresh_leg(n);
}

}  // namespace rig::planning
