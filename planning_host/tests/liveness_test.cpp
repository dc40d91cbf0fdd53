// Liveness as a property (issue 32, point 4): on seeded generated maps, with blockages
// the planner does not know and a mix of execution faults, every run of the planner
// against the simulated executor ends — at the goal, or unreachable with a stated reason
// — within a bound on executed actions derived from the map.
//
// The bound. An episode is the planning between two restarts (step 0). Every action an
// episode executes successfully enters a state Pss pushed in that episode, and Pss pushes
// a state at most once per episode (its visited set); pushed states stand on decision
// points, except at the present state the episode starts from (any cell, 4 headings). So
// an episode executes at most S = 4 (D + 1) actions, its failed one included, D the
// map's decision points. An episode ends with the goal, the verdict, a failure, or — at
// most once, and only if it executed something — backtracking at DEQ_P's oldest end,
// whose next episode is planned through and so ends with the goal, the verdict or a
// failure. drive()'s executor never runs a retracted action, so there is no other
// restart: episodes <= 2 (1 + failures). Failures: each blockage is found once (the
// estimate is exact here: odometry noise stays under half a cell pitch), each injected
// transient fault fails at most one action, and a go-ahead refused for ever fails at most
// K = tries_without_change times per state of the model, which changes at most B times:
//   failures <= B + F + P K (B + 1),   actions <= 2 (1 + failures) S,
// B blockages, F transient faults, P = 1 with a go-ahead refused for ever (else 0).
// Before the fix of issue 32 about a quarter of these runs never ended (P = 1: the
// planner handed out the refused go-ahead again and again).
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/tests/test_support.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {
namespace {

using route::Action;
using route::RouteMap;
using route::State;

std::size_t decision_points(const RouteMap& m) {
  std::size_t n = 0;
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) n += m.is_decision_point({x, y}) ? 1 : 0;
  return n;
}

// The execution side's faults for one run: transient ones at given action numbers, and
// optionally a pose disagreement that never resolves: from the `refuse_from`-th go-ahead
// on, every go-ahead from the state the robot then stands in is refused.
struct FaultMix {
  struct Transient {
    std::size_t at_action = 0;
    SimFault fault;
  };
  std::vector<Transient> transients;
  int refuse_from = -1;  // the go-ahead (0 = the first) that poisons its state; -1: none

  static FaultMix random(route::SplitMix64& rng) {
    FaultMix mix;
    const int n = rng.below(4);
    for (int i = 0; i < n; ++i) {
      const auto kind = static_cast<SimFault::Kind>(1 + rng.below(3));
      mix.transients.push_back({static_cast<std::size_t>(rng.below(30)), SimFault{kind, rng.below(3)}});
    }
    if (rng.below(3) == 0) mix.refuse_from = rng.below(3);
    return mix;
  }
};

// Applies a FaultMix as the executor's fault function; remembers the poisoned state.
class FaultInjector {
 public:
  explicit FaultInjector(FaultMix mix) : mix_(std::move(mix)) {}
  SimFault operator()(const Command& c, State robot) {
    const std::size_t action = actions_++;
    if (c.action == Action::GoAhead) {
      if (mix_.refuse_from >= 0 && go_aheads_++ == mix_.refuse_from) poisoned_ = robot;
      if (poisoned_ && robot == *poisoned_) return SimFault{SimFault::Kind::RefuseGoAhead};
    }
    for (const auto& t : mix_.transients)
      if (t.at_action == action) return t.fault;
    return {};
  }
  const std::optional<State>& poisoned() const { return poisoned_; }

 private:
  FaultMix mix_;
  std::size_t actions_ = 0;
  int go_aheads_ = 0;
  std::optional<State> poisoned_;
};

struct Tally {
  int reached = 0, verdict = 0, gave_up_refused = 0, reached_despite_faults = 0;
};

void check_run(std::uint64_t seed, Tally& tally) {
  const RouteMap m =
      route::generate_grid_map({3 + static_cast<int>(seed % 4), 3 + static_cast<int>(seed % 3), 0.25, seed});
  route::SplitMix64 rng(seed * 6151 + 3);
  const State start = testing::random_state(m, rng, false);
  const State goal = testing::random_state(m, rng, true);
  const std::vector<route::Cell> blockages = testing::random_obstacles(m, rng, start, goal, rng.below(5));
  const FaultMix mix = FaultMix::random(rng);
  const double noise_m = rng.below(2) == 0 ? 0.0 : 0.2;  // [m], under half a pitch

  PlannerConfig cfg;
  cfg.mode = seed % 3 == 0 ? PlanMode::Full : PlanMode::Stream;
  cfg.global_mode = seed % 4 != 0;
  const std::size_t window = seed % 3 == 0 ? 1000 : 1 + seed % 2;
  Planner planner(m, {}, cfg, testing::fixed_clock);
  ASSERT_FALSE(planner.start(start, goal));
  SimExecutor world(m, blockages, start, noise_m, seed);
  FaultInjector faults(mix);
  world.set_faults([&](const Command& c, State robot) { return faults(c, robot); });

  const std::size_t B = blockages.size(), F = mix.transients.size(), P = mix.refuse_from >= 0 ? 1 : 0;
  const std::size_t K = cfg.tries_without_change;
  const std::size_t failures = B + F + P * K * (B + 1);
  const std::size_t bound = 2 * (1 + failures) * 4 * (decision_points(m) + 1);
  // drive()'s own limit only keeps a defect from hanging the test: a round executes an
  // action unless it answers cancellations, and at most one such round precedes each.
  const SimRun run = drive(planner, world, window, {}, 2 * bound + 2);

  const std::string what = "seed " + std::to_string(seed) + " " + route::to_string(start) + " -> " +
                           route::to_string(goal) + ", " + std::to_string(B) + " blockages, " + std::to_string(F) +
                           " faults" + (P ? ", a go-ahead refused for ever" : "") + ": ";
  ASSERT_TRUE(run.error.empty()) << what << run.error;
  EXPECT_LE(run.executed.size(), bound) << what << planner.unreachable_reason();
  ASSERT_NE(run.status, PlannerStatus::Planning) << what;
  if (run.status == PlannerStatus::AtGoal) {
    EXPECT_EQ(world.robot(), goal) << what;
    ++tally.reached;
    if (F + P > 0) ++tally.reached_despite_faults;
    return;
  }
  const std::string& why = planner.unreachable_reason();
  EXPECT_FALSE(why.empty()) << what;
  if (faults.poisoned() && why.find("go-ahead from " + route::to_string(*faults.poisoned()) + " failed") == 0) {
    ++tally.gave_up_refused;
  } else {
    ++tally.verdict;
  }
}

TEST(Liveness, EveryRunEndsWithinTheBoundOfItsMap) {
  Tally t;
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) check_run(seed, t);
  // Every kind of ending is exercised.
  const std::string tally = "reached " + std::to_string(t.reached) + " (" + std::to_string(t.reached_despite_faults) +
                            " despite faults), verdict " + std::to_string(t.verdict) + ", gave up on a refusal " +
                            std::to_string(t.gave_up_refused);
  std::printf("%s\n", tally.c_str());
  EXPECT_GT(t.reached, 300) << tally;
  EXPECT_GT(t.reached_despite_faults, 100) << tally;
  EXPECT_GT(t.verdict, 50) << tally;
  EXPECT_GT(t.gave_up_refused, 50) << tally;
}

}  // namespace
}  // namespace rig::planning
