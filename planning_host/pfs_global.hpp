// PFS global mode (PAPER.md §1, §2): the coarse route over the known model that yields
// subgoals for the local mode.
//
// The search graph: one vertex per (x, y, dir) on a passable cell. Edges follow the
// route rules the rule book holds (Motions): forward one cell (cost kCellCost) when the cell ahead is passable;
// turn-left / turn-right / turn-around (cost kTurnCost) when the cell in the new heading
// is passable and the robot can stand there: at a decision point of the lines, or at the
// search's start (the present state, mid-edge after a failure). A route's cost is therefore cells * kCellCost + turns, so fewer cells win
// and fewer turns break ties (kCellCost exceeds any possible number of turns).
//
// DStarLite is the incremental search on this cell-level graph (Koenig & Likhachev 2002,
// as LPA* from the goal backwards with the key modifier km so the start may move): after
// cells change (cell_changed), the next compute() repairs the previous search instead of
// starting over. AStar is the from-scratch baseline on the same graph and costs. The
// planner plans on the decision-point graph instead (dp_search.hpp: same routes, costs
// and tie-breaking); both classes here stay as the benchmark's baselines and the tests'
// oracles (AStar for costs, DStarLite for the tie-breaking the planner's traces rely on).
//
// Memory: DStarLite 2 x 8 bytes per vertex (4 per cell) plus its queue; AStar 8 bytes +
// 4 bytes per vertex, reused across searches. Both single-threaded, deterministic.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <queue>
#include <vector>

#include "planning_host/route_model.hpp"

namespace rig::planning {

using Cost = std::int64_t;
constexpr Cost kCellCost = Cost{1} << 32;
constexpr Cost kTurnCost = 1;
constexpr Cost kInfinity = std::numeric_limits<Cost>::max() / 4;

constexpr int cells_of(Cost c) { return static_cast<int>(c / kCellCost); }
constexpr int turns_of(Cost c) { return static_cast<int>(c % kCellCost); }

// The motions the search graph may use: the rule book's actions (PAPER.md §2.3: the
// operator may remove or add rules while planning). Bit i = route::Action i.
class Motions {
 public:
  static constexpr Motions none() { return Motions{}; }
  static constexpr Motions all() {
    return Motions{}.with(route::Action::GoAhead).with(route::Action::TurnLeft).with(route::Action::TurnRight).with(
        route::Action::TurnAround);
  }
  constexpr Motions with(route::Action a) const { return Motions(bits_ | bit(a)); }
  constexpr bool allows(route::Action a) const { return (bits_ & bit(a)) != 0; }
  friend constexpr bool operator==(Motions, Motions) = default;

 private:
  constexpr explicit Motions(unsigned bits = 0) : bits_(bits) {}
  static constexpr unsigned bit(route::Action a) { return 1u << static_cast<unsigned>(a); }
  unsigned bits_ = 0;
};

// The turn that takes heading `from` to heading `to` (from != to), as the action that does it.
constexpr route::Action turn_action(route::Dir from, route::Dir to) {
  if (route::turn_left(from) == to) return route::Action::TurnLeft;
  if (route::turn_right(from) == to) return route::Action::TurnRight;
  return route::Action::TurnAround;
}

// The searches' heuristic: Manhattan cells * kCellCost, a lower bound of any route's cost
// between the two cells (consistent: one cell ahead lowers it by at most kCellCost).
constexpr Cost manhattan_cost(route::Cell a, route::Cell b) {
  return static_cast<Cost>(route::manhattan(a, b)) * kCellCost;
}

struct SearchResult {
  bool found = false;
  Cost cost = kInfinity;
  std::vector<route::State> path;   // start .. goal, one state per edge (cell-level)
  std::uint64_t expansions = 0;     // vertices expanded by this search
};

class DStarLite {
 public:
  // `model` must outlive the search; changes to it are announced with cell_changed().
  explicit DStarLite(const RouteModel& model);

  // Starts over for a new goal (drops every previous result).
  void reset(route::State goal);
  // Restricts the graph to these motions (default: all four). A change starts the
  // search over for the same goal: every vertex's edges may differ.
  void set_motions(Motions motions);
  Motions motions() const { return motions_; }
  // Announces that model.passable(c) may have changed; taken into account by the next
  // compute(). O(1) now; O(20 vertex updates) then.
  void cell_changed(route::Cell c);
  // The cheapest route from start to the goal on the current model, reusing the previous
  // search. Expansions counted are those of this call.
  SearchResult compute(route::State start);
  std::uint64_t total_expansions() const { return total_expansions_; }
  bool has_goal() const { return has_goal_; }
  route::State goal() const { return goal_; }
  // Bytes of the per-vertex arrays (the open queue comes on top).
  std::size_t memory_bytes() const { return (g_.capacity() + rhs_.capacity()) * sizeof(Cost); }

 private:
  struct Key {
    Cost k1, k2;
    friend bool operator<(const Key& a, const Key& b) { return a.k1 != b.k1 ? a.k1 < b.k1 : a.k2 < b.k2; }
    friend bool operator==(const Key&, const Key&) = default;
  };
  struct Entry {
    Key key;
    std::uint32_t v;
    friend bool operator>(const Entry& a, const Entry& b) { return b.key < a.key || (a.key == b.key && a.v > b.v); }
  };
  Key calc_key(std::uint32_t v) const;
  void update_vertex(std::uint32_t v);
  void compute_shortest_path(std::uint32_t start, std::uint64_t& expansions);
  Cost heuristic(std::uint32_t a, std::uint32_t b) const;

  const RouteModel& model_;
  std::vector<Cost> g_, rhs_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open_;
  std::vector<route::Cell> changed_;
  route::State goal_{};
  bool has_goal_ = false;
  std::uint32_t last_start_ = 0;
  std::uint32_t special_ = 0xffffffffu;  // the start vertex, whose turn edges exist anywhere
  bool has_last_start_ = false;
  Cost km_ = 0;
  std::uint64_t total_expansions_ = 0;
  Motions motions_ = Motions::all();
};

class AStar {
 public:
  explicit AStar(const RouteModel& model);
  SearchResult search(route::State start, route::State goal, Motions motions = Motions::all());
  // Bytes of the per-vertex arrays, reused across searches (the open queue comes on top).
  std::size_t memory_bytes() const {
    return g_.capacity() * sizeof(Cost) + (parent_.capacity() + stamp_.capacity() + closed_.capacity()) * sizeof(std::uint32_t);
  }

 private:
  const RouteModel& model_;
  std::vector<Cost> g_;
  std::vector<std::uint32_t> parent_;
  std::vector<std::uint32_t> stamp_;   // generation per vertex: g_/parent_ valid when == gen_
  std::vector<std::uint32_t> closed_;  // generation when expanded
  std::uint32_t gen_ = 0;
};

// The subgoals the global route yields for the local mode: the states at which the
// route turns (before turning), then the goal. A straight stretch between two subgoals
// is what one or more go-aheads cover, so the local mode's Manhattan ranking picks it.
std::vector<route::State> subgoals_of(const std::vector<route::State>& path);

}  // namespace rig::planning
