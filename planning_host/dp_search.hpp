// PFS global mode on the decision-point graph (decision_graph.hpp): the same routes and
// costs as the cell-level searches of pfs_global.hpp, with one node per (decision point,
// heading) instead of one vertex per (cell, heading).
//
// Edges and costs (the cell-level rules, pfs_global.hpp): a leg costs cells * kCellCost
// and exists when it is open and go-ahead is allowed; a turn at a decision point costs
// kTurnCost and exists when its action is allowed and the cell in the new heading is
// passable. Nothing stands on an impassable cell.
//
// Start and goal anywhere: a start that is not at a decision point (mid-edge after a
// failure, where the robot may turn once) is a virtual node whose edges are its four
// motions, each followed by the line to the next decision point (or to the goal, if the
// goal lies on the way). A goal that is not at a decision point is a virtual node reached
// by the leg that passes it: that leg's go-ahead ends at the goal (the route stops there).
//
// Result: SearchResult as the cell-level searches give it — one route::State per
// cell-level edge, start .. goal — so subgoals_of() and the local mode read it unchanged.
// Tie-breaking equals DStarLite's: from the start, at each node the first motion in rule
// order (go-ahead, turn-left, turn-right, turn-around) that stays on a cheapest route.
//
// DecisionGraphSearch is D* Lite (Koenig & Likhachev 2002, the optimised version: a
// lowered g only lowers its predecessors' rhs) from the goal backwards, so the start may
// move (key modifier km).
//
// Bounded repair. A re-plan after changes repairs the previous search, but only up to an
// expansion budget; a repair that reaches it is abandoned and the search starts over
// from scratch (O(1), then a normal first search). The budget is a fraction
// (repair_budget_fraction, default kRepairBudgetFraction = 1/8) of what a search from
// scratch is estimated to cost from the present start: the expansions of the last search
// from scratch, scaled by (distance to the goal now / then)^2 and never up (a search from
// scratch on these maps grows with the area between start and goal), at least
// kMinRepairBudget. A re-plan therefore costs at most budget + one search from scratch on
// this graph. Why 1/8 (measured, planner_bench): the largest repair there needs 0.085 of
// the estimate, so none is cut short; a search from scratch on this graph takes 0.45 of
// the time of A* on the cell graph from the same start (0.86 at worst), and a repair
// expansion costs about 1.6 first-search ones, so an abandoned repair adds about 0.2 of a
// search from scratch: budget + search from scratch stays below A* on the cell graph.
// That is a bound in expansions; in time it rests on those measured costs.
//
// Memory: the graph (36 bytes per decision point) + 20 bytes per node (g, rhs, generation)
// + the open queue (24 bytes per entry). Start-over is O(1): a generation stamp marks
// which values belong to the current search. Single-threaded, deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "planning_host/decision_graph.hpp"
#include "planning_host/pfs_global.hpp"

namespace rig::planning {

namespace dp_detail {

using Node = DecisionGraph::Node;

// One edge as the searches see it; `cells` forward cells after an optional turn.
struct Arc {
  Node to = DecisionGraph::kNone;
  Cost cost = 0;
  std::uint32_t cells = 0;
  route::Dir heading = route::Dir::N;  // heading on the cells (after the turn)
  bool turn = false;
};

// The query's start and goal as nodes: decision-point nodes, or the two virtual slots
// after the graph's nodes (start: nodes(), goal: nodes() + 1).
struct Endpoints {
  route::State start{}, goal{};
  Node start_node = DecisionGraph::kNone, goal_node = DecisionGraph::kNone;
  std::array<Arc, 4> start_arcs{};  // a virtual start's edges, in rule order
  std::uint8_t start_arc_count = 0;
  Node carrier = DecisionGraph::kNone;  // a virtual goal's predecessor: the leg passing it
  Arc carrier_arc{};
  bool carrier_open = false;
};

}  // namespace dp_detail

class DecisionGraphSearch {
 public:
  // Builds the graph from `model` (O(cells)); `model` must outlive the search and its
  // changes are announced with cell_changed().
  static constexpr double kRepairBudgetFraction = 0.125;
  static constexpr std::uint64_t kMinRepairBudget = 64;  // [expansions]

  // `repair_budget_fraction`: see "Bounded repair" above (other values: tests, benchmark).
  explicit DecisionGraphSearch(const RouteModel& model, double repair_budget_fraction = kRepairBudgetFraction);

  // Starts over for a new goal; re-reads the whole model (O(cells)), so changes made
  // before it need not be announced.
  void reset(route::State goal);
  // Restricts the graph to these motions (default: all four); a change starts over.
  void set_motions(Motions motions);
  Motions motions() const { return motions_; }
  // model.passable(c) may have changed: the legs through c are re-read now (O(segment
  // length)); the search takes it into account at the next compute().
  void cell_changed(route::Cell c);
  // The cheapest route from start to the goal on the current model. Expansions counted
  // are those of this call (an abandoned repair's included).
  SearchResult compute(route::State start);

  std::uint64_t total_expansions() const { return total_expansions_; }
  bool has_goal() const { return has_goal_; }
  route::State goal() const { return ends_.goal; }
  // The last compute() searched from scratch (first search, or an abandoned repair).
  bool last_started_over() const { return last_started_over_; }
  std::uint64_t repairs_abandoned() const { return repairs_abandoned_; }
  // The expansion budget of a repair from the present start (see "Bounded repair").
  std::uint64_t repair_budget() const;
  const DecisionGraph& graph() const { return graph_; }
  std::size_t memory_bytes() const;

 private:
  using Node = dp_detail::Node;
  struct Key {
    Cost k1, k2;
    friend bool operator<(const Key& a, const Key& b) { return a.k1 != b.k1 ? a.k1 < b.k1 : a.k2 < b.k2; }
  };
  struct Entry {
    Key key;
    Node v;
    friend bool operator>(const Entry& a, const Entry& b) { return b.key < a.key || (!(a.key < b.key) && a.v > b.v); }
  };
  Cost g(Node v) const { return stamp_[v] == gen_ ? g_[v] : kInfinity; }
  Cost rhs(Node v) const { return stamp_[v] == gen_ ? rhs_[v] : kInfinity; }
  void touch(Node v);
  void set_g(Node v, Cost c) { touch(v), g_[v] = c; }
  void set_rhs(Node v, Cost c) { touch(v), rhs_[v] = c; }
  Key calc_key(Node v) const;
  void push(Node v);
  void update_vertex(Node v);
  void lower_rhs(Node v, Cost via);
  void expand(Node v);
  // False when it stopped at the budget, the search inconsistent.
  bool compute_shortest_path(std::uint64_t budget, std::uint64_t& expansions);
  void start_over();
  void move_start(route::State start);
  void apply_changes();
  SearchResult result() const;

  const RouteModel& model_;
  double repair_budget_fraction_;
  DecisionGraph graph_;
  Motions motions_ = Motions::all();
  dp_detail::Endpoints ends_;
  bool has_goal_ = false;
  bool has_start_ = false;
  std::vector<Cost> g_, rhs_;
  std::vector<std::uint32_t> stamp_;  // g_/rhs_ of v are this search's when stamp_[v] == gen_
  std::uint32_t gen_ = 0;
  std::vector<Entry> open_;           // binary heap, lazy: stale entries skipped
  std::vector<Node> changed_nodes_;   // nodes whose edges changed since the last compute
  Cost km_ = 0;
  std::uint64_t total_expansions_ = 0, repairs_abandoned_ = 0;
  std::uint64_t scratch_expansions_ = 0;  // of the last from-scratch search
  int scratch_distance_cells_ = 0;        // its start's Manhattan distance to the goal
  bool last_started_over_ = false;
  bool fresh_ = true;                     // nothing searched since the last start-over
};

// A* from scratch on the decision-point graph, forward from the start (benchmark
// baseline and test oracle): same graph, costs, start and goal rules as above; its path
// is a cheapest one, ties broken by the queue. Memory 20 bytes per node, reused.
class DecisionGraphAStar {
 public:
  // `graph` must outlive the search and be current (cell_changed announced).
  explicit DecisionGraphAStar(const DecisionGraph& graph) : graph_(graph) {}
  SearchResult search(route::State start, route::State goal, Motions motions = Motions::all());
  std::size_t memory_bytes() const;

 private:
  void begin_search();  // arrays sized for the graph, a new generation

  const DecisionGraph& graph_;
  std::vector<Cost> g_;
  std::vector<dp_detail::Node> parent_;
  std::vector<std::uint32_t> stamp_;  // g_/parent_ valid when == gen_
  std::vector<std::uint32_t> closed_;
  std::uint32_t gen_ = 0;
};

}  // namespace rig::planning
