// The PSS core on a toy domain (not the route domain), to show it stands alone:
// states are integers on a line, the model is a set of forbidden integers, rules move by
// +1 / -1 / x2; the goal is an integer.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <variant>

#include "planning_host/pss/pss.hpp"

namespace rig::pss {
namespace {

struct Line {
  using State = int;
  using Action = char;  // '+', '-', '*'
  using Goal = int;
  using Instruction = std::monostate;
  struct Model {
    std::set<int> forbidden;
    int lo = 0, hi = 20;
  };
  static bool contains(State s, Goal g) { return s == g; }
  static std::optional<State> simulate(const Model& m, State, State p, Action) {
    if (p < m.lo || p > m.hi || m.forbidden.contains(p)) return std::nullopt;
    return p;
  }
  static std::uint64_t key(State s) { return static_cast<std::uint64_t>(s + 1000); }
};

Rule<Line> add_rule(std::string name, int delta, char action) {
  return Rule<Line>{std::move(name), [](const Line::Model&, int) { return true; },
                    [delta](const Line::Model&, int s) { return s + delta; }, action};
}

RuleBook<Line> book() {
  RuleBook<Line> b;
  EXPECT_TRUE(b.add(add_rule("inc", 1, '+')));
  EXPECT_TRUE(b.add(add_rule("dec", -1, '-')));
  return b;
}

Criterion<Line> distance() {
  return {"distance", [](const Line::Model&, int, const Possibility<Line>& p, int sub, int) {
            return Score{{static_cast<double>(std::abs(p.reached - sub)), 0, 0}};
          }};
}

using P = Pss<Line>;

// Runs until the goal, exhaustion or a cancellation wait; returns the last step.
P::Step run(P& pss, const Line::Model& m, int max_steps = 200) {
  P::Step s;
  for (int i = 0; i < max_steps; ++i) {
    s = pss.step(m);
    if (s.kind == P::Kind::AtGoal || s.kind == P::Kind::Exhausted ||
        s.kind == P::Kind::AwaitingCancellation)
      return s;
  }
  ADD_FAILURE() << "no end after " << max_steps << " steps";
  return s;
}

std::vector<int> planned_states(const P& pss) {  // oldest first
  std::vector<int> v;
  for (auto it = pss.deq_p().nodes.rbegin(); it != pss.deq_p().nodes.rend(); ++it) v.push_back(it->state);
  return v;
}

TEST(RuleBook, AddRemoveReplaceByName) {
  RuleBook<Line> b = book();
  EXPECT_FALSE(b.add(add_rule("inc", 5, '+')));  // name taken
  EXPECT_TRUE(b.replace(add_rule("inc", 2, '+')));
  EXPECT_EQ(b.find("inc")->effect({}, 0), 2);
  EXPECT_EQ(b.rules().front().name, "inc");  // book position kept
  EXPECT_TRUE(b.remove("inc"));
  EXPECT_FALSE(b.remove("inc"));
  EXPECT_FALSE(b.replace(add_rule("missing", 1, '+')));
}

TEST(BuildPossibilities, RankedByCriterionTiesInBookOrder) {
  RuleBook<Line> b = book();
  ASSERT_TRUE(b.add(add_rule("double", 5, '*')));  // "double" modelled as +5 for the test
  const Line::Model m;
  const auto crit = distance();
  // From 4 towards 6: inc->5 (1), dec->3 (3), +5->9 (3): dec and double tie, book order.
  auto ps = build_possibilities<Line>(b, m, 4, &crit, 6, 6);
  ASSERT_EQ(ps.size(), 3u);
  EXPECT_EQ(ps[0].rule, "inc");
  EXPECT_EQ(ps[1].rule, "dec");
  EXPECT_EQ(ps[2].rule, "double");
  // SIM rejects forbidden results: no possibility for them.
  Line::Model blocked;
  blocked.forbidden = {5};
  ps = build_possibilities<Line>(b, blocked, 4, &crit, 6, 6);
  ASSERT_EQ(ps.size(), 2u);
  EXPECT_EQ(ps[0].rule, "dec");
}

TEST(Pss, ReachesGoalStraight) {
  P pss(book(), distance());
  const Line::Model m;
  pss.start(2, 5);
  EXPECT_EQ(run(pss, m).kind, P::Kind::AtGoal);
  EXPECT_EQ(planned_states(pss), (std::vector<int>{2, 3, 4, 5}));
}

TEST(Pss, BacktracksOutOfDeadEnd) {
  // From 5 to 8 with 7 forbidden and only +1 / +3 / -1: greedy goes 6 (dead end: 7 is
  // forbidden, 5 visited), backtracks to 5 and takes the next possibility.
  RuleBook<Line> b;
  ASSERT_TRUE(b.add(add_rule("inc", 1, '+')));
  ASSERT_TRUE(b.add(add_rule("jump", 3, '*')));
  Line::Model m;
  m.forbidden = {7};
  m.hi = 8;
  P pss(b, {"distance", [](const Line::Model&, int, const Possibility<Line>& p, int sub, int) {
              // Prefer small steps, then distance: the dead end at 6 is tried first.
              return Score{{p.action == '+' ? 0.0 : 1.0, static_cast<double>(std::abs(p.reached - sub)), 0}};
            }});
  pss.start(5, 8);
  bool backtracked = false;
  for (int i = 0; i < 50; ++i) {
    auto s = pss.step(m);
    if (s.kind == P::Kind::Backtracked) {
      backtracked = true;
      EXPECT_EQ(s.state, 6);
    }
    if (s.kind == P::Kind::AtGoal) break;
  }
  EXPECT_TRUE(backtracked);
  EXPECT_EQ(planned_states(pss), (std::vector<int>{5, 8}));
}

TEST(Pss, ExhaustedWhenGoalUnreachable) {
  Line::Model m;
  m.forbidden = {7};
  P pss(book(), distance());
  pss.start(5, 9);
  EXPECT_EQ(run(pss, m).kind, P::Kind::Exhausted);
  EXPECT_EQ(planned_states(pss), (std::vector<int>{5}));
}

// Experience ranking puts states pushed in earlier episodes last — but never the goal:
// a possibility that reaches the goal ranks first however often it was planned through.
TEST(Pss, ExperienceRankingNeverPutsTheGoalLast) {
  P pss(book(), distance());
  pss.set_experience_ranking(true);
  const Line::Model m;
  pss.start(5, 6);
  ASSERT_EQ(run(pss, m).kind, P::Kind::AtGoal);  // 6 is now experienced, 4 is not
  pss.start(5, 6);                                // a second episode for the same goal
  const P::Step s = pss.step(m);
  ASSERT_EQ(s.kind, P::Kind::Expanded);
  ASSERT_EQ(s.possibilities.size(), 2u);
  EXPECT_EQ(s.possibilities[0].reached, 6);
  // Away from the goal the fresher state still ranks before the experienced one.
  pss.start(5, 7);  // a new goal: experience starts over
  ASSERT_EQ(run(pss, m).kind, P::Kind::AtGoal);  // 5, 6, 7 pushed
  pss.start(5, 7);
  const P::Step fresh_first = pss.step(m);
  ASSERT_EQ(fresh_first.possibilities.size(), 2u);
  EXPECT_EQ(fresh_first.possibilities[0].reached, 4) << "4 was never pushed; 6 was";
}

TEST(Pss, TransferConfirmAndBacktrackRetraction) {
  // Plan 5 -> 6 (dead end, 7 forbidden), hand 5->6 to the executor, then backtracking
  // must ask for that entry back before it unwinds, and hand nothing out meanwhile.
  RuleBook<Line> b;
  ASSERT_TRUE(b.add(add_rule("inc", 1, '+')));
  ASSERT_TRUE(b.add(add_rule("dec", -1, '-')));
  Line::Model m;
  m.forbidden = {7, 3};
  P pss(b, distance());
  pss.start(5, 8);
  ASSERT_EQ(pss.step(m).kind, P::Kind::Expanded);
  ASSERT_EQ(pss.step(m).kind, P::Kind::Pushed);  // 5 -> 6
  auto handed = pss.transfer(4);
  ASSERT_EQ(handed.size(), 1u);
  EXPECT_EQ(handed[0].state, 5);
  EXPECT_EQ(handed[0].action, '+');
  auto s = run(pss, m);
  ASSERT_EQ(s.kind, P::Kind::AwaitingCancellation);
  EXPECT_EQ(s.cancel_id, handed[0].id);
  EXPECT_EQ(pss.pending_cancellations(), (std::vector<std::uint32_t>{handed[0].id}));
  EXPECT_TRUE(pss.transfer(4).empty());
  ASSERT_TRUE(pss.confirm_cancelled(handed[0].id));
  EXPECT_TRUE(pss.deq_e().empty());
  EXPECT_EQ(pss.step(m).kind, P::Kind::Backtracked);
  // 5 -> 4 is next; once confirmed executed, 5 leaves DEQ_P for good.
  s = pss.step(m);
  ASSERT_EQ(s.kind, P::Kind::Pushed);
  EXPECT_EQ(s.taken->reached, 4);
  handed = pss.transfer(1);
  ASSERT_EQ(handed.size(), 1u);
  EXPECT_EQ(pss.confirm_executed(handed[0].id + 7), P::Confirm::UnknownId);
  EXPECT_EQ(pss.confirm_executed(handed[0].id), P::Confirm::Ok);
  EXPECT_EQ(planned_states(pss), (std::vector<int>{4}));
  // 4 has only 3 (forbidden) and 5 (visited): exhausted at the oldest end.
  EXPECT_EQ(run(pss, m).kind, P::Kind::Exhausted);
}

TEST(Pss, OperatorEntryTakenInAtNextSafePoint) {
  P pss(book(), distance());
  const Line::Model m;
  pss.start(5, 8);
  ASSERT_EQ(pss.step(m).kind, P::Kind::Expanded);
  // The operator removes "inc" and makes "dec" the only way: taken in at the next step,
  // lists built before keep their ranking, lists built after use the new rules.
  pss.interrupt({OperatorEntry<Line>::RemoveRule{"inc"}});
  EXPECT_TRUE(pss.interrupt_pending());
  auto s = pss.step(m);
  EXPECT_EQ(s.kind, P::Kind::TookInOperator);
  EXPECT_EQ(s.operator_entries, 1u);
  EXPECT_FALSE(pss.interrupt_pending());
  EXPECT_EQ(pss.rules().find("inc"), nullptr);
  s = pss.step(m);
  ASSERT_EQ(s.kind, P::Kind::Pushed);
  EXPECT_EQ(s.taken->rule, "inc");  // from the list built before the interrupt
  s = pss.step(m);
  ASSERT_EQ(s.kind, P::Kind::Expanded);
  ASSERT_EQ(s.possibilities.size(), 0u);  // only dec -> 5, already visited
}

}  // namespace
}  // namespace rig::pss
