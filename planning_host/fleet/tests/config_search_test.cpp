// The complete fleet planner (config_search.hpp) and the fleet planner with anytime repair
// (plan_fleet, what fleet-serve uses). The oracle is plan_checker.hpp, written from the
// map and the motion rules alone. Timing is the benchmark's (bench/fleet_bench.cpp), not
// these tests'.
#include <gtest/gtest.h>

#include <cstdio>

#include "planning_host/fleet/config_search.hpp"
#include "planning_host/fleet/fleet_planner.hpp"
#include "planning_host/fleet/tests/plan_checker.hpp"
#include "route/map_generator.hpp"
#include "planning_host/fleet/tests/test_maps.hpp"

namespace rig::planning::fleet {
namespace {

using route::Dir;

using test::etl1975;
using test::map_of;

const std::vector<RobotTask> kCrossing{{"a", {3, 3, Dir::E}, {{15, 15}, {}}},
                                       {"b", {15, 3, Dir::W}, {{3, 15}, {}}},
                                       {"c", {9, 15, Dir::N}, {{9, 3}, {}}}};

// The oracle can fail: the lone plans of robots whose routes cross break it.
TEST(PlanChecker, RejectsTheLonePlansOfCrossingRobots) {
  const RouteModel model(etl1975());
  SpaceTimeSearch search(model);
  const FleetResult alone = plan_each_alone(search, kCrossing);
  ASSERT_TRUE(alone.plan);
  EXPECT_NE(check::violation(model, *alone.plan, kCrossing), "");
  FleetPlan late = *alone.plan;  // a go-ahead said to last one tick less
  for (Step& s : late.robots[0].steps)
    if (s.motion == Motion::GoAhead) {
      s.end -= 1;
      break;
    }
  late.robots.resize(1);
  EXPECT_NE(check::violation(model, late, {kCrossing[0]}).find("wrong duration"), std::string::npos);
}

TEST(ConfigSearch, CrossingRobotsOnTheEtlMap) {
  const RouteModel model(etl1975());
  SpaceTimeSearch search(model);
  const FleetResult first = plan_configurations(search, kCrossing);
  ASSERT_TRUE(first.plan) << first.error;
  EXPECT_EQ(check::violation(model, *first.plan, kCrossing), "");
  const FleetResult fleet = plan_fleet(search, kCrossing);
  ASSERT_TRUE(fleet.plan) << fleet.error;
  EXPECT_EQ(check::violation(model, *fleet.plan, kCrossing), "");
  EXPECT_LE(fleet.plan->sum_of_costs(), first.plan->sum_of_costs());
  EXPECT_LE(fleet.plan->sum_of_costs(), fleet.first_cost);
}

// Prioritised planning fails here whichever robot goes first; the siding is the only way.
// Without it no plan exists, and the configuration search proves it by searching every
// configuration (no horizon needed).
TEST(ConfigSearch, SwapsThroughTheSidingAndProvesNoPlanWithoutIt) {
  const RouteModel model(map_of("#######\n...#...\n...#...\n"));
  SpaceTimeSearch search(model);
  const std::vector<RobotTask> tasks{{"west", {0, 0, Dir::E}, {{6, 0}, {}}}, {"east", {6, 0, Dir::W}, {{0, 0}, {}}}};
  ASSERT_FALSE(plan_prioritised(search, tasks).plan);
  const FleetResult solved = plan_fleet(search, tasks);
  ASSERT_TRUE(solved.plan) << solved.error;
  EXPECT_EQ(check::violation(model, *solved.plan, tasks), "");
  const RouteModel corridor(map_of("#######\n"));
  SpaceTimeSearch none(corridor);
  const FleetResult no = plan_fleet(none, tasks);
  EXPECT_FALSE(no.plan);
  EXPECT_NE(no.error.find("no plan exists"), std::string::npos) << no.error;
}

// Completeness on seeded small instances: wherever CBS (optimal, complete within its limit)
// or prioritised planning finds a plan, the configuration search finds one too, and it
// solves instances prioritised planning cannot (at least one here, or the test shows
// nothing). "No plan" proven by exhaustion: the corridor test above.
TEST(ConfigSearch, SolvesEverySmallInstanceCbsSolvesAndThoseThatDefeatPrioritisedPlanning) {
  int compared = 0, prio_failed = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const RouteModel model(route::generate_grid_map({3, 2, 0.2, seed}));
    SpaceTimeSearch search(model);
    const auto tasks = draw_tasks(model, 4 + static_cast<int>(seed % 4), seed * 31);
    if (task_error(search, tasks) || !plan_each_alone(search, tasks).plan) continue;
    FleetOptions options;
    options.max_cbs_nodes = 3000;
    options.max_configs = 20000;  // an instance nobody solves may take long to exhaust
    const FleetResult cbs = plan_cbs(search, tasks, options);
    const FleetResult prio = plan_prioritised(search, tasks, options);
    const FleetResult ours = plan_configurations(search, tasks, options);
    if (cbs.plan || prio.plan) {
      ASSERT_TRUE(ours.plan) << "seed " << seed << ": " << ours.error;
      ++compared;
    }
    if (ours.plan) {
      EXPECT_EQ(check::violation(model, *ours.plan, tasks), "") << "seed " << seed;
      if (cbs.plan) {
        EXPECT_GE(ours.plan->sum_of_costs(), cbs.plan->sum_of_costs()) << "seed " << seed;
      }
      prio_failed += prio.plan ? 0 : 1;
    }
  }
  std::printf("compared: %d instances; %d solved that prioritised planning failed\n", compared, prio_failed);
  EXPECT_GE(compared, 12);
  EXPECT_GE(prio_failed, 1);
}

// The fleet planner fleet-serve calls, on denser seeded instances: valid plans, every robot
// at or after its lone arrival, repair never worse than the first plan.
TEST(FleetPlannerApi, ValidPlansOnDenseGeneratedInstances) {
  int repaired = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const RouteModel model(route::generate_grid_map({4, 3, 0.1, seed}));
    SpaceTimeSearch search(model);
    const auto tasks = draw_tasks(model, 12, seed);
    ASSERT_EQ(tasks.size(), 12u);
    const FleetResult alone = plan_each_alone(search, tasks);
    if (!alone.plan) continue;
    FleetOptions options;
    options.repair_rounds = 100;
    options.seed = seed;
    const FleetResult r = plan_fleet(search, tasks, options);
    ASSERT_TRUE(r.plan) << "seed " << seed << ": " << r.error;
    EXPECT_EQ(check::violation(model, *r.plan, tasks), "") << "seed " << seed;
    EXPECT_LE(r.plan->sum_of_costs(), r.first_cost);
    for (std::size_t i = 0; i < tasks.size(); ++i) EXPECT_GE(r.plan->robots[i].arrival(), alone.plan->robots[i].arrival());
    repaired += r.repairs_accepted > 0 ? 1 : 0;
  }
  EXPECT_GE(repaired, 1) << "the repair never improved a plan";
}

// Bad tasks are refused by name, as by the other planners.
TEST(ConfigSearch, RefusesBadTasksByName) {
  const RouteModel model(etl1975());
  SpaceTimeSearch search(model);
  const std::vector<RobotTask> same_goal{{"a", {3, 3, Dir::E}, {{15, 15}, {}}}, {"b", {15, 3, Dir::W}, {{15, 15}, {}}}};
  EXPECT_EQ(plan_configurations(search, same_goal).error,
            "robots a and b have the same goal cell (each parks on its own)");
}

}  // namespace
}  // namespace rig::planning::fleet
