// With no blockage the route the planner executes is a shortest one: on hundreds of
// seeded generated maps every executed route is valid on the map and as long as the
// breadth-first reference below, written independently of the planner's search.
#include <gtest/gtest.h>

#include <array>
#include <deque>
#include <limits>

#include "planning_host/tests/test_support.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {
namespace {

using route::Action;
using route::Cell;
using route::Dir;
using route::RouteMap;
using route::State;

// 0-1 breadth-first search over (x, y, heading): moving one cell ahead costs 1, turning
// costs 0 and is possible towards any neighbouring route cell (left, right or behind)
// where the robot can stand still: on a decision point, or where it starts.
// Without `turn_around` the robot cannot turn round (the operator removed the rule).
// Returns the least number of cells from start to goal, or -1.
int reference_cells(const RouteMap& m, State start, State goal, bool turn_around = true) {
  const int w = m.width(), h = m.height();
  auto id = [&](State s) { return (s.y * w + s.x) * 4 + static_cast<int>(s.dir); };
  std::vector<int> dist(static_cast<std::size_t>(w) * h * 4, std::numeric_limits<int>::max());
  std::deque<State> q;
  dist[id(start)] = 0;
  q.push_back(start);
  while (!q.empty()) {
    const State s = q.front();
    q.pop_front();
    const int d = dist[id(s)];
    const Cell ahead{s.x + route::dx(s.dir), s.y + route::dy(s.dir)};
    if (m.is_route(ahead)) {
      const State t{ahead.x, ahead.y, s.dir};
      if (d + 1 < dist[id(t)]) {
        dist[id(t)] = d + 1;
        q.push_back(t);
      }
    }
    if (!m.is_decision_point(s.cell()) && !(s.cell() == start.cell())) continue;
    for (int k = 1; k < 4; ++k) {
      if (k == 2 && !turn_around) continue;
      const Dir nd = static_cast<Dir>((static_cast<int>(s.dir) + k) % 4);
      if (!m.is_route({s.x + route::dx(nd), s.y + route::dy(nd)})) continue;
      const State t{s.x, s.y, nd};
      if (d < dist[id(t)]) {
        dist[id(t)] = d;
        q.push_front(t);
      }
    }
  }
  const int d = dist[id(goal)];
  return d == std::numeric_limits<int>::max() ? -1 : d;
}

// Replays commands on the map the way the paper's robot moves: go-ahead follows the line
// to the next decision point, turns rotate in place towards a route. Returns the cells
// travelled, or -1 at the first command that is not valid from where the robot stands.
int replay(const RouteMap& m, State start, const std::vector<Command>& cmds, State& end) {
  State s = start;
  int cells = 0;
  for (const Command& c : cmds) {
    if (!(c.state == s)) return -1;
    if (c.action == Action::GoAhead) {
      auto leg = m.next_decision_point(s);
      if (!leg) return -1;
      cells += leg->cells;
      s = {leg->end.x, leg->end.y, s.dir};
    } else {
      const Dir nd = c.action == Action::TurnLeft    ? route::turn_left(s.dir)
                     : c.action == Action::TurnRight ? route::turn_right(s.dir)
                                                     : route::turn_around(s.dir);
      if (!m.has_route_towards(s.cell(), nd)) return -1;
      s.dir = nd;
    }
    if (!(c.target == s)) return -1;
  }
  end = s;
  return cells;
}

// No blockage: nothing fails, nothing is backtracked, nothing is re-planned.
bool plain_run(const Planner& p) {
  for (const auto& e : p.trace())
    if (e.type == TraceType::Backtrack || e.type == TraceType::Replan || (e.type == TraceType::Exec && !e.ok))
      return false;
  return true;
}

State random_state_on(const RouteMap& m, route::SplitMix64& rng, bool decision_point) {
  for (;;) {
    const Cell c{rng.below(m.width()), rng.below(m.height())};
    if (!m.is_route(c) || (decision_point && !m.is_decision_point(c))) continue;
    return {c.x, c.y, static_cast<Dir>(rng.below(4))};
  }
}

// Returns whether the goal was reachable.
bool check_map(std::uint64_t seed, PlanMode mode, bool turn_around = true) {
  const RouteMap m = route::generate_grid_map({5 + static_cast<int>(seed % 4), 3 + static_cast<int>(seed % 3), 0.3, seed});
  route::SplitMix64 rng(seed * 7919 + 1);
  const State start = random_state_on(m, rng, false);
  const State goal = random_state_on(m, rng, true);
  const int expected = reference_cells(m, start, goal, turn_around);

  PlannerConfig cfg;
  cfg.mode = mode;
  Planner planner(m, {}, cfg, testing::fixed_clock);
  const bool faces_a_line = m.is_route(route::step(goal.cell(), goal.dir)) ||
                            m.is_route(route::step(goal.cell(), route::turn_around(goal.dir)));
  if (!faces_a_line) {
    // start() refuses a goal heading no line runs along; the reference agrees that no
    // route leads there.
    const auto err = planner.start(start, goal);
    EXPECT_TRUE(err && err->find("faces off the route") != std::string::npos) << "seed " << seed;
    EXPECT_EQ(expected, -1) << "seed " << seed;
    return false;
  }
  EXPECT_FALSE(planner.start(start, goal));
  // The operator's rule change is taken in at the first safe point, before any list is built.
  if (!turn_around) planner.interrupt({RouteOperatorEntry::RemoveRule{"turn-around"}});
  SimExecutor world(m, {}, start);
  const SimRun run = drive(planner, world, mode == PlanMode::Full ? 1000 : 2);
  EXPECT_TRUE(run.error.empty()) << run.error;
  if (expected < 0) {
    EXPECT_EQ(run.status, PlannerStatus::Unreachable) << "seed " << seed;
    if (turn_around) {
      EXPECT_TRUE(run.executed.empty());  // else the rule change comes after step 0
    }
    return false;
  }
  EXPECT_EQ(run.status, PlannerStatus::AtGoal) << "seed " << seed << " " << route::to_string(start) << " -> "
                                               << route::to_string(goal) << ": " << planner.unreachable_reason();
  if (run.status != PlannerStatus::AtGoal) return true;
  State end{};
  const int cells = replay(m, start, run.executed, end);
  EXPECT_EQ(cells, expected) << "seed " << seed << " " << route::to_string(start) << " -> " << route::to_string(goal);
  EXPECT_EQ(end, goal) << "seed " << seed;
  EXPECT_EQ(world.cells_travelled(), expected) << "seed " << seed;
  EXPECT_TRUE(plain_run(planner)) << "seed " << seed;
  return true;
}

TEST(ShortestRoute, FullModeMatchesBreadthFirstOnGeneratedMaps) {
  int reachable = 0, unreachable = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) (check_map(seed, PlanMode::Full) ? reachable : unreachable)++;
  // Missing segments cut some goals off: both outcomes are exercised.
  EXPECT_GT(reachable, 200);
  EXPECT_GT(unreachable, 0);
}

TEST(ShortestRoute, StreamModeMatchesBreadthFirstOnGeneratedMaps) {
  int reachable = 0;
  for (std::uint64_t seed = 1001; seed <= 1200; ++seed) reachable += check_map(seed, PlanMode::Stream) ? 1 : 0;
  EXPECT_GT(reachable, 130);
}

// Issue 9: the global search ignored the rule book, so after the operator removed
// turn-around the local mode was still given subgoals of a route that turns round.
TEST(ShortestRoute, WithoutTurnAroundMatchesBreadthFirstOnGeneratedMaps) {
  int reachable = 0;
  for (std::uint64_t seed = 2001; seed <= 2200; ++seed) reachable += check_map(seed, PlanMode::Full, false) ? 1 : 0;
  EXPECT_GT(reachable, 100);
}

TEST(ShortestRoute, ReferenceAgreesWithHandCountOnEtl1975) {
  const RouteMap m = testing::load_map("etl1975.map");
  // (3,3) S to (3,9), E to (15,9): 6 + 12 cells.
  EXPECT_EQ(reference_cells(m, {3, 3, Dir::S}, {15, 9, Dir::E}), 18);
  // Facing N at (3,3) there is no route ahead, but turning round costs no cells.
  EXPECT_EQ(reference_cells(m, {3, 3, Dir::N}, {3, 9, Dir::S}), 6);
  // From (6,9) facing W without turning round (mid-edge the robot can face only W or
  // E): W to the crossing (3,9), two quarter turns there (N, then E), E to (15,9):
  // 3 + 12 cells; turning round where it stands costs no cells: 9.
  EXPECT_EQ(reference_cells(m, {6, 9, Dir::W}, {15, 9, Dir::E}, false), 15);
  EXPECT_EQ(reference_cells(m, {6, 9, Dir::W}, {15, 9, Dir::E}), 9);
}

}  // namespace
}  // namespace rig::planning
