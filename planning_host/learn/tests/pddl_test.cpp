// Tests of the learner on PDDL domains (issue 11); the reader and the world are tested in
// strips/tests/strips_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "planning_host/learn/pddl_worlds.hpp"
#include "planning_host/learn/strips_learner.hpp"
#include "planning_host/learn/tests/cli_capture.hpp"

namespace rig::learn {
namespace {

using pddl::ParseError;
const std::string kDomains = RIG_LEARN_DOMAINS_DIR;

pddl::Domain domain_file(const std::string& name) {
  auto r = pddl::load_domain(kDomains + "/" + name + ".pddl");
  if (auto* e = std::get_if<ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<pddl::Domain>(r);
}

// --- the §3.2 world as PDDL -----------------------------------------------------------

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(PddlPaperWorld, Fig4TraceFromThePddlDomainIsTheGoldenTrace) {
  const auto builtin = cli({"--goal", "puton(B D)"});
  const auto pddl_run = cli({"--domain", kDomains + "/paper-blocks.pddl", "--problem", kDomains + "/fig4.pddl",
                             "--goal", "puton(B D)"});
  ASSERT_EQ(pddl_run.code, 0) << pddl_run.err;
  // The committed golden file is today's output of the built-in world; both must match it.
  const std::string golden = slurp(std::string(RIG_LEARN_TESTS_DIR) + "/fig4_trace.golden");
  ASSERT_FALSE(golden.empty());
  EXPECT_EQ(builtin.out, golden);
  EXPECT_EQ(pddl_run.out, golden);
  EXPECT_NE(golden.find("rule (arguments): puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N)"), std::string::npos);
  // A longer goal too: every primitive the world sees agrees.
  const auto two = cli({"--domain", kDomains + "/paper-blocks.pddl", "--problem", kDomains + "/fig4.pddl",
                        "--goal", "puton(B D) puton(A 2)"});
  EXPECT_EQ(two.out, cli({"--goal", "puton(B D) puton(A 2)"}).out);
  const auto not_paper = cli({"--domain", kDomains + "/gripper.pddl", "--problem", kDomains + "/gripper-p1.pddl",
                              "--goal", "puton(B D)"});
  EXPECT_EQ(not_paper.code, 2);
  EXPECT_NE(not_paper.err.find("the paper's notation needs a predicate 'on'"), std::string::npos) << not_paper.err;
}

// --- learning on PDDL domains ----------------------------------------------------------

struct Learned {
  StripsLearnResult result;
  int world_primitives = 0;
};

Learned learn_on(const pddl::Domain& truth, const pddl::Problem& problem, StripsLearnOptions opt = {}) {
  const strips::Task task(truth.without_preconditions(), problem);
  strips::World world(task, truth, task.make_state(problem.init));
  strips::SimulatedActionExecutor ex(world);
  StripsLearner learner(task, ex, nullptr, opt);
  Learned l{learner.learn(task.ground_all(problem.goal)), 0};
  l.world_primitives = ex.tried();
  return l;
}

// Plans the problem's goal with the learned preconditions and runs the plan on the true world.
void expect_plan_succeeds(const pddl::Domain& truth, const pddl::Domain& learned, const pddl::Problem& problem) {
  const strips::Task task(truth.without_preconditions(), problem);
  const auto goal = task.ground_all(problem.goal);
  const auto plan = strips::search(task, task.model_of(learned), task.make_state(problem.init),
                                   [&](const strips::State& s) { return strips::unsatisfied(goal, s); }, {200000, 2});
  ASSERT_TRUE(plan.has_value()) << "no plan with the learned domain for " << problem.name;
  strips::World world(task, truth, task.make_state(problem.init));
  for (const int g : *plan) ASSERT_TRUE(world.execute(g)) << task.action_name(g) << " failed in " << problem.name;
  EXPECT_TRUE(strips::satisfied(goal, world.state())) << problem.name;
}

// The literals the learned domain has beyond the true one, per action ("shown").
std::string extra_literals(const pddl::Domain& truth, const pddl::Domain& learned) {
  std::string out;
  for (std::size_t a = 0; a < truth.actions.size(); ++a) {
    const auto& t = truth.actions[a].precondition;
    for (const auto& l : learned.actions[a].precondition)
      if (std::find(t.begin(), t.end(), l) == t.end()) out += truth.actions[a].name + ":" + l.to_string() + " ";
  }
  return out;
}

std::string sorted_text(std::vector<pddl::Literal> ls) {
  std::vector<std::string> t;
  for (const auto& l : ls) t.push_back(l.to_string());
  std::sort(t.begin(), t.end());
  std::string out;
  for (const auto& x : t) out += (out.empty() ? "" : " ") + x;
  return out;
}

struct FamilyCase {
  std::string family;
  int training_objects;
  unsigned training_seed;
};

class PddlLearnFamily : public ::testing::TestWithParam<FamilyCase> {};

TEST_P(PddlLearnFamily, LearnsTheTrueDomainUpToWhatNoStateShowsAndItsPlansSucceedOnHeldOutProblems) {
  const FamilyCase fc = GetParam();
  const pddl::Domain truth = domain_file(fc.family);
  const pddl::Problem training = make_pddl_problem(fc.family, fc.training_objects, fc.training_seed);
  // Generated problems are valid PDDL for the domain.
  ASSERT_TRUE(std::holds_alternative<pddl::Problem>(pddl::parse_problem(pddl::to_pddl(training), "gen.pddl", truth)));
  const Learned l = learn_on(truth, training);
  ASSERT_TRUE(l.result.goal_achieved);
  ASSERT_TRUE(l.result.consistent);
  EXPECT_EQ(l.result.stats.primitives, l.world_primitives);
  // Safe: every true literal is kept.
  for (std::size_t a = 0; a < truth.actions.size(); ++a)
    for (const auto& lit : truth.actions[a].precondition) {
      const auto& learned = l.result.learned.actions[a].precondition;
      EXPECT_NE(std::find(learned.begin(), learned.end(), lit), learned.end())
          << truth.actions[a].name << " lost " << lit.to_string();
    }
  // Equal up to literals no reachable state separates: the applicability is the same on
  // every reachable state of the training problem and of five held-out problems.
  std::cout << "[ " << fc.family << " ] learned beyond the true domain: " << extra_literals(truth, l.result.learned)
            << "\n";
  const ApplicabilityCheck check = compare_applicability(truth, l.result.learned, training);
  EXPECT_EQ(check.mismatch, "");
  EXPECT_GT(check.states, 10);
  for (unsigned seed = 101; seed < 106; ++seed) {
    const pddl::Problem held_out = make_pddl_problem(fc.family, fc.training_objects + static_cast<int>(seed % 3), seed);
    expect_plan_succeeds(truth, l.result.learned, held_out);
  }
}

INSTANTIATE_TEST_SUITE_P(Families, PddlLearnFamily,
                         ::testing::Values(FamilyCase{"gripper", 7, 1}, FamilyCase{"keys", 7, 1},
                                           FamilyCase{"workshop", 7, 1}, FamilyCase{"blocks", 5, 1}),
                         [](const auto& p) { return p.param.family; });

TEST(PddlLearn, AThreeLiteralPreconditionIsProvedLiteralByLiteral) {
  const pddl::Domain truth = domain_file("workshop");
  const Learned l = learn_on(truth, make_pddl_problem("workshop", 7, 1));
  const auto& process = l.result.findings[3];
  ASSERT_EQ(process.action, "process");
  EXPECT_EQ(sorted_text(process.proved), "(at ?p ?m) (not (done ?p)) (powered ?m)");
  EXPECT_TRUE(process.uncertain.empty());
}

// (holding ?k) is adopted; whether it is proved alone depends on the problem: it changes
// together with (not (key-at ?k ?r)) whenever the robot picks or drops the key where it
// stands, and only a key carried to a third room separates them (README, keys).
TEST(PddlLearn, KeysNeedTheKeyHeldAPositivePrecondition) {
  const pddl::Domain truth = domain_file("keys");
  const Learned l = learn_on(truth, make_pddl_problem("keys", 7, 1));
  const auto& unlock = l.result.learned.actions[2];
  ASSERT_EQ(unlock.name, "unlock");
  const pddl::Literal held{true, {"holding", {"?k"}}};
  EXPECT_NE(std::find(unlock.precondition.begin(), unlock.precondition.end(), held), unlock.precondition.end());
  const auto& proved = l.result.findings[2].proved;
  EXPECT_NE(std::find(proved.begin(), proved.end(), pddl::Literal{true, {"locked", {"?d"}}}), proved.end());
  // (opens ?k ?d) is static: the learner never plans a key on a door it may not open, and
  // after the goal no door is locked, so no experiment can separate it here. It is kept and
  // reported uncertain (safe), not dropped.
  const pddl::Literal opens{true, {"opens", {"?k", "?d"}}};
  EXPECT_NE(std::find(unlock.precondition.begin(), unlock.precondition.end(), opens), unlock.precondition.end());
}

TEST(PddlLearn, TheExhaustiveBaselineLearnsTheSameWithMoreExperiments) {
  for (const std::string family : {"gripper", "workshop"}) {
    const pddl::Domain truth = domain_file(family);
    const pddl::Problem p = make_pddl_problem(family, 7, 1);
    StripsLearnOptions base;
    base.exhaustive = true;
    const Learned a = learn_on(truth, p);
    const Learned b = learn_on(truth, p, base);
    EXPECT_TRUE(same_preconditions(a.result.learned, b.result.learned)) << family;
    EXPECT_LT(a.result.stats.experiments(), b.result.stats.experiments()) << family;
  }
}

TEST(PddlLearnCli, SavedDomainReadsBackAndPlansSucceed) {
  const std::string out = ::testing::TempDir() + "learned_gripper.pddl";
  const auto c = cli({"--domain", kDomains + "/gripper.pddl", "--problem", kDomains + "/gripper-p1.pddl",
                      "--save-domain", out});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("pick: (at-robby ?r) (at ?b ?r) (free ?g)"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("summary: goal reached; experiments"), std::string::npos);
  auto back = pddl::load_domain(out);
  ASSERT_TRUE(std::holds_alternative<pddl::Domain>(back)) << std::get<ParseError>(back).to_string();
  const pddl::Domain truth = domain_file("gripper");
  for (unsigned seed = 1; seed <= 3; ++seed)
    expect_plan_succeeds(truth, std::get<pddl::Domain>(back), make_pddl_problem("gripper", 8, seed));
  EXPECT_NE(slurp(out).find("; proved by experiment: (at-robby ?r)"), std::string::npos);
  std::remove(out.c_str());
}

TEST(PddlLearnCli, BadInputGivesOneLineAndExitTwo) {
  const auto no_problem = cli({"--domain", kDomains + "/gripper.pddl"});
  EXPECT_EQ(no_problem.code, 2);
  EXPECT_EQ(no_problem.err, "planning_host learn: --domain needs --problem\n");
  const auto bad_goal = cli({"--domain", kDomains + "/gripper.pddl", "--problem", kDomains + "/gripper-p1.pddl",
                             "--goal", "(at ball9 rooma)"});
  EXPECT_EQ(bad_goal.code, 2);
  EXPECT_EQ(bad_goal.err, "planning_host learn: --goal:1:5: object 'ball9' is not declared (at 'ball9')\n");
  const auto stray = cli({"--problem", "x.pddl", "--goal", "puton(B D)"});
  EXPECT_EQ(stray.code, 2);
  EXPECT_NE(cli({"--help"}).out.find("--domain planning_host/learn/domains/gripper.pddl"), std::string::npos);
  // The link's options: named, and no CAN needed to refuse them.
  const auto link_alone = cli({"--goal", "puton(B D)", "--link", "vcan0"});
  EXPECT_EQ(link_alone.code, 2);
  EXPECT_EQ(link_alone.err, "planning_host learn: --link needs --domain and --problem\n");
  const auto journal_alone = cli({"--domain", kDomains + "/gripper.pddl", "--problem", kDomains + "/gripper-p1.pddl",
                                  "--journal", "j.txt"});
  EXPECT_EQ(journal_alone.code, 2);
  EXPECT_EQ(journal_alone.err, "planning_host learn: --journal needs --link\n");
  const auto no_iface = cli({"--domain", kDomains + "/gripper.pddl", "--problem", kDomains + "/gripper-p1.pddl",
                             "--link", "nosuchcan7"});
  EXPECT_EQ(no_iface.code, 2);
  EXPECT_NE(no_iface.err.find("planning_host learn: --link "), std::string::npos) << no_iface.err;
  EXPECT_NE(no_iface.err.find("nosuchcan7"), std::string::npos) << no_iface.err;
}

// --- issue 28: complete where it can be -----------------------------------------------

pddl::Problem problem_file(const std::string& name, const pddl::Domain& d) {
  auto r = pddl::load_problem(kDomains + "/" + name + ".pddl", d);
  if (auto* e = std::get_if<ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<pddl::Problem>(r);
}

bool keeps_every_true_literal(const pddl::Domain& truth, const pddl::Domain& learned) {
  for (std::size_t a = 0; a < truth.actions.size(); ++a)
    for (const auto& l : truth.actions[a].precondition)
      if (std::find(learned.actions[a].precondition.begin(), learned.actions[a].precondition.end(), l) ==
          learned.actions[a].precondition.end())
        return false;
  return true;
}

// The domain, written from its description before the learner ran on it: before
// the fix both problems ended "goal NOT reached" (exit 1) after inconclusive experiments.
TEST(PddlComplete, LampsReachTheGoalAndTheModelIsSafe) {
  const pddl::Domain truth = domain_file("lamps");
  for (const std::string name : {"lamps-p1", "lamps-p2"}) {
    const auto run = cli({"--domain", kDomains + "/lamps.pddl", "--problem", kDomains + "/" + name + ".pddl"});
    EXPECT_EQ(run.code, 0) << name << "\n" << run.out.substr(run.out.size() > 3000 ? run.out.size() - 3000 : 0);
    EXPECT_NE(run.out.find("summary: goal reached"), std::string::npos) << name;
    const pddl::Problem p = problem_file(name, truth);
    const Learned l = learn_on(truth, p);
    EXPECT_TRUE(l.result.goal_achieved) << name;
    EXPECT_EQ(l.result.status, GoalStatus::Reached) << name;
    EXPECT_TRUE(keeps_every_true_literal(truth, l.result.learned)) << name;  // safe
    EXPECT_EQ(l.result.stats.primitives, l.world_primitives);
  }
}

// Tests that could undo the goal are not run, and a goal the tests moved away from is
// planned again with the safe model.
TEST(PddlComplete, AfterItsTestsItPlansTheGoalAgainWithTheSafeModel) {
  const auto run = cli({"--domain", kDomains + "/lamps.pddl", "--problem", kDomains + "/lamps-p1.pddl", "--goal",
                        "(and (robot-at store) (holding-bulb) (not (switch-on hall)))"});
  EXPECT_EQ(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("plan for the goal with the safe model:"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("end: goal reached"), std::string::npos);
}

TEST(PddlComplete, WhereItCannotItSaysWhyWithTheUncertainLiteralsAndADistinctStatus) {
  const auto none = cli({"--domain", kDomains + "/lamps.pddl", "--problem", kDomains + "/lamps-noplan.pddl"});
  EXPECT_EQ(none.code, 3) << none.out;
  EXPECT_NE(none.out.find("goal NOT reached: no plan exists"), std::string::npos) << none.out;
  EXPECT_NE(none.out.find("literals still uncertain:"), std::string::npos);
  EXPECT_NE(none.out.find("take-bulb:"), std::string::npos);
  const auto budget = cli({"--domain", kDomains + "/lamps.pddl", "--problem", kDomains + "/lamps-p1.pddl",
                           "--max-experiments", "3"});
  EXPECT_EQ(budget.code, 4) << budget.out;
  EXPECT_NE(budget.out.find("goal NOT reached: experiment budget spent (3 experiments)"), std::string::npos)
      << budget.out;
  EXPECT_NE(budget.out.find("literals still uncertain:"), std::string::npos);
  const auto bad = cli({"--domain", kDomains + "/lamps.pddl", "--problem", kDomains + "/lamps-p1.pddl",
                        "--max-experiments", "-1"});
  EXPECT_EQ(bad.code, 2);
}

}  // namespace
}  // namespace rig::learn
