// Tests of the blocks world, the world file, the learner and its CLI (issue 6 §4).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "planning_host/learn/bench_worlds.hpp"
#include "planning_host/learn/learn_cli.hpp"
#include "planning_host/learn/learner.hpp"
#include "planning_host/learn/tests/cli_capture.hpp"

namespace rig::learn {
namespace {

WorldSpec world_from(const std::string& text) {
  auto r = parse_world(text, "test.world");
  if (auto* e = std::get_if<ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<WorldSpec>(r);
}

WorldSpec world_file(const std::string& name) {
  auto r = load_world(std::string(RIG_LEARN_WORLDS_DIR) + "/" + name);
  if (auto* e = std::get_if<ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<WorldSpec>(r);
}

std::vector<Action> goal_from(const std::string& text) {
  return std::get<std::vector<Action>>(parse_goal(text));
}

struct LearnRun {
  LearnResult result;
  std::vector<TraceEvent> events;
  State final_state;
  int primitives_seen_by_world = 0;
};

LearnRun learn_in(const WorldSpec& spec, const std::string& goal, LearnOptions opt = {}) {
  BlocksWorld world(spec);
  SimulatedExecutor ex(world);
  RecordingTrace trace;
  Learner learner(ex, &trace, opt);
  LearnRun run;
  run.result = learner.learn(goal_from(goal));
  run.events = trace.events();
  run.final_state = world.state();
  run.primitives_seen_by_world = ex.primitives_tried();
  return run;
}

std::vector<const TraceEvent*> of_type(const LearnRun& r, const std::string& type) {
  std::vector<const TraceEvent*> out;
  for (const auto& e : r.events)
    if (e.type == type) out.push_back(&e);
  return out;
}

// Events of the learning episode that starts at the n-th "failure" event (0-based), up
// to the next failure at the same depth.
std::vector<const TraceEvent*> episode(const LearnRun& r, int n) {
  std::vector<const TraceEvent*> out;
  int seen = -1;
  int depth = 0;
  for (const auto& e : r.events) {
    if (e.type == "failure" && (seen < n || e.depth <= depth)) {
      ++seen;
      if (seen == n) depth = e.depth;
      else if (seen > n) break;
    }
    if (seen == n) out.push_back(&e);
  }
  return out;
}

// Agreement of learned rules with the world's true preconditions on every state of a
// seeded random walk: the oracle is the world itself (precision and recall both 1).
void expect_rules_match_world(const WorldSpec& spec, const RuleSet& rules, int steps) {
  BlocksWorld walker(spec);
  std::mt19937 rng(7);
  std::vector<std::string> objects = spec.blocks;
  objects.insert(objects.end(), spec.places.begin(), spec.places.end());
  int checked = 0;
  for (int i = 0; i < steps; ++i) {
    const State s = walker.state();
    for (const auto& obj : objects) {
      for (const PrimKind k : {PrimKind::Liftup, PrimKind::Release}) {
        // The learner models one block in the arm: liftup is judged with an empty arm,
        // release with a full one (outside that the question does not arise).
        if ((k == PrimKind::Liftup) == s.held().has_value()) continue;
        if (s.held() == obj) continue;
        const Primitive p{k, obj, {}};
        // Places are only ever targets of release(~P) in these goals, so no rule about
        // them is learned; the comparison covers blocks (see README, weaknesses).
        const bool is_place = std::find(spec.places.begin(), spec.places.end(), obj) != spec.places.end();
        if (is_place) continue;
        WorldSpec at_s = spec;
        at_s.initial = s;
        BlocksWorld copy(at_s);
        const bool truth = copy.execute(p);
        EXPECT_EQ(rules.applicable(p, s), truth) << p.to_string() << " in " << s.to_string();
        ++checked;
      }
    }
    // Random successful move.
    std::vector<Primitive> moves;
    for (const auto& obj : objects) {
      moves.push_back(Primitive::liftup(obj));
      moves.push_back(Primitive::release(obj));
    }
    std::shuffle(moves.begin(), moves.end(), rng);
    for (const auto& m : moves)
      if (walker.execute(m)) break;
  }
  EXPECT_GT(checked, steps);  // the walk really compared something
}

// ---------------------------------------------------------------------------------

TEST(LearnBlocksWorld, Fig4DefaultParsesToThePapersFacts) {
  const WorldSpec spec = world_from(kFig4WorldText);
  EXPECT_EQ(spec.initial.to_string(), "(AT B 1) (ON A B) (AT D 2) (ON C D)");
  EXPECT_EQ(spec.places, (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_EQ(spec.blocks, (std::vector<std::string>{"B", "A", "D", "C"}));
  EXPECT_EQ(world_file("fig4.world").initial, spec.initial);
}

TEST(LearnBlocksWorld, TruePreconditionsAndFailureLeavesStateUnchanged) {
  BlocksWorld w(world_from(kFig4WorldText));
  const State before = w.state();
  EXPECT_FALSE(w.execute(Primitive::liftup("B")));  // A is on B
  EXPECT_EQ(w.state(), before);
  EXPECT_FALSE(w.execute(Primitive::release("3")));  // nothing held
  EXPECT_TRUE(w.execute(Primitive::liftup("A")));
  EXPECT_FALSE(w.execute(Primitive::liftup("C")));  // arm full
  EXPECT_FALSE(w.execute(Primitive::release("D")));  // C is on D
  EXPECT_TRUE(w.execute(Primitive::release_except({"B"})));  // first free place: 3
  EXPECT_TRUE(w.state().has({Rel::At, "A", "3"}));
  EXPECT_TRUE(w.execute(Primitive::liftup("B")));
  EXPECT_TRUE(w.execute(Primitive::release_except({"1", "A"})));  // no place free: onto C
  EXPECT_TRUE(w.state().has({Rel::On, "B", "C"}));
}

TEST(LearnBlocksWorld, ReleaseGroundedRefusesAThirdStoryOnly) {
  BlocksWorld w(world_file("grounded.world"));
  ASSERT_TRUE(w.execute(Primitive::liftup("A")));
  EXPECT_FALSE(w.execute(Primitive::release("E")));  // E is on C on D: not on a place
  EXPECT_TRUE(w.execute(Primitive::release("4")));
  ASSERT_TRUE(w.execute(Primitive::liftup("A")));
  ASSERT_TRUE(w.execute(Primitive::release_except({"B", "E"})));
}

TEST(LearnWorldFile, ErrorsNameLineColumnAndToken) {
  struct Case {
    const char* text;
    int line, column;
    const char* token;
    const char* message_part;
  };
  const Case cases[] = {
      {"places 1 2\n(AT B 1) (UNDER A B)\n", 2, 11, "UNDER", "unknown relation"},
      {"places 1 2\n(AT B 7)\n", 2, 1, "(AT B 7)", "place '7' is not declared"},
      {"places 1 2\n(AT B 1)\n(AT B 2)\n", 3, 1, "(AT B 2)", "already placed"},
      {"(AT B 1)\n", 0, 0, "", "no 'places' line"},
      {"places 1\n(AT B 1) (ON A B) (ON C B)\n", 2, 19, "(ON C B)", "already carries"},
      {"places 1\n(ON A B) (ON B A)\n", 2, 1, "(ON A B)", "cycle"},
      {"places 1\n(HOLDING B) (ON A B)\n", 2, 13, "(ON A B)", "is held"},
      {"places 1\n(ON A 1)\n", 2, 1, "(ON A 1)", "is a place"},
      {"places 1\n(AT A 1\n", 2, 1, "(", "not closed"},
      {"places 1\nrequire liftup upside-down\n", 2, 16, "liftup upside-down", "unknown requirement"},
      {"places 1\nblocks A\n", 2, 1, "blocks", "expected 'places'"},
      {"places 1\n(AT A 1 2)\n", 2, 2, "(AT A 1 2)", "takes 2"},
  };
  for (const auto& c : cases) {
    auto r = parse_world(c.text, "w.world");
    ASSERT_TRUE(std::holds_alternative<ParseError>(r)) << c.text;
    const auto& e = std::get<ParseError>(r);
    EXPECT_EQ(e.line, c.line) << c.text << " -> " << e.to_string();
    EXPECT_EQ(e.column, c.column) << c.text << " -> " << e.to_string();
    EXPECT_EQ(e.token, c.token) << c.text << " -> " << e.to_string();
    EXPECT_NE(e.message.find(c.message_part), std::string::npos) << e.to_string();
    EXPECT_EQ(e.to_string().rfind("w.world:", 0), 0u);
  }
  auto missing = load_world("/nonexistent/x.world");
  ASSERT_TRUE(std::holds_alternative<ParseError>(missing));
  EXPECT_NE(std::get<ParseError>(missing).to_string().find("cannot read"), std::string::npos);
}

TEST(LearnGoal, ParsesCompoundsAndNamesBadTokens) {
  auto ok = parse_goal("puton(B D); liftup(A) release(3)");
  ASSERT_TRUE(std::holds_alternative<std::vector<Action>>(ok));
  const auto& g = std::get<std::vector<Action>>(ok);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].to_string(), "puton(B D)");
  EXPECT_EQ(g[0].expansion(), (std::vector<Primitive>{Primitive::liftup("B"), Primitive::release("D")}));
  struct Case {
    const char* text;
    int column;
    const char* token;
  };
  for (const Case c : {Case{"puton(B)", 1, "puton(B)"}, Case{"fly(A)", 1, "fly"},
                       Case{"puton(B D", 10, ""}, Case{"liftup A", 7, " "}, Case{"puton(B $)", 9, "$"},
                       Case{"puton(B B)", 1, "puton(B B)"}}) {
    auto r = parse_goal(c.text);
    ASSERT_TRUE(std::holds_alternative<ParseError>(r)) << c.text;
    EXPECT_EQ(std::get<ParseError>(r).column, c.column) << c.text << ": " << std::get<ParseError>(r).to_string();
    EXPECT_EQ(std::get<ParseError>(r).token, c.token) << c.text;
  }
}

// The paper's trace, §3.2, step by step.
TEST(LearnLearner, ReproducesThePapersTraceOnFig4) {
  const LearnRun r = learn_in(world_from(kFig4WorldText), "puton(B D)");
  ASSERT_TRUE(r.result.goal_achieved);
  ASSERT_TRUE(r.result.all_failures_explained);

  // liftup(B) fails; hypotheses (i) ~(AT B 1), (ii) ~(ON A B), (iii) both.
  const auto first = episode(r, 0);
  ASSERT_FALSE(first.empty());
  EXPECT_EQ(first[0]->str("primitive"), "liftup(B)");
  EXPECT_EQ(first[0]->list("related"), (std::vector<std::string>{"(AT B 1)", "(ON A B)"}));
  std::vector<const TraceEvent*> hyps;
  for (const auto* e : first)
    if (e->type == "hypothesis") hyps.push_back(e);
  ASSERT_EQ(hyps.size(), 3u);
  EXPECT_EQ(hyps[0]->list("literals"), (std::vector<std::string>{"~(AT B 1)"}));
  EXPECT_EQ(hyps[1]->list("literals"), (std::vector<std::string>{"~(ON A B)"}));
  EXPECT_EQ(hyps[2]->list("literals"), (std::vector<std::string>{"~(AT B 1)", "~(ON A B)"}));
  // (i) and (iii) need liftup(B) itself: contradictions; (ii) is verified by
  // liftup(A), release(~B), then liftup(B) succeeding.
  EXPECT_EQ(hyps[0]->str("verdict"), "contradiction");
  EXPECT_EQ(hyps[2]->str("verdict"), "contradiction");
  EXPECT_EQ(hyps[1]->str("verdict"), "candidate");
  EXPECT_EQ(hyps[1]->list("plan"), (std::vector<std::string>{"liftup(A)", "release(~B)"}));
  std::vector<std::string> executed;
  for (const auto* e : first)
    if (e->type == "execute") executed.push_back(e->str("primitive") + (e->str("ok") == "true" ? " ok" : " fails"));
  EXPECT_EQ(executed, (std::vector<std::string>{"liftup(A) ok", "release(~B) ok", "liftup(B) ok", "release(D) fails"}));
  int experiments = 0;
  for (const auto* e : first) experiments += e->type == "experiment";
  EXPECT_EQ(experiments, 1);
  const auto adopted = of_type(r, "adopted");
  ASSERT_GE(adopted.size(), 2u);
  EXPECT_EQ(adopted[0]->list("literals"), (std::vector<std::string>{"~(ON A B)"}));

  // release(D) fails; ~(AT D 2) and ~(ON C D) both survive, (iii) too but is ranked
  // last; ~(ON C D) is the simplest verification, is tried alone, and release(D) succeeds.
  const auto second = episode(r, 1);
  EXPECT_EQ(second[0]->str("primitive"), "release(D)");
  EXPECT_EQ(second[0]->list("related"), (std::vector<std::string>{"(AT D 2)", "(ON C D)"}));
  std::vector<const TraceEvent*> hyps2;
  const TraceEvent* ranking = nullptr;
  int experiments2 = 0;
  for (const auto* e : second) {
    if (e->type == "hypothesis") hyps2.push_back(e);
    if (e->type == "ranking") ranking = e;
    experiments2 += e->type == "experiment";
  }
  ASSERT_EQ(hyps2.size(), 3u);
  EXPECT_EQ(hyps2[0]->str("verdict"), "candidate");
  EXPECT_EQ(hyps2[1]->str("verdict"), "candidate");
  EXPECT_LT(hyps2[1]->num("cost"), hyps2[0]->num("cost"));
  ASSERT_NE(ranking, nullptr);
  EXPECT_EQ(ranking->list("order").front(), "ii");
  EXPECT_EQ(experiments2, 1);
  EXPECT_EQ(adopted[1]->str("primitive"), "release(D)");
  EXPECT_EQ(adopted[1]->list("literals"), (std::vector<std::string>{"~(ON C D)"}));

  // The precondition of puton(B D), then with other objects in place of A and C, then
  // with other arguments.
  const auto rules = of_type(r, "rule");
  ASSERT_EQ(rules.size(), 3u);
  EXPECT_EQ(rules[0]->str("rule"), "puton(B D): ~(ON A B) ∧ ~(ON C D)");
  EXPECT_EQ(rules[1]->str("rule"), "puton(B D): ∀X ~(ON X B) ∧ ∀Y ~(ON Y D)");
  EXPECT_EQ(rules[2]->str("rule"), "puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N)");
  const auto repeats = of_type(r, "repeat");
  ASSERT_EQ(repeats.size(), 4u);
  EXPECT_EQ(repeats[0]->str("fact"), "(ON C B)");  // C in place of A
  EXPECT_EQ(repeats[1]->str("fact"), "(ON A D)");  // A in place of C
  EXPECT_TRUE(is_general_puton_rule(r.result.rules));

  // The experiments are counted and bounded: one verification per failure, two repeats
  // per primitive, and the world saw exactly the primitives the learner counted.
  EXPECT_EQ(r.result.stats.failures, 6);
  EXPECT_EQ(r.result.stats.verifications, 6);
  EXPECT_EQ(r.result.stats.repeats, 4);
  EXPECT_EQ(r.result.stats.contradictions, 6);
  EXPECT_LE(r.result.stats.primitives, 45);
  EXPECT_EQ(r.result.stats.primitives, r.primitives_seen_by_world);
  expect_rules_match_world(world_from(kFig4WorldText), r.result.rules, 60);
}

TEST(LearnLearner, WithoutGeneralisingStopsAtThePapersPrecondition) {
  LearnOptions opt;
  opt.generalise = false;
  const LearnRun r = learn_in(world_from(kFig4WorldText), "puton(B D)", opt);
  ASSERT_TRUE(r.result.goal_achieved);
  EXPECT_EQ(r.result.rules.describe(goal_from("puton(B D)")[0]), "puton(B D): ~(ON A B) ∧ ~(ON C D)");
  EXPECT_EQ(r.result.stats.experiments(), 2);
  EXPECT_TRUE(r.final_state.has({Rel::On, "B", "D"}));
}

TEST(LearnLearner, OtherWorldsLearnTheSameGeneralRule) {
  for (int n = 3; n <= 8; ++n) {
    const BenchWorld w = make_bench_world(n);
    const LearnRun r = learn_in(w.spec, w.goal_text);
    EXPECT_TRUE(r.result.goal_achieved) << n;
    EXPECT_TRUE(is_general_puton_rule(r.result.rules)) << n << "\n" << r.result.rules.to_text();
    EXPECT_LE(r.result.stats.experiments(), 12) << n;
    expect_rules_match_world(w.spec, r.result.rules, 40);
  }
  for (int n = 5; n <= 9; ++n) {
    const BenchWorld w = make_bench_world(n, Layout::Tall);
    const LearnRun r = learn_in(w.spec, w.goal_text);
    EXPECT_TRUE(r.result.goal_achieved) << "tall " << n;
    EXPECT_TRUE(is_general_puton_rule(r.result.rules)) << "tall " << n << "\n" << r.result.rules.to_text();
    EXPECT_LE(r.result.stats.experiments(), 12) << "tall " << n;
  }
  // Taller stacks and other place names: a step of an experiment fails (A has E on it),
  // so the learner learns one level deeper before it can continue.
  const WorldSpec tall = world_file("tall.world");
  const LearnRun r = learn_in(tall, "puton(B D)");
  ASSERT_TRUE(r.result.goal_achieved);
  EXPECT_TRUE(is_general_puton_rule(r.result.rules)) << r.result.rules.to_text();
  bool nested = false;
  for (const auto& e : r.events) nested = nested || (e.type == "failure" && e.depth > 0);
  EXPECT_TRUE(nested);
  EXPECT_LE(r.result.stats.experiments(), 12);
  expect_rules_match_world(tall, r.result.rules, 60);
}

TEST(LearnLearner, LearnsAConjunctionThePaperDoesNotMention) {
  // release(Y) needs Y clear AND Y standing on a place: both are violated for C.
  const WorldSpec spec = world_file("grounded.world");
  const LearnRun r = learn_in(spec, "puton(B C)");
  ASSERT_TRUE(r.result.goal_achieved);
  const auto adopted = of_type(r, "adopted");
  ASSERT_GE(adopted.size(), 2u);
  EXPECT_EQ(adopted[1]->str("primitive"), "release(C)");
  EXPECT_EQ(adopted[1]->list("literals"), (std::vector<std::string>{"~(ON C D)", "~(ON E C)"}));
  const std::string rule = of_type(r, "rule").back()->str("rule");
  EXPECT_EQ(rule, "puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON N Y) ∧ ∀Z ~(ON Z N)");
  // 11 verifications + 8 repeats: the adopted conjunction costs 2 extra repeats, one
  // per literal, that confirm each literal is needed on its own.
  EXPECT_LE(r.result.stats.experiments(), 20);
  EXPECT_TRUE(std::any_of(r.events.begin(), r.events.end(), [](const TraceEvent& e) {
    return e.type == "repeat" && e.str("stage") == "minimise";
  }));
  EXPECT_FALSE(std::any_of(r.events.begin(), r.events.end(), [](const TraceEvent& e) { return e.type == "dropped"; }));
  expect_rules_match_world(spec, r.result.rules, 80);
}

TEST(LearnLearner, LearnsThatTheArmMustBeEmpty) {
  const LearnRun r = learn_in(world_from(kFig4WorldText), "liftup(A) liftup(C)");
  ASSERT_TRUE(r.result.goal_achieved);
  const auto adopted = of_type(r, "adopted");
  ASSERT_FALSE(adopted.empty());
  EXPECT_EQ(adopted[0]->str("primitive"), "liftup(C)");
  EXPECT_EQ(adopted[0]->list("literals"), (std::vector<std::string>{"~(HOLDING A)"}));
  EXPECT_EQ(of_type(r, "rule").back()->str("rule"), "liftup(M): ∀X ~(HOLDING X)");
  EXPECT_LE(r.result.stats.experiments(), 6);
  // With the arm full, the learned rule forbids every liftup, as the world does.
  State full = r.final_state;
  ASSERT_TRUE(full.held().has_value());
  for (const auto& b : full.blocks())
    if (b != *full.held()) {
      EXPECT_FALSE(r.result.rules.applicable(Primitive::liftup(b), full)) << b;
    }
}

// Seeded random worlds (4..7 blocks in random stacks, at least two free places, a random
// puton goal): the goal is always reached, every failure explained, and no learned
// literal is spurious — wherever the rules call a primitive inapplicable, the world
// refuses it too. How often the complete general rule comes out is counted, not assumed.
TEST(LearnLearner, RandomWorldsNeverLearnASpuriousCondition) {
  std::mt19937 rng(2026);
  int worlds = 0;
  int general_liftup = 0;
  int learned_liftup = 0;  // worlds where liftup failed at least once and something was learned
  for (int t = 0; worlds < 40 && t < 200; ++t) {
    const int n = 4 + static_cast<int>(rng() % 4);
    const int used_places = 1 + static_cast<int>(rng() % n);
    std::vector<std::vector<std::string>> stacks(used_places);
    for (int i = 0; i < n; ++i) stacks[i < used_places ? i : rng() % used_places].push_back(std::string(1, 'A' + i));
    std::string text = "places";
    for (int p = 1; p <= used_places + 2; ++p) text += " " + std::to_string(p);
    text += "\n";
    for (int p = 0; p < used_places; ++p)
      for (std::size_t k = 0; k < stacks[p].size(); ++k)
        text += k == 0 ? "(AT " + stacks[p][k] + " " + std::to_string(p + 1) + ") "
                       : "(ON " + stacks[p][k] + " " + stacks[p][k - 1] + ") ";
    const std::string m(1, 'A' + rng() % n), target(1, 'A' + rng() % n);
    if (m == target) continue;
    ++worlds;
    const WorldSpec spec = world_from(text);
    const LearnRun r = learn_in(spec, "puton(" + m + " " + target + ")");
    EXPECT_TRUE(r.result.goal_achieved && r.result.all_failures_explained) << text << " puton(" << m << " " << target << ")";
    const auto& lits = r.result.rules.literals();
    const bool any_liftup = std::any_of(lits.begin(), lits.end(), [](const RuleLiteral& l) { return l.kind == PrimKind::Liftup; });
    learned_liftup += any_liftup;
    general_liftup += std::count(lits.begin(), lits.end(),
                                 RuleLiteral{PrimKind::Liftup, "", Rel::On, {TermKind::Forall, "X"}, {TermKind::Param, {}}});
    BlocksWorld walker(spec);
    for (int step = 0; step < 25; ++step) {
      const State s = walker.state();
      for (const auto& b : spec.blocks)
        for (const PrimKind k : {PrimKind::Liftup, PrimKind::Release}) {
          const Primitive p{k, b, {}};
          if (r.result.rules.applicable(p, s)) continue;
          WorldSpec at_s = spec;
          at_s.initial = s;
          BlocksWorld probe(at_s);
          EXPECT_FALSE(probe.execute(p)) << "spurious: rules refuse " << p.to_string() << " in " << s.to_string()
                                         << "\n" << r.result.rules.to_text();
        }
      for (const auto& b : spec.blocks)
        if (walker.execute(Primitive::liftup(b)) || walker.execute(Primitive::release(b))) break;
      if (walker.state() == s) walker.execute(Primitive::release_except({}));
    }
  }
  EXPECT_EQ(worlds, 40);
  RecordProperty("learned_liftup_rules", learned_liftup);
  RecordProperty("general_liftup_rules", general_liftup);
  std::printf("random worlds: liftup rule learned in %d of %d, fully general in %d\n", learned_liftup, worlds,
              general_liftup);
  EXPECT_GE(learned_liftup, 10);
  EXPECT_GE(general_liftup * 10, learned_liftup * 9);  // at least 90% of them generalise
}

TEST(LearnLearner, CriterionDecidesWhichHypothesisIsAdopted) {
  // In generation order ~(AT D 2) is tried first; its plan also clears D, so the retry
  // succeeds with both facts false and the (over-specific) conjunction is adopted.
  LearnOptions opt;
  opt.criterion = Criterion::GenerationOrder;
  opt.generalise = false;
  const LearnRun r = learn_in(world_from(kFig4WorldText), "puton(B D)", opt);
  const auto adopted = of_type(r, "adopted");
  ASSERT_EQ(adopted.size(), 2u);
  EXPECT_EQ(adopted[1]->list("literals"), (std::vector<std::string>{"~(AT D 2)", "~(ON C D)"}));
  LearnOptions simplest = opt;
  simplest.criterion = Criterion::SimplestVerification;
  const LearnRun s = learn_in(world_from(kFig4WorldText), "puton(B D)", simplest);
  EXPECT_LT(s.result.stats.primitives, r.result.stats.primitives);
}

TEST(LearnLearner, ExhaustiveBaselineNeedsMoreExperimentsForTheSameRule) {
  LearnOptions base;
  base.prune_contradictions = false;
  base.exhaustive_generalisation = true;
  for (int n : {4, 6}) {
    const BenchWorld w = make_bench_world(n);
    const LearnRun fast = learn_in(w.spec, w.goal_text);
    const LearnRun slow = learn_in(w.spec, w.goal_text, base);
    EXPECT_TRUE(is_general_puton_rule(slow.result.rules)) << n << "\n" << slow.result.rules.to_text();
    EXPECT_GT(slow.result.stats.experiments(), fast.result.stats.experiments()) << n;
    EXPECT_EQ(slow.result.stats.contradictions, 0);  // none pruned
  }
}

TEST(LearnRules, FileRoundTripsAndDrivesApplicability) {
  const LearnRun r = learn_in(world_from(kFig4WorldText), "puton(B D)");
  const std::string text = r.result.rules.to_text();
  EXPECT_NE(text.find("liftup(?M) requires forall ?X ~(ON ?X ?M)"), std::string::npos) << text;
  auto back = RuleSet::parse(text, "rules.txt");
  ASSERT_TRUE(std::holds_alternative<RuleSet>(back));
  EXPECT_EQ(std::get<RuleSet>(back).literals(), r.result.rules.literals());
  const State fig4 = world_from(kFig4WorldText).initial;
  EXPECT_EQ(std::get<RuleSet>(back).violations(PrimKind::Liftup, "B", fig4),
            (std::vector<Fact>{{Rel::On, "A", "B"}}));
  EXPECT_TRUE(std::get<RuleSet>(back).applicable(Primitive::liftup("A"), fig4));

  auto constant = RuleSet::parse("release(D) requires ~(ON C D)\n", "r");
  ASSERT_TRUE(std::holds_alternative<RuleSet>(constant));
  EXPECT_EQ(std::get<RuleSet>(constant).violations(PrimKind::Release, "D", fig4).size(), 1u);
  EXPECT_TRUE(std::get<RuleSet>(constant).violations(PrimKind::Release, "B", fig4).empty());

  auto bad = RuleSet::parse("liftup(?M) requires forall ?X ~(ON ?Y ?M)\n", "r.rules");
  ASSERT_TRUE(std::holds_alternative<ParseError>(bad));
  EXPECT_EQ(std::get<ParseError>(bad).token, "?Y");
  EXPECT_EQ(std::get<ParseError>(bad).column, 36);
  auto bad2 = RuleSet::parse("\nputon(?M) requires ~(ON ?M ?M)\n", "r.rules");
  ASSERT_TRUE(std::holds_alternative<ParseError>(bad2));
  EXPECT_EQ(std::get<ParseError>(bad2).line, 2);
  EXPECT_EQ(std::get<ParseError>(bad2).token, "puton");
}

TEST(LearnCli, PrintsTheTraceAndWritesJsonAndRules) {
  const std::string json = ::testing::TempDir() + "learn_trace.json";
  const std::string rules = ::testing::TempDir() + "learn.rules";
  // Learning also puton(A 2) teaches the rule for releasing onto a place, which the PSS
  // plan below needs (it puts blocks on free places).
  const auto c = cli({"--goal", "puton(B D) puton(A 2)", "--trace-json", json, "--save-rules", rules});
  EXPECT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("(i) ~(AT B 1): verification liftup(B) ∧ release(~1) needs liftup(B)"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("adopted precondition of release(D): ~(ON C D)"), std::string::npos);
  EXPECT_NE(c.out.find("rule (arguments): puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N) ∧ ∀Z ~(AT Z N)"), std::string::npos)
      << c.out;
  std::ifstream j(json);
  std::stringstream js;
  js << j.rdbuf();
  EXPECT_EQ(js.str().rfind("{\"schema\": \"rig.learn.trace/1\"", 0), 0u);
  EXPECT_NE(js.str().find("\"type\": \"adopted\", \"depth\": 0, \"primitive\": \"liftup(B)\", \"literals\": [\"~(ON A B)\"]"),
            std::string::npos);
  const auto loaded = cli({"--goal", "puton(B D)", "--load-rules", rules});
  EXPECT_EQ(loaded.code, 0) << loaded.err;
  EXPECT_NE(loaded.out.find("liftup(B): not applicable, because of (ON A B)"), std::string::npos) << loaded.out;
  EXPECT_NE(loaded.out.find("PSS plan"), std::string::npos) << loaded.out;
  EXPECT_NE(loaded.out.find("primitives on the world; goal reached"), std::string::npos) << loaded.out;
  std::remove(json.c_str());
  std::remove(rules.c_str());
}

// --trace-json's strings (facts, primitives, a world file's names) escaped by nlohmann: a
// quote, a backslash and control characters as JSON escapes, and a byte that is not UTF-8
// as U+FFFD (the old escaper copied it, which made the document unreadable JSON).
TEST(LearnTrace, JsonStringsAreEscaped) {
  RecordingTrace trace;
  TraceEvent e;
  e.type = "goal";
  e.set("goal", std::string("a \"b\" \\ c\n\x01 d\xff")).set("n", 3L).set("ok", true);
  e.set("state", std::vector<std::string>{"(AT B 1)", "x\ty"});
  trace.emit(e);
  std::ostringstream out;
  trace.write_json(out);
  EXPECT_EQ(out.str(), "{\"schema\": \"rig.learn.trace/1\", \"events\": [\n"
                       "  {\"type\": \"goal\", \"depth\": 0, \"goal\": \"a \\\"b\\\" \\\\ c\\n\\u0001 d\xef\xbf\xbd\", "
                       "\"n\": 3, \"ok\": true, \"state\": [\"(AT B 1)\", \"x\\ty\"]}\n"
                       "]}\n");
}

TEST(LearnCli, BadInputGivesOneLineAndExitTwo) {
  EXPECT_EQ(cli({"--help"}).code, 0);
  EXPECT_NE(cli({"--help"}).out.find("usage: planning_host learn"), std::string::npos);
  const auto no_goal = cli({});
  EXPECT_EQ(no_goal.code, 2);
  EXPECT_NE(no_goal.err.find("--goal is required"), std::string::npos);
  const auto bad_goal = cli({"--goal", "puton(B"});
  EXPECT_EQ(bad_goal.code, 2);
  EXPECT_EQ(bad_goal.err, "planning_host learn: --goal:1:8: missing ')' for puton\n");
  const auto unknown_obj = cli({"--goal", "puton(B Q)"});
  EXPECT_EQ(unknown_obj.code, 2);
  EXPECT_NE(unknown_obj.err.find("'Q'"), std::string::npos);
  const std::string path = ::testing::TempDir() + "bad.world";
  std::ofstream(path) << "places 1\n(AT A 1) (ON B A)\n(AT C 9)\n";
  const auto bad_world = cli({"--world", path, "--goal", "puton(A B)"});
  EXPECT_EQ(bad_world.code, 2);
  EXPECT_NE(bad_world.err.find(path + ":3:1: place '9' is not declared (at '(AT C 9)')"), std::string::npos)
      << bad_world.err;
  EXPECT_EQ(cli({"--goal", "puton(B D)", "--frobnicate"}).code, 2);
  std::ostringstream sink;
  auto* old = std::cerr.rdbuf(sink.rdbuf());
  EXPECT_EQ(run_learn_command({"--goal", "fly(A)"}), 2);  // the subcommand-table entry point
  std::cerr.rdbuf(old);
  EXPECT_NE(sink.str().find("--goal:1:1: unknown action"), std::string::npos) << sink.str();
  std::remove(path.c_str());
}

}  // namespace
}  // namespace rig::learn

#include "planning_host/learn/blocks_domain.hpp"

namespace rig::learn {
namespace {

BlocksDomain::Model model_for(const WorldSpec& spec, RuleSet rules) {
  return {std::move(rules), spec.blocks, spec.places};
}

// Executes a plan on a fresh copy of the world; returns how many steps succeeded.
int execute_plan(const WorldSpec& spec, const std::vector<Primitive>& steps, State* final_state) {
  BlocksWorld w(spec);
  int ok = 0;
  for (const auto& p : steps) {
    if (!w.execute(p)) break;
    ++ok;
  }
  *final_state = w.state();
  return ok;
}

TEST(LearnPssDomain, LearnedRulesLetThePssCorePlanWhatTheWorldAccepts) {
  const WorldSpec fig4 = world_from(kFig4WorldText);
  // Learn on one run (puton onto a block and onto a place), then plan a different goal
  // in a fresh world with the PSS core and the saved-and-loaded rules.
  const LearnRun learned = learn_in(fig4, "puton(B D) puton(A 2)");
  ASSERT_TRUE(learned.result.goal_achieved);
  auto loaded = RuleSet::parse(learned.result.rules.to_text(), "learned.rules");
  ASSERT_TRUE(std::holds_alternative<RuleSet>(loaded));
  const BlocksDomain::Goal goal{{Rel::On, "D", "A"}, {Rel::On, "B", "C"}};
  const BlocksPlan plan = plan_blocks(model_for(fig4, std::get<RuleSet>(loaded)), fig4.initial, goal);
  ASSERT_TRUE(plan.found);
  State end;
  EXPECT_EQ(execute_plan(fig4, plan.steps, &end), static_cast<int>(plan.steps.size()))
      << ::testing::PrintToString(to_strings(plan.steps));
  EXPECT_TRUE(BlocksDomain::contains(end, goal)) << end.to_string();

  // The rule book's applicability comes from the rules: with none, liftup(B) would be
  // proposed in Fig. 4 although A is on B; with the learned ones it is not.
  const auto naive_model = model_for(fig4, RuleSet{});
  const auto learned_model = model_for(fig4, std::get<RuleSet>(loaded));
  const auto naive_book = blocks_rule_book(naive_model);
  const auto learned_book = blocks_rule_book(learned_model);
  ASSERT_NE(naive_book.find("liftup(B)"), nullptr);
  EXPECT_TRUE(naive_book.find("liftup(B)")->applies(naive_model, fig4.initial));
  EXPECT_FALSE(learned_book.find("liftup(B)")->applies(learned_model, fig4.initial));
  EXPECT_TRUE(learned_book.find("liftup(A)")->applies(learned_model, fig4.initial));
}

TEST(LearnPssDomain, KeyIgnoresFactOrder) {
  const State a({{Rel::At, "B", "1"}, {Rel::On, "A", "B"}});
  const State b({{Rel::On, "A", "B"}, {Rel::At, "B", "1"}});
  EXPECT_EQ(BlocksDomain::key(a), BlocksDomain::key(b));
  EXPECT_NE(BlocksDomain::key(a), BlocksDomain::key(State({{Rel::At, "B", "1"}})));
}

}  // namespace
}  // namespace rig::learn

#include "planning_host/learn/executor_text.hpp"

namespace rig::learn {
namespace {

TEST(LearnTextExecutor, ThePapersTraceRunsThroughTheLineProtocol) {
  BlocksWorld remote(world_from(kFig4WorldText));
  int requests = 0;
  TextProtocolExecutor ex([&](const std::string& req) -> std::optional<std::string> {
    ++requests;
    return serve_text_request(remote, req);
  });
  RecordingTrace trace;
  Learner learner(ex, &trace, {});
  const LearnResult r = learner.learn(goal_from("puton(B D)"));
  EXPECT_TRUE(r.goal_achieved);
  EXPECT_TRUE(is_general_puton_rule(r.rules));
  const LearnRun local = learn_in(world_from(kFig4WorldText), "puton(B D)");
  EXPECT_EQ(r.stats.primitives, local.result.stats.primitives);
  EXPECT_EQ(remote.state(), local.final_state);
  EXPECT_GT(requests, r.stats.primitives);  // tries plus observations
  EXPECT_EQ(ex.malformed(), 0);
  EXPECT_EQ(ex.unanswered(), 0);
}

TEST(LearnTextExecutor, BadLinesAreCountedNotBelieved) {
  BlocksWorld world(world_from(kFig4WorldText));
  EXPECT_EQ(serve_text_request(world, "try liftup(A)"), "ok");
  EXPECT_EQ(serve_text_request(world, "try liftup(C)"), "fail");  // arm full
  EXPECT_EQ(serve_text_request(world, "try release(~B ~3)"), "ok");
  EXPECT_EQ(serve_text_request(world, "observe"), "facts (AT B 1) (AT D 2) (ON C D) (ON A C)");
  EXPECT_EQ(serve_text_request(world, "try fly(A)").rfind("error 1:1: unknown primitive", 0), 0u);
  EXPECT_EQ(serve_text_request(world, "dance").rfind("error unknown request", 0), 0u);
  EXPECT_EQ(std::get<Primitive>(parse_primitive("release(~B ~3)")), Primitive::release_except({"B", "3"}));
  EXPECT_TRUE(std::holds_alternative<ParseError>(parse_primitive("liftup(~A)")));
  EXPECT_TRUE(std::holds_alternative<ParseError>(parse_primitive("release(A B)")));

  std::vector<std::optional<std::string>> answers{std::string("facts (AT B 1)"), std::string("maybe"), std::nullopt,
                                                  std::string("facts (AT B"), std::string("fail")};
  std::size_t next = 0;
  TextProtocolExecutor ex([&](const std::string&) { return answers.at(next++); });
  EXPECT_EQ(ex.observe().to_string(), "(AT B 1)");
  EXPECT_FALSE(ex.try_primitive(Primitive::liftup("B")));  // "maybe"
  EXPECT_FALSE(ex.try_primitive(Primitive::liftup("B")));  // no answer
  EXPECT_EQ(ex.observe().to_string(), "(AT B 1)");          // truncated facts: last good one
  EXPECT_FALSE(ex.try_primitive(Primitive::liftup("B")));
  EXPECT_EQ(ex.malformed(), 2);
  EXPECT_EQ(ex.unanswered(), 1);
}

}  // namespace
}  // namespace rig::learn
