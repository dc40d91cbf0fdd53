#include "planning_host/dp_search.hpp"

#include <algorithm>
#include <functional>
#include <optional>

namespace rig::planning {

using dp_detail::Arc;
using dp_detail::Endpoints;
using dp_detail::Node;
using route::Cell;
using route::Dir;
using route::State;

namespace {

constexpr Node kNone = DecisionGraph::kNone;
constexpr std::uint64_t kUnbounded = ~std::uint64_t{0};

// Following the line from `from` in its heading: to the next decision point of the lines,
// or to `stop` if that state comes first. nullopt when no line runs ahead.
struct Ray {
  Cell end{};
  int cells = 0;
  bool at_stop = false;
};
std::optional<Ray> follow_line(const route::RouteMap& lines, State from, State stop) {
  if (!lines.is_route(route::step(from.cell(), from.dir))) return std::nullopt;
  Ray r{from.cell()};
  do {
    r.end = route::step(r.end, from.dir);
    ++r.cells;
    r.at_stop = State{r.end.x, r.end.y, from.dir} == stop;
  } while (!r.at_stop && !lines.is_decision_point(r.end));
  return r;
}

Arc forward_arc(Node to, int cells, Dir heading, bool turn) {
  return {to, static_cast<Cost>(cells) * kCellCost + (turn ? kTurnCost : 0), static_cast<std::uint32_t>(cells), heading, turn};
}

// The graph of one query: the decision-point graph, the motions, the virtual start and
// goal. Successors come in rule order (go-ahead, turn-left, turn-right, turn-around).
class Query {
 public:
  Query(const DecisionGraph& g, Motions m, const Endpoints& e) : g_(g), m_(m), e_(e) {}
  Node start_slot() const { return g_.nodes(); }
  Node goal_slot() const { return g_.nodes() + 1; }
  Cell cell(Node n) const {
    if (n < g_.nodes()) return g_.cell(DecisionGraph::dp_of(n));
    return n == start_slot() ? e_.start.cell() : e_.goal.cell();
  }

  template <class F>  // f(const Arc&)
  void successors(Node u, F&& f) const {
    if (u >= g_.nodes()) {
      if (u == start_slot())
        for (std::uint8_t i = 0; i < e_.start_arc_count; ++i) f(e_.start_arcs[i]);
      return;
    }
    const State s = g_.state(u);
    if (!passable(s.cell())) return;
    if (m_.allows(route::Action::GoAhead)) {
      if (u == e_.carrier) {
        if (e_.carrier_open) f(e_.carrier_arc);
      } else if (g_.leg_open(u)) {
        const DecisionGraph::Leg& l = g_.leg(u);
        f(forward_arc(DecisionGraph::node(l.end_dp, s.dir), l.cells, s.dir, false));
      }
    }
    for (Dir d : {route::turn_left(s.dir), route::turn_right(s.dir), route::turn_around(s.dir)})
      if (m_.allows(turn_action(s.dir, d)) && passable(route::step(s.cell(), d)))
        f(Arc{DecisionGraph::node(DecisionGraph::dp_of(u), d), kTurnCost, 0, d, true});
  }

  template <class F>  // f(Node from, Cost of the edge)
  void predecessors(Node v, F&& f) const {
    for (std::uint8_t i = 0; i < e_.start_arc_count; ++i)
      if (e_.start_arcs[i].to == v) f(start_slot(), e_.start_arcs[i].cost);
    if (v >= g_.nodes()) {
      if (v == goal_slot() && e_.carrier != kNone && e_.carrier_open && m_.allows(route::Action::GoAhead) &&
          passable(cell(e_.carrier)))
        f(e_.carrier, e_.carrier_arc.cost);
      return;
    }
    const State s = g_.state(v);
    if (!passable(s.cell())) return;
    if (m_.allows(route::Action::GoAhead)) leg_predecessor(v, s.dir, f);
    if (!passable(route::step(s.cell(), s.dir))) return;  // turning into s needs route in s.dir
    for (Dir d : {route::turn_right(s.dir), route::turn_left(s.dir), route::turn_around(s.dir)})
      if (m_.allows(turn_action(d, s.dir))) f(DecisionGraph::node(DecisionGraph::dp_of(v), d), kTurnCost);
  }

 private:
  bool passable(Cell c) const { return g_.model().passable(c); }
  // The leg arriving at v: the one leaving the neighbour behind in v's heading.
  template <class F>
  void leg_predecessor(Node v, Dir d, F&& f) const {
    const DecisionGraph::Leg& back = g_.leg(DecisionGraph::node(DecisionGraph::dp_of(v), route::turn_around(d)));
    if (back.end_dp == kNone) return;
    const Node p = DecisionGraph::node(back.end_dp, d);
    if (p != e_.carrier && g_.leg_open(p) && passable(g_.cell(back.end_dp)))
      f(p, static_cast<Cost>(back.cells) * kCellCost);
  }

  const DecisionGraph& g_;
  Motions m_;
  const Endpoints& e_;
};

// A virtual goal's carrier leg is open when its cells up to the goal are passable.
// True when that changed.
bool refresh_carrier(const DecisionGraph& g, Endpoints& e) {
  if (e.carrier == kNone) return false;
  const bool open = cells_passable(g.model(), g.cell(DecisionGraph::dp_of(e.carrier)), e.goal.dir,
                                   static_cast<int>(e.carrier_arc.cells));
  const bool changed = open != e.carrier_open;
  e.carrier_open = open;
  return changed;
}

void set_goal(const DecisionGraph& g, State goal, Endpoints& e) {
  e.goal = goal;
  e.carrier = kNone;
  e.carrier_open = false;
  const std::uint32_t dp = g.dp_at(goal.cell());
  if (dp != kNone) {
    e.goal_node = DecisionGraph::node(dp, goal.dir);
    return;
  }
  e.goal_node = g.nodes() + 1;
  const State back{goal.x, goal.y, route::turn_around(goal.dir)};
  const auto ray = follow_line(g.model().lines(), back, back);
  if (!ray) return;  // facing across its line: reachable only by turning where it stands
  e.carrier = DecisionGraph::node(g.dp_at(ray->end), goal.dir);
  e.carrier_arc = forward_arc(e.goal_node, ray->cells, goal.dir, false);
  refresh_carrier(g, e);
}

// The start's edges when it is not at a decision point: each motion in rule order, then
// the line (a robot mid-edge turns at most once, where it stands). Needs e.goal set.
void set_start(const DecisionGraph& g, Motions motions, State start, Endpoints& e) {
  e.start = start;
  e.start_arc_count = 0;
  const std::uint32_t dp = g.dp_at(start.cell());
  if (dp != kNone) {
    e.start_node = DecisionGraph::node(dp, start.dir);
    return;
  }
  e.start_node = g.nodes();
  const RouteModel& m = g.model();
  if (!m.passable(start.cell())) return;
  for (Dir h : {start.dir, route::turn_left(start.dir), route::turn_right(start.dir), route::turn_around(start.dir)}) {
    const bool turn = h != start.dir;
    const State turned{start.x, start.y, h};
    if (!motions.allows(turn ? turn_action(start.dir, h) : route::Action::GoAhead) || !m.passable(route::step(start.cell(), h)))
      continue;
    if (turned == e.goal) {
      e.start_arcs[e.start_arc_count++] = forward_arc(e.goal_node, 0, h, true);
      continue;
    }
    if (!motions.allows(route::Action::GoAhead)) continue;
    const auto ray = follow_line(m.lines(), turned, e.goal);
    if (!ray || !cells_passable(m, start.cell(), h, ray->cells)) continue;
    const Node to = ray->at_stop ? e.goal_node : DecisionGraph::node(g.dp_at(ray->end), h);
    e.start_arcs[e.start_arc_count++] = forward_arc(to, ray->cells, h, turn);
  }
}

// The cell-level states an arc passes, appended after the path's last state.
void append_arc(std::vector<State>& path, const Arc& a) {
  State s = path.back();
  if (a.turn) {
    s.dir = a.heading;
    path.push_back(s);
  }
  for (std::uint32_t i = 0; i < a.cells; ++i) {
    s = {s.x + route::dx(s.dir), s.y + route::dy(s.dir), s.dir};
    path.push_back(s);
  }
}

// From the start, at each node the first successor in rule order on a cheapest route
// (cost + g minimal; g: cost to the goal). Empty when g does not lead to the goal.
template <class G>
std::vector<State> cheapest_path(const Query& q, const Endpoints& e, G&& g, std::size_t max_nodes) {
  std::vector<State> path{e.start};
  for (Node u = e.start_node; u != e.goal_node;) {
    if (max_nodes-- == 0) return {};
    Arc best{};
    Cost best_cost = kInfinity;
    q.successors(u, [&](const Arc& a) {
      const Cost ga = g(a.to);
      if (ga < kInfinity && a.cost + ga < best_cost) {
        best_cost = a.cost + ga;
        best = a;
      }
    });
    if (best_cost >= kInfinity) return {};
    append_arc(path, best);
    u = best.to;
  }
  return path;
}

// The cell-level path along the parent pointers of a forward search (g: cost from the
// start), goal back to start.
template <class G>
std::vector<State> path_by_parents(const Query& q, const Endpoints& e, const std::vector<Node>& parent, G&& g) {
  std::vector<Node> chain{e.goal_node};
  while (chain.back() != e.start_node) chain.push_back(parent[chain.back()]);
  std::reverse(chain.begin(), chain.end());
  std::vector<State> path{e.start};
  for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
    bool appended = false;
    q.successors(chain[i], [&](const Arc& a) {
      if (appended || a.to != chain[i + 1] || g(chain[i]) + a.cost != g(a.to)) return;
      append_arc(path, a);
      appended = true;
    });
  }
  return path;
}

// Generation counters for O(1) start-over; on wrap-around every stamp is cleared.
void next_generation(std::uint32_t& gen, std::vector<std::uint32_t>& stamps) {
  if (++gen != 0) return;
  std::fill(stamps.begin(), stamps.end(), 0);
  gen = 1;
}

struct AStarItem {
  Cost f, g;
  Node v;
  friend bool operator>(const AStarItem& a, const AStarItem& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;  // deeper first among equal f
    return a.v > b.v;
  }
};

template <class T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

}  // namespace

// ---- DecisionGraphSearch ----------------------------------------------------------------

DecisionGraphSearch::DecisionGraphSearch(const RouteModel& model, double repair_budget_fraction)
    : model_(model), repair_budget_fraction_(repair_budget_fraction), graph_(model) {
  const std::size_t n = static_cast<std::size_t>(graph_.nodes()) + 2;
  g_.assign(n, kInfinity);
  rhs_.assign(n, kInfinity);
  stamp_.assign(n, 0);
}

void DecisionGraphSearch::touch(Node v) {
  if (stamp_[v] == gen_) return;
  stamp_[v] = gen_;
  g_[v] = rhs_[v] = kInfinity;
}

DecisionGraphSearch::Key DecisionGraphSearch::calc_key(Node v) const {
  const Cost m = std::min(g(v), rhs(v));
  if (m >= kInfinity) return {kInfinity, kInfinity};
  const Query q{graph_, motions_, ends_};
  return {m + manhattan_cost(ends_.start.cell(), q.cell(v)) + km_, m};
}

void DecisionGraphSearch::push(Node v) {
  open_.push_back({calc_key(v), v});
  std::push_heap(open_.begin(), open_.end(), std::greater<>{});
}

void DecisionGraphSearch::update_vertex(Node v) {
  if (v != ends_.goal_node) {
    Cost best = kInfinity;
    Query{graph_, motions_, ends_}.successors(v, [&](const Arc& a) {
      const Cost ga = g(a.to);
      if (ga < kInfinity) best = std::min(best, a.cost + ga);
    });
    if (best != rhs(v)) set_rhs(v, best);
  }
  if (g(v) != rhs(v)) push(v);
}

void DecisionGraphSearch::lower_rhs(Node v, Cost via) {
  if (v == ends_.goal_node || via >= rhs(v)) return;
  set_rhs(v, via);
  push(v);
}

// Overconsistent: g drops to rhs and lowers the predecessors' rhs through v.
// Underconsistent: g rises to infinity; predecessors whose rhs came through v recompute.
void DecisionGraphSearch::expand(Node v) {
  const Query q{graph_, motions_, ends_};
  if (g(v) > rhs(v)) {
    const Cost gv = rhs(v);
    set_g(v, gv);
    q.predecessors(v, [&](Node p, Cost c) { lower_rhs(p, c + gv); });
    return;
  }
  const Cost g_old = g(v);
  set_g(v, kInfinity);
  q.predecessors(v, [&](Node p, Cost c) {
    if (rhs(p) == c + g_old) update_vertex(p);
  });
  update_vertex(v);
}

bool DecisionGraphSearch::compute_shortest_path(std::uint64_t budget, std::uint64_t& expansions) {
  const Node s = ends_.start_node;
  // The queue is lazy: an entry is stale when its vertex is consistent; an entry below
  // the vertex's current key (km, the start moved) is re-queued with the current key.
  while (!open_.empty()) {
    const Entry top = open_.front();
    if (g(top.v) == rhs(top.v)) {
      std::pop_heap(open_.begin(), open_.end(), std::greater<>{});
      open_.pop_back();
      continue;
    }
    if (!(top.key < calc_key(s)) && rhs(s) == g(s)) break;
    if (expansions >= budget) return false;
    std::pop_heap(open_.begin(), open_.end(), std::greater<>{});
    open_.pop_back();
    const Key k_new = calc_key(top.v);
    if (top.key < k_new) {
      push(top.v);
      continue;
    }
    if (k_new < top.key) continue;  // an older entry; the current one was queued later
    ++expansions;
    expand(top.v);
  }
  return true;
}

void DecisionGraphSearch::start_over() {
  next_generation(gen_, stamp_);
  open_.clear();
  changed_nodes_.clear();
  km_ = 0;
  fresh_ = true;
  set_rhs(ends_.goal_node, 0);
  push(ends_.goal_node);
  if (has_start_ && ends_.start_node != ends_.goal_node) update_vertex(ends_.start_node);
}

void DecisionGraphSearch::reset(State goal) {
  graph_.refresh_all();
  set_goal(graph_, goal, ends_);
  // Until the first compute() the start is taken to be the goal: the goal's key is then
  // the least possible and is re-queued with its real key (km stays 0).
  set_start(graph_, motions_, goal, ends_);
  has_goal_ = true;
  has_start_ = false;
  scratch_expansions_ = 0;
  start_over();
}

void DecisionGraphSearch::set_motions(Motions motions) {
  if (motions == motions_) return;
  motions_ = motions;
  if (has_goal_) start_over();
}

void DecisionGraphSearch::cell_changed(Cell c) {
  graph_.refresh_legs_through(c, [&](Node n) { changed_nodes_.push_back(n); });
  // Turns at c and at the decision points next to c depend on c's passability.
  auto turns_at = [&](Cell p) {
    const std::uint32_t dp = graph_.dp_at(p);
    if (dp == kNone) return;
    for (int d = 0; d < 4; ++d) changed_nodes_.push_back(DecisionGraph::node(dp, static_cast<Dir>(d)));
  };
  turns_at(c);
  for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W}) turns_at(route::step(c, d));
}

// The virtual start is rebuilt wherever the robot now is; the old one's values go.
void DecisionGraphSearch::move_start(State start) {
  if (has_start_) km_ += manhattan_cost(ends_.start.cell(), start.cell());
  const Node slot = graph_.nodes();
  set_g(slot, kInfinity);
  set_rhs(slot, kInfinity);
  set_start(graph_, motions_, start, ends_);
  has_start_ = true;
  if (ends_.start_node == slot) update_vertex(slot);
}

void DecisionGraphSearch::apply_changes() {
  if (refresh_carrier(graph_, ends_)) changed_nodes_.push_back(ends_.carrier);
  for (const Node v : changed_nodes_) update_vertex(v);
  changed_nodes_.clear();
}

std::uint64_t DecisionGraphSearch::repair_budget() const {
  double estimate = static_cast<double>(scratch_expansions_);  // of the search from scratch
  if (scratch_distance_cells_ > 0) {
    const double ratio = route::manhattan(ends_.start.cell(), ends_.goal.cell()) /
                         static_cast<double>(scratch_distance_cells_);
    estimate *= std::min(1.0, ratio * ratio);
  }
  return std::max(kMinRepairBudget, static_cast<std::uint64_t>(repair_budget_fraction_ * estimate));
}

SearchResult DecisionGraphSearch::compute(State start) {
  if (!has_goal_) return {};
  move_start(start);
  apply_changes();
  std::uint64_t expansions = 0;
  const bool scratch = fresh_;
  bool repaired = true;
  if (!(start == ends_.goal)) {
    repaired = compute_shortest_path(scratch ? kUnbounded : repair_budget(), expansions);
    if (!repaired) {
      ++repairs_abandoned_;
      start_over();
    }
    const std::uint64_t before = scratch ? 0 : expansions;
    compute_shortest_path(kUnbounded, expansions);  // the search from scratch, if any
    if (fresh_) {
      scratch_expansions_ = expansions - before;
      scratch_distance_cells_ = route::manhattan(start.cell(), ends_.goal.cell());
    }
    fresh_ = false;
  }
  last_started_over_ = scratch || !repaired;
  total_expansions_ += expansions;
  SearchResult r = result();
  r.expansions = expansions;
  return r;
}

SearchResult DecisionGraphSearch::result() const {
  SearchResult r;
  if (!model_.passable(ends_.start.cell())) return r;
  if (ends_.start == ends_.goal) {
    r.found = true;
    r.cost = 0;
    r.path = {ends_.start};
    return r;
  }
  const Cost cost = g(ends_.start_node);
  if (cost >= kInfinity) return r;
  r.path = cheapest_path(Query{graph_, motions_, ends_}, ends_, [&](Node v) { return g(v); }, graph_.nodes() + 2);
  r.found = !r.path.empty();
  r.cost = r.found ? cost : kInfinity;
  return r;
}

std::size_t DecisionGraphSearch::memory_bytes() const {
  return graph_.memory_bytes() + bytes_of(g_) + bytes_of(rhs_) + bytes_of(stamp_) + bytes_of(open_) +
         bytes_of(changed_nodes_);
}

// ---- DecisionGraphAStar -----------------------------------------------------------------

void DecisionGraphAStar::begin_search() {
  const std::size_t n = static_cast<std::size_t>(graph_.nodes()) + 2;
  if (g_.size() != n) {
    g_.assign(n, kInfinity);
    parent_.assign(n, kNone);
    stamp_.assign(n, 0);
    closed_.assign(n, 0);
    gen_ = 0;
  }
  next_generation(gen_, stamp_);
  if (gen_ == 1) std::fill(closed_.begin(), closed_.end(), 0);
}

SearchResult DecisionGraphAStar::search(State start, State goal, Motions motions) {
  SearchResult r;
  Endpoints e;
  set_goal(graph_, goal, e);
  set_start(graph_, motions, start, e);
  begin_search();
  const RouteModel& m = graph_.model();
  if (!m.passable(start.cell()) || !m.passable(goal.cell())) return r;
  if (start == goal) return {true, 0, {start}, 1};
  auto g = [&](Node v) { return stamp_[v] == gen_ ? g_[v] : kInfinity; };
  const Query q{graph_, motions, e};
  std::vector<AStarItem> open{{manhattan_cost(start.cell(), goal.cell()), 0, e.start_node}};
  g_[e.start_node] = 0;
  stamp_[e.start_node] = gen_;
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), std::greater<>{});
    const AStarItem it = open.back();
    open.pop_back();
    if (closed_[it.v] == gen_ || it.g != g(it.v)) continue;
    closed_[it.v] = gen_;
    ++r.expansions;
    if (it.v == e.goal_node) break;
    q.successors(it.v, [&](const Arc& a) {
      const Cost ng = it.g + a.cost;
      if (ng >= g(a.to)) return;
      g_[a.to] = ng;
      stamp_[a.to] = gen_;
      parent_[a.to] = it.v;
      open.push_back({ng + manhattan_cost(q.cell(a.to), goal.cell()), ng, a.to});
      std::push_heap(open.begin(), open.end(), std::greater<>{});
    });
  }
  if (g(e.goal_node) >= kInfinity) return r;
  r.found = true;
  r.cost = g(e.goal_node);
  r.path = path_by_parents(q, e, parent_, g);
  return r;
}

std::size_t DecisionGraphAStar::memory_bytes() const {
  return bytes_of(g_) + bytes_of(parent_) + bytes_of(stamp_) + bytes_of(closed_);
}

}  // namespace rig::planning
