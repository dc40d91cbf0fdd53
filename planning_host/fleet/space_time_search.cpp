#include "planning_host/fleet/space_time_search.hpp"

#include <algorithm>
#include <queue>
#include <tuple>
#include <unordered_set>

namespace rig::planning::fleet {

using route::Cell;
using route::Dir;
using route::State;
using Node = DecisionGraph::Node;

ReservationTable::ReservationTable(int width, int height)
    : width_(width), height_(height), held_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {}

void ReservationTable::hold(Cell c, Tick from, Tick to) {
  if (c.x < 0 || c.y < 0 || c.x >= width_ || c.y >= height_) return;
  held_[static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(c.x)].emplace_back(from, to);
  if (to != kForever) latest_finite_end_ = std::max(latest_finite_end_, to);
}

void ReservationTable::hold_plan(const RobotPlan& plan) {
  for (const Step& s : plan.steps) for_each_held_cell(s, [&](Cell c) { hold(c, s.start, s.end); });
  hold(plan.final_state().cell(), plan.arrival(), kForever);
}

bool ReservationTable::free(Cell c, Tick from, Tick to) const {
  if (c.x < 0 || c.y < 0 || c.x >= width_ || c.y >= height_) return true;
  for (const auto& [a, b] : held_[static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(c.x)])
    if (!(b < from || to < a)) return false;
  return true;
}

std::string to_string(const Goal& g) {
  if (g.dir) return route::to_string(State{g.cell.x, g.cell.y, *g.dir});
  return "(" + std::to_string(g.cell.x) + "," + std::to_string(g.cell.y) + ")";
}

SpaceTimeSearch::SpaceTimeSearch(const RouteModel& model) : graph_(model), edges_(graph_.nodes()) {
  for (Node n = 0; n < graph_.nodes(); ++n) {
    const std::uint32_t dp = DecisionGraph::dp_of(n);
    const Dir d = DecisionGraph::dir_of(n);
    const Cell c = graph_.cell(dp);
    auto& out = edges_[n];
    if (graph_.leg_open(n)) {
      const auto& leg = graph_.leg(n);
      out.push_back({DecisionGraph::node(leg.end_dp, d), Motion::GoAhead, leg.cells, leg.cells});
    }
    const std::tuple<Motion, Dir, Tick> turns[] = {{Motion::TurnLeft, route::turn_left(d), kTurnTicks},
                                                   {Motion::TurnRight, route::turn_right(d), kTurnTicks},
                                                   {Motion::TurnAround, route::turn_around(d), kTurnAroundTicks}};
    for (const auto& [motion, to_dir, ticks] : turns)
      if (model.passable_towards(c, to_dir)) out.push_back({DecisionGraph::node(dp, to_dir), motion, ticks, 0});
    out.push_back({n, Motion::Wait, kWaitTicks, 0});
  }
}

std::optional<std::string> SpaceTimeSearch::endpoint_error(State start, const Goal& goal) const {
  const RouteModel& m = graph_.model();
  if (!m.lines().in_bounds(start.cell())) return "start " + route::to_string(start) + " is outside the map";
  if (graph_.dp_at(start.cell()) == DecisionGraph::kNone || !m.passable(start.cell()))
    return "start " + route::to_string(start) + " is not a passable decision point (robots stop only there)";
  if (graph_.dp_at(goal.cell) == DecisionGraph::kNone || !m.passable(goal.cell))
    return "goal " + to_string(goal) + " is not a passable decision point (robots stop only there)";
  return std::nullopt;
}

bool SpaceTimeSearch::at_goal(Node n, const Goal& goal) const {
  return graph_.cell(DecisionGraph::dp_of(n)) == goal.cell && (!goal.dir || DecisionGraph::dir_of(n) == *goal.dir);
}

// Dijkstra backwards from every goal node over the reversed motion graph (waits ignored).
const std::vector<Tick>& SpaceTimeSearch::heuristic(const Goal& goal) {
  const std::pair<int, int> key{goal.cell.y * graph_.model().width() + goal.cell.x,
                                goal.dir ? static_cast<int>(*goal.dir) : -1};
  if (auto it = heuristics_.find(key); it != heuristics_.end()) return it->second;
  std::vector<std::vector<std::pair<Node, Tick>>> into(graph_.nodes());
  for (Node n = 0; n < graph_.nodes(); ++n)
    for (const Edge& e : edges_[n])
      if (e.motion != Motion::Wait) into[e.to].emplace_back(n, e.ticks);
  std::vector<Tick> dist(graph_.nodes(), kForever);
  using Item = std::pair<Tick, Node>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  for (Node n = 0; n < graph_.nodes(); ++n)
    if (at_goal(n, goal)) open.emplace(dist[n] = 0, n);
  while (!open.empty()) {
    const auto [d, n] = open.top();
    open.pop();
    if (d != dist[n]) continue;
    for (const auto& [from, ticks] : into[n])
      if (d + ticks < dist[from]) open.emplace(dist[from] = d + ticks, from);
  }
  return heuristics_.emplace(key, std::move(dist)).first->second;
}

std::optional<Tick> SpaceTimeSearch::lone_cost(State start, const Goal& goal) {
  const Node n = DecisionGraph::node(graph_.dp_at(start.cell()), start.dir);
  const Tick h = heuristic(goal)[n];
  if (h == kForever) return std::nullopt;
  return h;
}

std::optional<RobotPlan> SpaceTimeSearch::plan(State start, const Goal& goal, const ReservationTable& table,
                                               Tick horizon, SearchStats* stats) {
  const std::vector<Tick>& h = heuristic(goal);
  const Node start_node = DecisionGraph::node(graph_.dp_at(start.cell()), start.dir);
  if (stats) ++stats->searches;
  if (h[start_node] == kForever) return std::nullopt;
  struct Record {
    Node node;
    Tick tick;
    std::int32_t parent;  // index into records, -1 for the start
    std::int32_t turns;   // turns on the way here: fewer win among equal arrivals
    Edge via;
  };
  std::vector<Record> records{{start_node, 0, -1, 0, {}}};
  // (f, turns, h, generation order) -> record index; the smallest first. For one (node,
  // tick) f is fixed, so the first record of it popped has the fewest turns: a robot that
  // must let another pass waits instead of turning to and fro.
  using Item = std::tuple<Tick, std::int32_t, Tick, std::int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  open.emplace(h[start_node], 0, h[start_node], 0);
  std::unordered_set<std::uint64_t> closed;
  auto key = [](Node n, Tick t) { return (static_cast<std::uint64_t>(t) << 32) | n; };
  while (!open.empty()) {
    const std::int32_t index = std::get<3>(open.top());
    open.pop();
    const Record rec = records[static_cast<std::size_t>(index)];
    if (!closed.insert(key(rec.node, rec.tick)).second) continue;
    if (stats) ++stats->expansions;
    const Cell here = graph_.cell(DecisionGraph::dp_of(rec.node));
    if (at_goal(rec.node, goal) && table.free(here, rec.tick, kForever)) {
      RobotPlan out{start, {}};
      for (std::int32_t i = index; records[static_cast<std::size_t>(i)].parent >= 0; i = records[static_cast<std::size_t>(i)].parent) {
        const Record& r = records[static_cast<std::size_t>(i)];
        const Record& p = records[static_cast<std::size_t>(r.parent)];
        out.steps.push_back({r.via.motion, graph_.state(p.node), graph_.state(r.node), p.tick, r.tick, r.via.cells});
      }
      std::reverse(out.steps.begin(), out.steps.end());
      return out;
    }
    for (const Edge& e : edges_[rec.node]) {
      const Tick next = rec.tick + e.ticks;
      if (next > horizon || h[e.to] == kForever || closed.count(key(e.to, next))) continue;
      bool clear = true;
      Step probe{e.motion, graph_.state(rec.node), graph_.state(e.to), rec.tick, next, e.cells};
      for_each_held_cell(probe, [&](Cell c) { clear = clear && table.free(c, rec.tick, next); });
      if (!clear) continue;
      const std::int32_t turns = rec.turns + (e.motion == Motion::GoAhead || e.motion == Motion::Wait ? 0 : 1);
      records.push_back({e.to, next, index, turns, e});
      open.emplace(next + h[e.to], turns, h[e.to], static_cast<std::int32_t>(records.size() - 1));
    }
  }
  return std::nullopt;
}

}  // namespace rig::planning::fleet
