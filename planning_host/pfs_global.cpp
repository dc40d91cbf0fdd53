#include "planning_host/pfs_global.hpp"

#include <algorithm>

namespace rig::planning {

using route::Cell;
using route::Dir;
using route::State;

namespace {

// Vertex ids: ((y * width) + x) * 4 + dir.
// The robot stops only at decision points (or where an execution failed), so it can turn
// only there: turns are edges at decision-point cells and at `special`, the search's
// start vertex (the present state, possibly mid-edge after a failure).
constexpr std::uint32_t kNoVertex = 0xffffffffu;

struct Graph {
  const RouteModel& m;
  std::uint32_t special = kNoVertex;
  Motions motions = Motions::all();
  bool can_turn(State s) const { return m.lines().is_decision_point(s.cell()) || id(s) == special; }
  std::uint32_t id(State s) const {
    return ((static_cast<std::uint32_t>(s.y) * static_cast<std::uint32_t>(m.width()) + static_cast<std::uint32_t>(s.x)) << 2) |
           static_cast<std::uint32_t>(s.dir);
  }
  State state(std::uint32_t v) const {
    const std::uint32_t c = v >> 2;
    return {static_cast<int>(c % static_cast<std::uint32_t>(m.width())),
            static_cast<int>(c / static_cast<std::uint32_t>(m.width())), static_cast<Dir>(v & 3)};
  }
  std::size_t vertices() const { return static_cast<std::size_t>(m.width()) * static_cast<std::size_t>(m.height()) * 4; }

  // Successors of s in rule order (go-ahead, turn-left, turn-right, turn-around).
  template <class F>
  void successors(State s, F&& f) const {
    const Cell c = s.cell();
    if (!m.passable(c)) return;
    if (motions.allows(route::Action::GoAhead) && m.passable(route::step(c, s.dir)))
      f(State{c.x + route::dx(s.dir), c.y + route::dy(s.dir), s.dir}, kCellCost);
    if (!can_turn(s)) return;
    for (Dir d : {route::turn_left(s.dir), route::turn_right(s.dir), route::turn_around(s.dir)})
      if (motions.allows(turn_action(s.dir, d)) && m.passable(route::step(c, d))) f(State{c.x, c.y, d}, kTurnCost);
  }
  // Predecessors of s: p with an edge p -> s.
  template <class F>
  void predecessors(State s, F&& f) const {
    const Cell c = s.cell();
    if (!m.passable(c)) return;
    const Cell back = route::step(c, route::turn_around(s.dir));
    if (motions.allows(route::Action::GoAhead) && m.passable(back)) f(State{back.x, back.y, s.dir}, kCellCost);
    if (!m.passable(route::step(c, s.dir))) return;  // turning into s needs route in s.dir
    for (Dir d : {route::turn_right(s.dir), route::turn_left(s.dir), route::turn_around(s.dir)})
      if (motions.allows(turn_action(d, s.dir)) && can_turn(State{c.x, c.y, d})) f(State{c.x, c.y, d}, kTurnCost);
  }
};

struct AStarItem {
  Cost f, g;
  std::uint32_t v;
  friend bool operator>(const AStarItem& a, const AStarItem& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;  // deeper first among equal f
    return a.v > b.v;
  }
};


// Follows the cheapest successor (c + g) from start to goal; g values define the route.
std::vector<State> extract_path(const Graph& gr, const std::vector<Cost>& g, State start, State goal) {
  std::vector<State> path{start};
  State s = start;
  const std::size_t limit = gr.vertices() + 1;
  while (!(s == goal) && path.size() <= limit) {
    Cost best = kInfinity;
    State next{};
    gr.successors(s, [&](State t, Cost c) {
      const Cost gt = g[gr.id(t)];
      if (gt < kInfinity && c + gt < best) {
        best = c + gt;
        next = t;
      }
    });
    if (best >= kInfinity) return {};
    s = next;
    path.push_back(s);
  }
  return s == goal ? path : std::vector<State>{};
}

}  // namespace

DStarLite::DStarLite(const RouteModel& model) : model_(model) {}

Cost DStarLite::heuristic(std::uint32_t a, std::uint32_t b) const {
  const Graph gr{model_, special_, motions_};
  return manhattan_cost(gr.state(a).cell(), gr.state(b).cell());
}

DStarLite::Key DStarLite::calc_key(std::uint32_t v) const {
  const Cost m = std::min(g_[v], rhs_[v]);
  if (m >= kInfinity) return {kInfinity, kInfinity};
  return {m + heuristic(last_start_, v) + km_, m};
}

void DStarLite::reset(State goal) {
  const Graph gr{model_, special_, motions_};
  g_.assign(gr.vertices(), kInfinity);
  rhs_.assign(gr.vertices(), kInfinity);
  open_ = {};
  changed_.clear();
  special_ = kNoVertex;
  goal_ = goal;
  has_goal_ = true;
  has_last_start_ = false;
  km_ = 0;
  const std::uint32_t gv = gr.id(goal);
  rhs_[gv] = 0;
  last_start_ = gv;  // until the first compute(); keys are recomputed lazily
  open_.push({calc_key(gv), gv});
}

void DStarLite::cell_changed(Cell c) { changed_.push_back(c); }

void DStarLite::set_motions(Motions motions) {
  if (motions == motions_) return;
  motions_ = motions;
  if (has_goal_) reset(goal_);
}

void DStarLite::update_vertex(std::uint32_t v) {
  const Graph gr{model_, special_, motions_};
  if (v != gr.id(goal_)) {
    Cost best = kInfinity;
    gr.successors(gr.state(v), [&](State t, Cost c) {
      const Cost gt = g_[gr.id(t)];
      if (gt < kInfinity) best = std::min(best, c + gt);
    });
    rhs_[v] = best;
  }
  if (g_[v] != rhs_[v]) open_.push({calc_key(v), v});
}

void DStarLite::compute_shortest_path(std::uint32_t start, std::uint64_t& expansions) {
  const Graph gr{model_, special_, motions_};
  // The queue is lazy: an entry is stale when its vertex is consistent (g == rhs); an
  // entry whose key is below the vertex's current key is re-queued with the current key
  // (the D* Lite k_old < k_new case, which km also produces).
  while (!open_.empty()) {
    const Entry top = open_.top();
    if (g_[top.v] == rhs_[top.v]) {
      open_.pop();
      continue;
    }
    if (!(top.key < calc_key(start)) && rhs_[start] == g_[start]) break;
    open_.pop();
    const Key k_new = calc_key(top.v);
    if (top.key < k_new) {
      open_.push({k_new, top.v});
      continue;
    }
    if (k_new < top.key) continue;  // an older entry; the current one was queued later
    ++expansions;
    const State s = gr.state(top.v);
    if (g_[top.v] > rhs_[top.v]) {
      g_[top.v] = rhs_[top.v];
      gr.predecessors(s, [&](State p, Cost) { update_vertex(gr.id(p)); });
    } else {
      g_[top.v] = kInfinity;
      update_vertex(top.v);
      gr.predecessors(s, [&](State p, Cost) { update_vertex(gr.id(p)); });
    }
  }
}

SearchResult DStarLite::compute(State start) {
  SearchResult r;
  if (!has_goal_) return r;
  const Graph gr{model_, special_, motions_};
  const std::uint32_t sv = gr.id(start);
  if (has_last_start_) km_ += heuristic(last_start_, sv);
  const std::uint32_t old_special = special_;
  special_ = sv;  // the start's own turn edges (see Graph) move with it
  if (old_special != sv) {
    if (old_special != kNoVertex) update_vertex(old_special);
    update_vertex(sv);
  }
  last_start_ = sv;
  has_last_start_ = true;
  for (const Cell c : changed_) {
    for (int d = 0; d < 4; ++d) {
      const Dir dir = static_cast<Dir>(d);
      if (model_.lines().in_bounds(c)) update_vertex(gr.id(State{c.x, c.y, dir}));
      const Cell n = route::step(c, dir);
      if (!model_.lines().in_bounds(n)) continue;
      for (int e = 0; e < 4; ++e) update_vertex(gr.id(State{n.x, n.y, static_cast<Dir>(e)}));
    }
  }
  changed_.clear();
  compute_shortest_path(sv, r.expansions);
  total_expansions_ += r.expansions;
  if (g_[sv] >= kInfinity || !model_.passable(start.cell())) return r;
  r.path = extract_path(Graph{model_, special_, motions_}, g_, start, goal_);
  r.found = !r.path.empty();
  r.cost = r.found ? g_[sv] : kInfinity;
  return r;
}

AStar::AStar(const RouteModel& model) : model_(model) {}

SearchResult AStar::search(State start, State goal, Motions motions) {
  SearchResult r;
  Graph gr{model_, kNoVertex, motions};
  gr.special = gr.id(start);
  const std::size_t n = gr.vertices();
  if (g_.size() != n) {
    g_.assign(n, kInfinity);
    parent_.assign(n, 0);
    stamp_.assign(n, 0);
    closed_.assign(n, 0);
    gen_ = 0;
  }
  ++gen_;
  auto g = [&](std::uint32_t v) { return stamp_[v] == gen_ ? g_[v] : kInfinity; };
  if (!model_.passable(start.cell()) || !model_.passable(goal.cell())) return r;
  std::priority_queue<AStarItem, std::vector<AStarItem>, std::greater<>> open;
  const std::uint32_t sv = gr.id(start), gv = gr.id(goal);
  g_[sv] = 0;
  stamp_[sv] = gen_;
  open.push({manhattan_cost(start.cell(), goal.cell()), 0, sv});
  while (!open.empty()) {
    const AStarItem it = open.top();
    open.pop();
    if (closed_[it.v] == gen_ || it.g != g(it.v)) continue;
    closed_[it.v] = gen_;
    ++r.expansions;
    if (it.v == gv) break;
    gr.successors(gr.state(it.v), [&](State t, Cost c) {
      const std::uint32_t tv = gr.id(t);
      const Cost ng = it.g + c;
      if (ng < g(tv)) {
        g_[tv] = ng;
        stamp_[tv] = gen_;
        parent_[tv] = it.v;
        open.push({ng + manhattan_cost(t.cell(), goal.cell()), ng, tv});
      }
    });
  }
  if (g(gv) >= kInfinity) return r;
  r.found = true;
  r.cost = g(gv);
  for (std::uint32_t v = gv;; v = parent_[v]) {
    r.path.push_back(gr.state(v));
    if (v == sv) break;
  }
  std::reverse(r.path.begin(), r.path.end());
  return r;
}

std::vector<State> subgoals_of(const std::vector<State>& path) {
  std::vector<State> out;
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    if (path[i].dir != path[i + 1].dir) out.push_back(path[i]);
  if (!path.empty()) out.push_back(path.back());
  return out;
}

}  // namespace rig::planning
