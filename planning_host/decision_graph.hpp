// DecisionGraph: the route lines as a graph of decision points (PAPER.md §3.1: the robot
// stops, and chooses, only at decision points; between them it follows the line).
//
// Nodes: (decision point, heading), 4 per decision point of the lines, numbered
// dp * 4 + dir with decision points in row-major order. The edges a search uses:
//   - the leg: from (p, d) along d to the next decision point q, arriving as (q, d); its
//     cells are step(p, d) .. q, i.e. `cells` cells from p in heading d (first cell +
//     length + direction; no list is stored). The leg is open when every one of its
//     cells is passable in the model;
//   - the turns at p (cost and rules: see dp_search.hpp), read from the model directly.
// A cell lies on the legs of one segment of each axis through it: a cell between
// decision points on 2 legs (one per direction of its segment), a decision point on the
// up to 4 legs that arrive at it (and it starts the 4 that leave it).
//
// Cost: construction O(cells) time, refresh_all() O(cells), refresh_legs_through()
// O(length of the segment), dp_at() O(log decision points), the rest O(1).
// Memory: 4 bytes per decision point + 8 bytes per node (36 bytes per decision point);
// the model is referenced, not copied, and must outlive the graph.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "planning_host/route_model.hpp"

namespace rig::planning {

class DecisionGraph {
 public:
  using Node = std::uint32_t;
  static constexpr std::uint32_t kNone = 0xffffffffu;

  struct Leg {
    std::uint32_t end_dp = kNone;  // the decision point it arrives at; kNone: no line ahead
    std::uint16_t cells = 0;       // cells travelled (>= 1 when there is a leg)
    std::uint8_t open = 0;         // 1: every cell of it is passable in the model
    std::uint8_t unused = 0;
  };

  // Reads the lines and the model's passability once. Precondition: sides <= 16384.
  explicit DecisionGraph(const RouteModel& model);

  const RouteModel& model() const { return model_; }
  std::uint32_t decision_points() const { return static_cast<std::uint32_t>(dp_cells_.size()); }
  std::uint32_t nodes() const { return decision_points() * 4; }
  static constexpr Node node(std::uint32_t dp, route::Dir d) { return dp * 4 + static_cast<std::uint32_t>(d); }
  static constexpr std::uint32_t dp_of(Node n) { return n >> 2; }
  static constexpr route::Dir dir_of(Node n) { return static_cast<route::Dir>(n & 3); }
  route::Cell cell(std::uint32_t dp) const;
  route::State state(Node n) const {
    const route::Cell c = cell(dp_of(n));
    return {c.x, c.y, dir_of(n)};
  }
  // The decision point at c, or kNone when c is none.
  std::uint32_t dp_at(route::Cell c) const;

  const Leg& leg(Node n) const { return legs_[n]; }
  bool leg_open(Node n) const { return legs_[n].open != 0; }

  // Re-reads the passability of the legs whose cells include c and calls
  // on_leg(source node) for each of them (whether or not its flag changed).
  template <class F>
  void refresh_legs_through(route::Cell c, F&& on_leg) {
    for_each_leg_through(c, [&](Node n) {
      refresh_leg(n);
      on_leg(n);
    });
  }
  // Re-reads every leg (after model changes nobody announced).
  void refresh_all();

  std::size_t memory_bytes() const {
    return dp_cells_.capacity() * sizeof(std::uint32_t) + legs_.capacity() * sizeof(Leg);
  }

 private:
  std::uint32_t linear(route::Cell c) const {
    return static_cast<std::uint32_t>(c.y) * static_cast<std::uint32_t>(model_.width()) + static_cast<std::uint32_t>(c.x);
  }
  void refresh_leg(Node n);
  template <class F>
  void for_each_leg_through(route::Cell c, F&& f) const;

  const RouteModel& model_;
  std::vector<std::uint32_t> dp_cells_;  // linear cell index of each decision point, ascending
  std::vector<Leg> legs_;                // one per node
};

// True when the `cells` cells after `from` in heading d are all passable.
bool cells_passable(const RouteModel& m, route::Cell from, route::Dir d, int cells);

template <class F>
void DecisionGraph::for_each_leg_through(route::Cell c, F&& f) const {
  const auto& lines = model_.lines();
  if (!lines.is_route(c)) return;
  if (const std::uint32_t dp = dp_at(c); dp != kNone) {
    // The legs arriving at c: from the neighbour decision point along each line.
    for (route::Dir d : {route::Dir::N, route::Dir::E, route::Dir::S, route::Dir::W}) {
      const Leg& out = legs_[node(dp, d)];
      if (out.end_dp != kNone) f(node(out.end_dp, route::turn_around(d)));
    }
    return;
  }
  // Between decision points: the segment's axis is the one with route on both sides.
  const route::Dir back = lines.is_route(route::step(c, route::Dir::W)) ? route::Dir::W : route::Dir::N;
  route::Cell p = c;
  while (!lines.is_decision_point(p)) p = route::step(p, back);
  const Node forward = node(dp_at(p), route::turn_around(back));
  f(forward);
  f(node(legs_[forward].end_dp, back));
}

}  // namespace rig::planning
