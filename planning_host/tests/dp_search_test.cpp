// PFS global mode on the decision-point graph: the graph's structure; the incremental
// search against A* from scratch on the cell graph (the independent oracle) and against
// the cell-level D* Lite it replaces (same path, tie-breaking included) at every
// re-plan, with blockages appearing, the start moving (mid-edge too) and goals anywhere.
#include <gtest/gtest.h>

#include "planning_host/dp_search.hpp"
#include "planning_host/tests/test_support.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {
namespace {

using route::Cell;
using route::Dir;
using route::State;

using testing::valid_path;

TEST(DecisionGraph, LegsJoinNeighbouringDecisionPoints) {
  const RouteModel model(testing::load_map("etl1975.map"));
  const DecisionGraph g(model);
  const std::uint32_t a = g.dp_at({3, 9});
  ASSERT_NE(a, DecisionGraph::kNone);
  EXPECT_EQ(g.dp_at({5, 9}), DecisionGraph::kNone) << "mid-edge";
  const DecisionGraph::Leg& east = g.leg(DecisionGraph::node(a, Dir::E));
  ASSERT_NE(east.end_dp, DecisionGraph::kNone);
  EXPECT_EQ(g.cell(east.end_dp), (Cell{9, 9}));
  EXPECT_EQ(east.cells, 6);
  EXPECT_TRUE(g.leg_open(DecisionGraph::node(a, Dir::E)));
  // Every leg ends where RouteMap::next_decision_point says, and back again.
  for (std::uint32_t dp = 0; dp < g.decision_points(); ++dp)
    for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W}) {
      const Cell c = g.cell(dp);
      const auto expected = model.lines().next_decision_point({c.x, c.y, d});
      const DecisionGraph::Leg& l = g.leg(DecisionGraph::node(dp, d));
      ASSERT_EQ(expected.has_value(), l.end_dp != DecisionGraph::kNone) << c.x << "," << c.y;
      if (!expected) continue;
      EXPECT_EQ(g.cell(l.end_dp), expected->end);
      EXPECT_EQ(l.cells, expected->cells);
    }
}

TEST(DecisionGraph, ABlockedCellClosesExactlyTheLegsThroughIt) {
  RouteModel model(testing::load_map("etl1975.map"));
  DecisionGraph g(model);
  model.set_blocked({7, 9}, true);
  int refreshed = 0;
  g.refresh_legs_through({7, 9}, [&](DecisionGraph::Node) { ++refreshed; });
  EXPECT_EQ(refreshed, 2);  // (3,9) E and (9,9) W
  EXPECT_FALSE(g.leg_open(DecisionGraph::node(g.dp_at({3, 9}), Dir::E)));
  EXPECT_FALSE(g.leg_open(DecisionGraph::node(g.dp_at({9, 9}), Dir::W)));
  int closed = 0;
  for (DecisionGraph::Node n = 0; n < g.nodes(); ++n) closed += g.leg(n).end_dp != DecisionGraph::kNone && !g.leg_open(n);
  EXPECT_EQ(closed, 2);
}

State random_state(const RouteModel& m, route::SplitMix64& rng, bool decision_point) {
  for (;;) {
    const Cell c{rng.below(m.width()), rng.below(m.height())};
    if (m.passable(c) && (!decision_point || m.lines().is_decision_point(c)))
      return {c.x, c.y, static_cast<Dir>(rng.below(4))};
  }
}

struct Searches {
  explicit Searches(RouteModel& m) : model(m), inc(m), cell_inc(m), cell_astar(m), dp_astar(inc.graph()) {}
  void reset(State goal) {
    inc.reset(goal);
    cell_inc.reset(goal);
  }
  void block(Cell c, bool blocked) {
    if (!model.set_blocked(c, blocked)) return;
    inc.cell_changed(c);
    cell_inc.cell_changed(c);
  }
  RouteModel& model;
  DecisionGraphSearch inc;
  DStarLite cell_inc;
  AStar cell_astar;
  DecisionGraphAStar dp_astar;
};

// One re-plan: every search agrees; returns the incremental result.
SearchResult check_all(Searches& s, State start, State goal, Motions motions, const std::string& where) {
  const SearchResult inc = s.inc.compute(start);
  const SearchResult cell = s.cell_inc.compute(start);
  const SearchResult oracle = s.cell_astar.search(start, goal, motions);
  const SearchResult dp = s.dp_astar.search(start, goal, motions);
  EXPECT_EQ(inc.found, oracle.found) << where;
  EXPECT_EQ(dp.found, oracle.found) << where;
  if (!inc.found || !oracle.found) return inc;
  EXPECT_EQ(inc.cost, oracle.cost) << where;
  EXPECT_EQ(dp.cost, oracle.cost) << where;
  EXPECT_EQ(inc.path, cell.path) << where << ": tie-breaking differs from the cell-level D* Lite";
  EXPECT_TRUE(valid_path(s.model, inc.path)) << where;
  EXPECT_TRUE(valid_path(s.model, dp.path)) << where;
  EXPECT_EQ(inc.path.front(), start) << where;
  EXPECT_EQ(inc.path.back(), goal) << where;
  EXPECT_EQ(dp.path.back(), goal) << where;
  return inc;
}

// Random generated maps, goals anywhere (decision point or not), blockages found along
// the route (the start then stands mid-edge before them), now and then a cell cleared.
TEST(DecisionGraphSearch, AgreesWithAStarAndCellDStarLiteAtEveryReplan) {
  int replans = 0, abandoned = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    RouteModel model(route::generate_grid_map({12, 2 + static_cast<int>(seed % 4), 0.2, seed}));
    route::SplitMix64 rng(seed * 7919);
    Searches s(model);
    const State goal = random_state(model, rng, seed % 2 == 0);
    State start = random_state(model, rng, false);
    s.reset(goal);
    std::vector<Cell> blocked;
    for (int round = 0; round < 10; ++round) {
      const std::string where = "seed " + std::to_string(seed) + " round " + std::to_string(round);
      const SearchResult r = check_all(s, start, goal, Motions::all(), where);
      ++replans;
      if (!r.found || r.path.size() < 3) break;
      const std::size_t k = 1 + static_cast<std::size_t>(rng.below(static_cast<int>(r.path.size()) - 1));
      const Cell cell = r.path[k].cell();
      if (cell == goal.cell()) break;
      std::size_t at = k - 1;
      while (at > 0 && r.path[at].cell() == cell) --at;
      if (r.path[at].cell() == cell) break;
      start = r.path[at];
      s.block(cell, true);
      blocked.push_back(cell);
      if (round % 3 == 2) s.block(blocked[static_cast<std::size_t>(rng.below(static_cast<int>(blocked.size())))], false);
    }
    abandoned += static_cast<int>(s.inc.repairs_abandoned());
  }
  EXPECT_GT(replans, 600);
  EXPECT_GT(abandoned, 5) << "repairs over budget are covered too";
}

// The operator's rule changes restrict the motions; the searches start over and agree.
TEST(DecisionGraphSearch, FollowsTheMotionsItIsGiven) {
  const Motions no_turn_around =
      Motions::none().with(route::Action::GoAhead).with(route::Action::TurnLeft).with(route::Action::TurnRight);
  const Motions left_only = Motions::none().with(route::Action::GoAhead).with(route::Action::TurnLeft);
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    RouteModel model(route::generate_grid_map({10, 3, 0.15, seed}));
    route::SplitMix64 rng(seed);
    Searches s(model);
    const State goal = random_state(model, rng, true);
    s.reset(goal);
    for (const Motions m : {Motions::all(), no_turn_around, left_only, Motions::all()}) {
      s.inc.set_motions(m);
      s.cell_inc.set_motions(m);
      const State start = random_state(model, rng, false);
      check_all(s, start, goal, m, "seed " + std::to_string(seed));
    }
  }
}

TEST(DecisionGraphSearch, Section31RouteAndCost) {
  RouteModel model(testing::load_map("etl1975.map"));
  DecisionGraphSearch d(model);
  d.reset({15, 9, Dir::E});
  const SearchResult r = d.compute({3, 3, Dir::S});
  ASSERT_TRUE(r.found);
  EXPECT_EQ(cells_of(r.cost), 18);
  EXPECT_EQ(turns_of(r.cost), 1);
  EXPECT_EQ(subgoals_of(r.path), (std::vector<State>{{3, 9, Dir::S}, {15, 9, Dir::E}}));
  // (7,9) found blocked from S(6,9,E): turn round mid-edge, back to (3,9), round by (3,3)?
  model.set_blocked({7, 9}, true);
  d.cell_changed({7, 9});
  DStarLite cell(model);
  cell.reset({15, 9, Dir::E});
  const SearchResult again = d.compute({6, 9, Dir::E});
  EXPECT_EQ(again.path, cell.compute({6, 9, Dir::E}).path);
  EXPECT_EQ(again.path.at(1), (State{6, 9, Dir::W})) << "turns round where it stands";
}

// A repair much larger than its budget is abandoned for a search from scratch; the
// result is the same either way.
TEST(DecisionGraphSearch, ExpensiveRepairStartsOver) {
  RouteModel model(route::generate_grid_map({60, 3, 0.1, 5}));
  const State start{0, 0, Dir::S}, goal{180, 180, Dir::E};
  DecisionGraphSearch inc(model, 0.01);
  AStar oracle(model);
  inc.reset(goal);
  ASSERT_TRUE(inc.compute(start).found);
  EXPECT_TRUE(inc.last_started_over());
  // Cut every line near the goal but one: most of the search tree hangs below the cuts.
  for (int x = 150; x <= 180; x += 3) {
    model.set_blocked({x, 170}, true);
    inc.cell_changed({x, 170});
  }
  const std::uint64_t budget = inc.repair_budget();
  const SearchResult r = inc.compute(start);
  EXPECT_EQ(inc.repairs_abandoned(), 1u);
  EXPECT_TRUE(inc.last_started_over());
  EXPECT_EQ(r.cost, oracle.search(start, goal).cost);
  DecisionGraphSearch fresh(model);
  fresh.reset(goal);
  const SearchResult scratch = fresh.compute(start);
  EXPECT_EQ(r.path, scratch.path);
  EXPECT_LE(r.expansions, budget + scratch.expansions) << "bounded: the budget + a search from scratch";
}

}  // namespace
}  // namespace rig::planning
