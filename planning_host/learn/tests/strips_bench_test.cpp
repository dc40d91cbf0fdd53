// A small seeded sample of the STRIPS benchmark (issue 28.2): on each domain's first
// problem and one generated problem, the learner reaches the goal (in the world's own final
// state) wherever the independent checker finds a plan in the true domain, and the learned
// model is safe on every reachable state (learned applicable => truly applicable).
// Exception, stated: in sokoban the learner's experiments can push a box where it can never
// leave; there it must say "unreachable from the present state", never claim the goal.
#include <gtest/gtest.h>

#include "planning_host/learn/bench/generators.hpp"
#include "planning_host/learn/bench/run.hpp"

namespace rig::learn::bench {
namespace {

class StripsBenchSample : public testing::TestWithParam<std::string> {};

TEST_P(StripsBenchSample, GoalReachedAndSafeOnEveryReachableState) {
  const std::string d = GetParam();
  const pddl::Domain truth = load_bench_domain(d);
  for (const pddl::Problem& p : {load_bench_problem(d + "-p1", truth), generate(d, 1, 7)}) {
    const RunOutcome o = run_learner(truth, p, false);
    ASSERT_TRUE(o.check.complete) << p.name;
    ASSERT_TRUE(o.check.goal_reachable) << p.name << ": the generator made an unsolvable problem";
    EXPECT_TRUE(o.consistent) << p.name;
    if (d == "sokoban" && o.status == GoalStatus::DeadEnd) {
      // Sokoban has dead ends (a box pushed to the corridor's end stays there): an
      // experiment can make the goal unreachable, and the learner then says so (README:
      // not complete there). It must never claim the goal.
      EXPECT_FALSE(o.goal_in_world) << p.name;
    } else {
      EXPECT_EQ(o.status, GoalStatus::Reached) << p.name << ": " << to_string(o.status);
      EXPECT_TRUE(o.goal_in_world) << p.name;
    }
    EXPECT_EQ(o.check.unsafe, 0) << p.name << ": " << o.check.first_unsafe;
    EXPECT_GT(o.check.states, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Domains, StripsBenchSample, testing::ValuesIn(bench_domains()),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

// The checker is not the learner's: a model that drops a true literal is caught as unsafe,
// and the true model against itself is exact.
TEST(StripsBenchChecker, CatchesAnUnsafeModelAndPassesTheTruth) {
  const pddl::Domain truth = load_bench_domain("ferry");
  const pddl::Problem p = load_bench_problem("ferry-p1", truth);
  const CheckReport same = check_models(truth, truth, p);
  EXPECT_TRUE(same.goal_reachable);
  EXPECT_EQ(same.unsafe, 0);
  EXPECT_EQ(same.missed, 0);
  EXPECT_GT(same.states, 4);
  pddl::Domain loose = truth;
  loose.actions[1].precondition.pop_back();  // board without (empty-ferry)
  const CheckReport bad = check_models(truth, loose, p);
  EXPECT_GT(bad.unsafe, 0);
  EXPECT_NE(bad.first_unsafe.find("(board"), std::string::npos) << bad.first_unsafe;
  pddl::Domain strict = truth;
  strict.actions[0].precondition.push_back({true, {"empty-ferry", {}}});  // sail only when empty
  const CheckReport stricter = check_models(truth, strict, p);
  EXPECT_EQ(stricter.unsafe, 0);
  EXPECT_GT(stricter.missed, 0);
}

TEST(StripsBenchGenerators, DeterministicInTheSeedAndSolvable) {
  for (const auto& d : bench_domains()) {
    EXPECT_EQ(generate(d, 2, 5), generate(d, 2, 5)) << d;
    const pddl::Domain truth = load_bench_domain(d);
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const pddl::Problem p = generate(d, 2, seed);
      const auto text = pddl::to_pddl(p);  // reads back: the generator's output is valid PDDL
      auto back = pddl::parse_problem(text, p.name, truth);
      ASSERT_TRUE(std::holds_alternative<pddl::Problem>(back)) << d << ": " << std::get<pddl::ParseError>(back).to_string();
      EXPECT_TRUE(check_models(truth, truth, p).goal_reachable) << d << " seed " << seed;
    }
  }
}

}  // namespace
}  // namespace rig::learn::bench
