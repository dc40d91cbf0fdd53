// The local mode alone (no global mode) on seeded generated maps with obstacles the
// planner does not know: every run ends — at the goal exactly when the goal is reachable
// in the world, "unreachable" otherwise — in every mode, within a bounded number of
// rounds. The oracle is a breadth-first search over the world, written independently of
// the planner.
#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "planning_host/tests/test_support.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {
namespace {

using route::Cell;
using route::Dir;
using route::RouteMap;
using route::State;

struct World {
  const RouteMap& map;
  std::vector<Cell> obstacles;
  bool obstacle(Cell c) const {
    for (Cell o : obstacles)
      if (o == c) return true;
    return false;
  }
  bool free(Cell c) const { return map.is_route(c) && !obstacle(c); }
};

// Breadth-first search over (x, y, heading) as the robot really moves: a go-ahead
// follows the line to the next decision point; a turn faces any free neighbouring route
// cell, anywhere (the local mode's turn rules ask for nothing more). With
// `stop_at_obstacles` a go-ahead towards an obstacle also leads to the cell in front of
// it (where the robot stops when it runs into it unawares); without, only whole legs
// count (what a planner that knows the obstacle plans). True when the goal state can be
// reached from the start.
bool reachable_in_world(const World& w, State start, State goal, bool stop_at_obstacles) {
  const int width = w.map.width();
  auto id = [&](State s) { return static_cast<std::size_t>((s.y * width + s.x) * 4 + static_cast<int>(s.dir)); };
  std::vector<bool> seen(static_cast<std::size_t>(width) * w.map.height() * 4, false);
  std::deque<State> queue{start};
  seen[id(start)] = true;
  auto visit = [&](State t) {
    if (!seen[id(t)]) {
      seen[id(t)] = true;
      queue.push_back(t);
    }
  };
  while (!queue.empty()) {
    const State s = queue.front();
    queue.pop_front();
    if (s == goal) return true;
    Cell c = s.cell();
    bool at_decision_point = false;
    while (!at_decision_point && w.free(route::step(c, s.dir))) {
      c = route::step(c, s.dir);
      at_decision_point = w.map.is_decision_point(c);
    }
    if (at_decision_point || stop_at_obstacles) visit({c.x, c.y, s.dir});
    for (Dir d : {route::turn_left(s.dir), route::turn_right(s.dir), route::turn_around(s.dir)})
      if (w.free(route::step(s.cell(), d))) visit({s.x, s.y, d});
  }
  return false;
}

struct Tally {
  int reached = 0, unreachable = 0, ambiguous = 0;
};

void check_map(std::uint64_t seed, PlanMode mode, std::size_t window, Tally& tally) {
  const RouteMap m = route::generate_grid_map({3 + static_cast<int>(seed % 3), 3 + static_cast<int>(seed % 2), 0.3, seed});
  route::SplitMix64 rng(seed * 104729 + 7);
  const State start = testing::random_state(m, rng, false);
  const State goal = testing::random_state(m, rng, true);
  const World world_truth{m, testing::random_obstacles(m, rng, start, goal, static_cast<int>(seed % 4))};
  const bool expected = reachable_in_world(world_truth, start, goal, false);
  // Reachable only by running into an obstacle unawares: whether the planner gets there
  // depends on what it learns first, so there is no verdict to check.
  if (reachable_in_world(world_truth, start, goal, true) != expected) {
    ++tally.ambiguous;
    return;
  }

  PlannerConfig cfg;
  cfg.mode = mode;
  cfg.global_mode = false;
  Planner planner(m, {}, cfg, testing::fixed_clock);
  ASSERT_FALSE(planner.start(start, goal));
  SimExecutor world(m, world_truth.obstacles, start);
  const std::size_t route_cells = [&] {
    std::size_t n = 0;
    for (int y = 0; y < m.height(); ++y)
      for (int x = 0; x < m.width(); ++x) n += m.is_route({x, y}) ? 1 : 0;
    return n;
  }();
  // Generous, but finite: a defect that re-plans for ever hits it at once.
  const std::size_t max_rounds = 64 * route_cells;
  const SimRun run = drive(planner, world, window, {}, max_rounds);
  const std::string what = "seed " + std::to_string(seed) + " " + route::to_string(start) + " -> " +
                           route::to_string(goal) + ": " + planner.unreachable_reason();
  ASSERT_TRUE(run.error.empty()) << what << ": " << run.error;
  if (expected) {
    EXPECT_EQ(run.status, PlannerStatus::AtGoal) << what;
    EXPECT_EQ(world.robot(), goal) << what;
    ++tally.reached;
  } else {
    EXPECT_EQ(run.status, PlannerStatus::Unreachable) << what;
    ++tally.unreachable;
  }
}

TEST(LocalMode, EveryRunEndsWithTheVerdictOfTheWorldFull) {
  Tally t;
  for (std::uint64_t seed = 1; seed <= 150; ++seed) check_map(seed, PlanMode::Full, 1000, t);
  EXPECT_GT(t.reached, 50);
  EXPECT_GT(t.unreachable, 10);
  EXPECT_LT(t.ambiguous, 15);
}

TEST(LocalMode, EveryRunEndsWithTheVerdictOfTheWorldStream) {
  for (std::size_t window : {1u, 2u}) {
    Tally t;
    for (std::uint64_t seed = 1; seed <= 150; ++seed) check_map(seed, PlanMode::Stream, window, t);
    EXPECT_GT(t.reached, 50) << "window " << window;
    EXPECT_GT(t.unreachable, 10) << "window " << window;
    EXPECT_LT(t.ambiguous, 15) << "window " << window;
  }
}

}  // namespace
}  // namespace rig::planning
