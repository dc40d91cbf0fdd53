// PFS global mode: D* Lite against A* from scratch on the same graph, with blockages
// discovered one at a time; the history map file; the S(?, y, dir) estimate.
#include <gtest/gtest.h>

#include <limits>

#include "planning_host/tests/test_support.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {
namespace {

using route::Cell;
using route::Dir;
using route::State;

using testing::valid_path;

// The global search follows the rule book: without turn-around no path turns round,
// and D* Lite starts over when the motions change.
TEST(DStarLite, UsesOnlyTheMotionsItIsGiven) {
  RouteModel model(testing::load_map("etl1975.map"));
  const State start{6, 9, Dir::W}, goal{15, 9, Dir::E};
  const Motions no_turn_around = Motions::none()
                                     .with(route::Action::GoAhead)
                                     .with(route::Action::TurnLeft)
                                     .with(route::Action::TurnRight);
  DStarLite dstar(model);
  dstar.reset(goal);
  const SearchResult with_all = dstar.compute(start);
  ASSERT_TRUE(with_all.found);
  EXPECT_EQ(cells_of(with_all.cost), 9);  // turn round where it stands, E to (15,9)
  dstar.set_motions(no_turn_around);
  const SearchResult without = dstar.compute(start);
  ASSERT_TRUE(without.found);
  EXPECT_EQ(cells_of(without.cost), 15);  // W to (3,9), N then E there, E to (15,9)
  EXPECT_TRUE(valid_path(model, without.path));
  for (std::size_t i = 0; i + 1 < without.path.size(); ++i)
    EXPECT_NE(without.path[i + 1].dir, route::turn_around(without.path[i].dir)) << i;
  AStar astar(model);
  EXPECT_EQ(astar.search(start, goal, no_turn_around).cost, without.cost);
  // Without go-ahead nothing moves.
  dstar.set_motions(Motions::none().with(route::Action::TurnLeft));
  EXPECT_FALSE(dstar.compute(start).found);
}

TEST(DStarLite, AgreesWithAStarWhileBlockagesAppearAndTheStartMoves) {
  int repairs = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    RouteModel model(route::generate_grid_map({10, 4, 0.2, seed}));
    route::SplitMix64 rng(seed);
    auto pick = [&](bool dp) {
      for (;;) {
        const Cell c{rng.below(model.width()), rng.below(model.height())};
        if (model.passable(c) && (!dp || model.lines().is_decision_point(c))) return State{c.x, c.y, static_cast<Dir>(rng.below(4))};
      }
    };
    State start = pick(false);
    const State goal = pick(true);
    DStarLite dstar(model);
    AStar astar(model);
    dstar.reset(goal);
    for (int round = 0; round < 8; ++round) {
      const SearchResult inc = dstar.compute(start);
      const SearchResult ref = astar.search(start, goal);
      ASSERT_EQ(inc.found, ref.found) << "seed " << seed << " round " << round;
      if (!inc.found) break;
      EXPECT_EQ(inc.cost, ref.cost) << "seed " << seed << " round " << round;
      EXPECT_TRUE(valid_path(model, inc.path)) << "seed " << seed;
      EXPECT_EQ(inc.path.front(), start);
      EXPECT_EQ(inc.path.back(), goal);
      if (inc.path.size() < 4) break;
      // Walk part of the way, then find the next cell on the route blocked.
      const std::size_t k = 1 + static_cast<std::size_t>(rng.below(static_cast<int>(inc.path.size()) - 2));
      const Cell blocked = inc.path[k].cell();
      if (blocked == goal.cell()) break;
      std::size_t at = k - 1;
      while (at > 0 && inc.path[at].cell() == blocked) --at;
      start = inc.path[at];
      if (start.cell() == blocked) break;
      model.set_blocked(blocked, true);
      dstar.cell_changed(blocked);
      ++repairs;
    }
  }
  EXPECT_GT(repairs, 100);
}

TEST(DStarLite, RepairReusesThePreviousSearch) {
  // After a blockage on the route, the repair expands fewer vertices than the same
  // search started over (expansion counts are deterministic, not timings).
  RouteModel model(route::generate_grid_map({40, 3, 0.1, 11}));
  const State start{0, 0, Dir::S}, goal{120, 120, Dir::E};
  ASSERT_TRUE(model.lines().is_decision_point(start.cell()) && model.lines().is_decision_point(goal.cell()));
  DStarLite inc(model);
  inc.reset(goal);
  const SearchResult first = inc.compute(start);
  ASSERT_TRUE(first.found);
  const std::size_t k = first.path.size() / 3;
  const Cell blocked = first.path[k].cell();
  State at = first.path[k - 1];
  ASSERT_FALSE(at.cell() == blocked);
  model.set_blocked(blocked, true);
  inc.cell_changed(blocked);
  const SearchResult repaired = inc.compute(at);
  DStarLite fresh(model);
  fresh.reset(goal);
  const SearchResult scratch = fresh.compute(at);
  ASSERT_TRUE(repaired.found && scratch.found);
  EXPECT_EQ(repaired.cost, scratch.cost);
  // Here 2854 against 6018; planner_bench measures the ratio over many blockages.
  EXPECT_LT(repaired.expansions * 2, scratch.expansions) << repaired.expansions << " vs " << scratch.expansions;
}

TEST(DStarLite, CostCountsCellsThenTurns) {
  const route::RouteMap map = testing::load_map("etl1975.map");
  RouteModel model(map);
  DStarLite d(model);
  d.reset({15, 9, Dir::E});
  const SearchResult r = d.compute({3, 3, Dir::S});
  ASSERT_TRUE(r.found);
  // (3,3) S to (3,9), turn left, E to (15,9): 18 cells, 1 turn; the route via (9,3)
  // is as short but turns three times.
  EXPECT_EQ(cells_of(r.cost), 18);
  EXPECT_EQ(turns_of(r.cost), 1);
  EXPECT_EQ(subgoals_of(r.path), (std::vector<State>{{3, 9, Dir::S}, {15, 9, Dir::E}}));
}

TEST(HistoryMap, RoundTripsThroughText) {
  HistoryMap h;
  h.record({{7, 9}, {3, 9, Dir::E}, 2, 4, route::FailReason::Obstacle, 1.5, "2026-12-14T00:00:00Z", "exec"});
  h.record({{18, 10}, {18, 9, Dir::S}, 0, 0, route::FailReason::None, 0.0, "2026-12-14T00:00:01Z", "operator"});
  auto parsed = HistoryMap::parse(h.to_text(), "h.txt");
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(parsed)) << std::get<route::MapError>(parsed).to_string();
  EXPECT_EQ(std::get<HistoryMap>(parsed).entries(), h.entries());
  RouteModel m(testing::load_map("etl1975.map"));
  EXPECT_EQ(h.apply_to(m).size(), 2u);
  EXPECT_TRUE(m.blocked({7, 9}));
  EXPECT_FALSE(m.passable({7, 9}));
}

TEST(HistoryMap, BadLinesNameFileLineColumn) {
  auto r = HistoryMap::parse("; c\nblocked 7 9 from=3,9,E\nblocked 7 9 along=4..2\n", "h.txt");
  ASSERT_TRUE(std::holds_alternative<route::MapError>(r));
  EXPECT_EQ(std::get<route::MapError>(r).to_string().rfind("h.txt:3:19:", 0), 0u) << std::get<route::MapError>(r).to_string();
  r = HistoryMap::parse("blocked 7 9 colour=red\n", "h.txt");
  ASSERT_TRUE(std::holds_alternative<route::MapError>(r));
  EXPECT_NE(std::get<route::MapError>(r).message.find("unknown key 'colour'"), std::string::npos);
  r = HistoryMap::parse("wall 1 2\n", "h.txt");
  ASSERT_TRUE(std::holds_alternative<route::MapError>(r));
  EXPECT_EQ(std::get<route::MapError>(r).column, 1);
  EXPECT_TRUE(std::holds_alternative<HistoryMap>(HistoryMap::load("/nonexistent/dir/h.txt")))
      << "a missing file is the empty history of a first run";
}

TEST(Estimate, IntervalContainsTheTruthUnderOdometryNoise) {
  const RouteModel m(testing::load_map("etl1975.map"));
  const OdometryTolerance tol;
  route::SplitMix64 rng(9);
  for (int cells = 0; cells <= 5; ++cells)
    for (int k = 0; k < 50; ++k) {
      // Noise within the tolerance the estimator assumes.
      const double truth_m = cells * route::kCellPitch_m;
      const double bound = tol.fixed_m + tol.fraction * truth_m;
      const double measured = std::max(0.0, truth_m + (2 * rng.uniform01() - 1) * bound * 0.95);
      const route::ExecReport r{false, route::FailReason::Obstacle, {3, 9}, Dir::E, measured};
      const StateEstimate e = estimate_state(m, r, tol);
      EXPECT_LE(e.along_lo, cells) << measured;
      EXPECT_GE(e.along_hi, cells) << measured;
      EXPECT_EQ(e.from, (State{3, 9, Dir::E}));
    }
}

TEST(Estimate, ClampedToTheEdgeAndPrintedAsTheUnknownCoordinate) {
  const RouteModel m(testing::load_map("etl1975.map"));
  // 40 m of odometry cannot take the robot past the next decision point (9,9).
  const StateEstimate e = estimate_state(m, {false, route::FailReason::Timeout, {3, 9}, Dir::E, 40.0}, {});
  EXPECT_EQ(e.along_hi, 6);
  const StateEstimate v = estimate_state(m, {false, route::FailReason::Obstacle, {3, 3}, Dir::S, 1.0}, {});
  EXPECT_EQ(v.to_string().rfind("S(3,?,S) y in [", 0), 0u) << v.to_string();
}

// Issue 16: after passing (3,9) eastwards, turning round at (6,9) and driving back, the
// robot at (5,9) facing W is 1.0 m BEHIND (3,9) along W. The path length since (3,9)
// (1.5 + 0.5 m) put it at the far end, S(0,9,W); the signed displacement does not.
TEST(Estimate, NegativeDisplacementIsBehindTheDecisionPoint) {
  const RouteModel m(testing::load_map("etl1975.map"));
  route::ExecReport r{false, route::FailReason::Obstacle, {3, 9}, Dir::W, -1.0};
  const StateEstimate e = estimate_state(m, r, {});
  EXPECT_TRUE(e.trusted);
  EXPECT_EQ(e.best(), (State{5, 9, Dir::W})) << e.to_string();
  EXPECT_LE(e.along_lo, -2);
  EXPECT_GE(e.along_hi, -2);
  EXPECT_LE(e.along_hi, 0) << "on the side of (3,9) the sign says";
  EXPECT_EQ(e.to_string(), "S(?,9,W) x in [4,6]");
  EXPECT_TRUE(supports_finding(r, e));
  // Far behind: clamped short of the decision point behind it, (9,9), which the robot
  // would have reported passing.
  r.distance_since_dp_m = -40.0;
  EXPECT_EQ(estimate_state(m, r, {}).best(), (State{8, 9, Dir::W}));
}

// Issue 16, campaign seed 102: the control host was killed 2.77 m into the go-ahead from
// (3,9) south to the junction (3,15), 3.0 m away; the robot stood 0.2 m short of it (truth
// y = -7.30 m). Rounded, 2.77 m is 5.54 cells: the junction, where the planner then planned
// a turn-left that lost the line. The robot has not reached (3,15), or it would have said so.
TEST(Estimate, BestGuessStopsShortOfTheJunctionNotYetReported) {
  const RouteModel m(testing::load_map("etl1975.map"));
  route::ExecReport r{false, route::FailReason::Interrupted, {3, 9}, Dir::S, 2.77};
  const StateEstimate e = estimate_state(m, r, {});
  EXPECT_EQ(e.best(), (State{3, 14, Dir::S})) << e.to_string();
  EXPECT_TRUE(m.lines().is_decision_point({3, 15}));
  EXPECT_FALSE(m.lines().is_decision_point(e.best().cell()));
  EXPECT_LE(e.along_lo, 5);
  EXPECT_GE(e.along_hi, 5);
  // An untrusted position too.
  r.position_trusted = false;
  EXPECT_EQ(estimate_state(m, r, {}).best(), (State{3, 14, Dir::S}));
  // Short of the junction by more than half a cell it was always the cell before.
  r.position_trusted = true;
  r.distance_since_dp_m = 2.2;
  EXPECT_EQ(estimate_state(m, r, {}).best(), (State{3, 13, Dir::S}));
}

// An untrusted position: anywhere on the straight line through the decision point, both
// ways, and never the basis of a finding.
TEST(Estimate, UntrustedPositionSpansTheLineAndSupportsNoFinding) {
  const RouteModel m(testing::load_map("etl1975.map"));
  route::ExecReport r{false, route::FailReason::Timeout, {3, 9}, Dir::E, 1.0};
  r.position_trusted = false;
  const StateEstimate e = estimate_state(m, r, {});
  EXPECT_FALSE(e.trusted);
  EXPECT_EQ(e.along_hi, 6);  // (9,9), the next decision point east
  EXPECT_LT(e.along_lo, 0);  // and back west past (3,9)
  EXPECT_EQ(e.best(), (State{5, 9, Dir::E}));
  EXPECT_NE(e.to_string().find("untrusted"), std::string::npos) << e.to_string();
  EXPECT_FALSE(supports_finding(r, e));
  r.position_trusted = true;
  r.distance_since_dp_m = std::numeric_limits<double>::quiet_NaN();
  const StateEstimate n = estimate_state(m, r, {});
  EXPECT_FALSE(n.trusted) << "NaN odometry is no position";
  EXPECT_FALSE(supports_finding(r, n));
  r.distance_since_dp_m = 1.0;
  r.reason = route::FailReason::Interrupted;
  EXPECT_FALSE(supports_finding(r, estimate_state(m, r, {})));
}

}  // namespace
}  // namespace rig::planning
