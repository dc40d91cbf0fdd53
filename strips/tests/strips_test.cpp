// Tests of the PDDL reader (pddl.hpp) and the grounded world (strips.hpp) on the repo's
// domains (planning_host/learn/domains) and small texts.
#include <gtest/gtest.h>

#include "strips/pddl.hpp"
#include "strips/strips.hpp"

namespace rig {
namespace {

const std::string kDomains = RIG_DOMAINS_DIR;

pddl::Domain domain_file(const std::string& name) {
  auto r = pddl::load_domain(kDomains + "/" + name + ".pddl");
  if (auto* e = std::get_if<pddl::ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<pddl::Domain>(r);
}

pddl::Problem problem_file(const std::string& name, const pddl::Domain& d) {
  auto r = pddl::load_problem(kDomains + "/" + name + ".pddl", d);
  if (auto* e = std::get_if<pddl::ParseError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<pddl::Problem>(r);
}

using pddl::ParseError;

std::string domain_error(const std::string& text) {
  auto r = pddl::parse_domain(text, "d.pddl");
  return std::holds_alternative<ParseError>(r) ? std::get<ParseError>(r).to_string() : "no error";
}

const char* const kTiny =
    "(define (domain tiny) (:requirements :strips :typing :negative-preconditions :equality)\n"
    "  (:types thing)\n"
    "  (:predicates (p ?x - thing) (q ?x - thing ?y - thing))\n"
    "  (:action a :parameters (?x ?y - thing)\n"
    "    :precondition (and (p ?x) (not (q ?x ?y)) (not (= ?x ?y)))\n"
    "    :effect (and (q ?x ?y) (not (p ?x)))))\n";

TEST(PddlReader, EveryDomainAndProblemInTheRepoReadsBackFromItsOwnOutput) {
  for (const std::string name : {"blocks", "gripper", "keys", "workshop", "paper-blocks"}) {
    const pddl::Domain d = domain_file(name);
    auto again = pddl::parse_domain(pddl::to_pddl(d), "again.pddl");
    ASSERT_TRUE(std::holds_alternative<pddl::Domain>(again)) << std::get<ParseError>(again).to_string();
    EXPECT_EQ(std::get<pddl::Domain>(again), d) << name;
    const std::string problem = name == "paper-blocks" ? "fig4" : name + "-p1";
    auto p = pddl::load_problem(kDomains + "/" + problem + ".pddl", d);
    ASSERT_TRUE(std::holds_alternative<pddl::Problem>(p)) << std::get<ParseError>(p).to_string();
    auto p_again = pddl::parse_problem(pddl::to_pddl(std::get<pddl::Problem>(p)), "again.pddl", d);
    ASSERT_TRUE(std::holds_alternative<pddl::Problem>(p_again)) << std::get<ParseError>(p_again).to_string();
    EXPECT_EQ(std::get<pddl::Problem>(p_again), std::get<pddl::Problem>(p)) << problem;
  }
  auto tiny = pddl::parse_domain(kTiny, "tiny.pddl");
  ASSERT_TRUE(std::holds_alternative<pddl::Domain>(tiny));
  const auto& a = std::get<pddl::Domain>(tiny).actions[0];
  EXPECT_EQ(a.params, (std::vector<pddl::Typed>{{"?x", "thing"}, {"?y", "thing"}}));
  ASSERT_EQ(a.precondition.size(), 3u);
  EXPECT_EQ(a.precondition[1].to_string(), "(not (q ?x ?y))");
  EXPECT_EQ(a.precondition[2].to_string(), "(not (= ?x ?y))");
  EXPECT_EQ(a.effect[1].to_string(), "(not (p ?x))");
}

TEST(PddlReader, ErrorsNameFileLineColumnAndToken) {
  EXPECT_EQ(domain_error("(define (domain x)\n  (:predicates (p ?x)\n"), "d.pddl:2:3: this '(' is never closed (at '(')");
  EXPECT_EQ(domain_error("(define (domain x) (:predicates (p ?x))\n (:action a :parameters (?x) :effect (r ?x)))"),
            "d.pddl:2:39: predicate 'r' is not declared (at 'r')");
  EXPECT_EQ(domain_error("(define (domain x) (:predicates (p ?x))\n (:action a :parameters (?x) :effect (p ?y)))"),
            "d.pddl:2:41: variable '?y' is not a parameter of this action (at '?y')");
  EXPECT_EQ(domain_error("(define (domain x) (:predicates (p ?x))\n (:action a :parameters (?x) :effect (p ?x ?x)))"),
            "d.pddl:2:38: 'p' takes 1 arguments, not 2 (at '(')");
  EXPECT_EQ(domain_error("(define (domain x) (:predicates (p ?x))\n (:action a :parameters (?x)\n"
                         "  :precondition (not (p ?x)) :effect (p ?x)))"),
            "d.pddl:3:18: 'not' in a precondition or goal needs :negative-preconditions in :requirements (at 'not')");
  EXPECT_EQ(domain_error("(define (domain x) (:requirements :typing) (:types a b)\n (:predicates (p ?x - a))\n"
                         " (:action f :parameters (?y - b) :effect (p ?y)))"),
            "d.pddl:3:45: '?y' is a b, 'p' wants a a here (at '?y')");
  EXPECT_EQ(domain_error(""), "d.pddl:1:1: empty file: expected (define (domain ...) ...)");
  EXPECT_EQ(domain_error("(define (domain x)) )"), "d.pddl:1:21: unexpected ')' (at ')')");
  // Problems: the objects and the domain name are checked.
  const pddl::Domain g = domain_file("gripper");
  auto bad = pddl::parse_problem("(define (problem q) (:domain gripper)\n (:objects r - room)\n"
                                 " (:init (at-robby s)) (:goal (at-robby r)))", "p.pddl", g);
  ASSERT_TRUE(std::holds_alternative<ParseError>(bad));
  EXPECT_EQ(std::get<ParseError>(bad).to_string(), "p.pddl:3:19: object 's' is not declared (at 's')");
  auto wrong = pddl::parse_problem("(define (problem q) (:domain blocks) (:goal (and)))", "p.pddl", g);
  EXPECT_EQ(std::get<ParseError>(wrong).to_string(),
            "p.pddl:1:30: problem is for domain 'blocks', not 'gripper' (at 'blocks')");
  auto unreadable = pddl::load_domain("/nonexistent/d.pddl");
  EXPECT_EQ(std::get<ParseError>(unreadable).to_string(), "/nonexistent/d.pddl:0:0: cannot read the file");
}

TEST(PddlReader, FeaturesOutsideTheSubsetAreNamed) {
  const std::string head = "(define (domain x) (:requirements :strips :negative-preconditions) (:predicates (p ?x))\n";
  EXPECT_EQ(domain_error("(define (domain x) (:requirements :strips :conditional-effects))"),
            "d.pddl:1:43: :conditional-effects is not supported (the reader takes :strips :typing "
            ":negative-preconditions :equality) (at ':conditional-effects')");
  EXPECT_NE(domain_error(head + " (:action a :parameters (?x) :effect (when (p ?x) (not (p ?x)))))")
                .find(":conditional-effects is not supported"),
            std::string::npos);
  EXPECT_NE(domain_error(head + " (:action a :parameters (?x) :precondition (or (p ?x) (not (p ?x))) :effect (p ?x)))")
                .find(":disjunctive-preconditions is not supported"),
            std::string::npos);
  EXPECT_NE(domain_error(head + " (:action a :parameters (?x) :precondition (forall (?y) (p ?y)) :effect (p ?x)))")
                .find(":universal-preconditions is not supported"),
            std::string::npos);
  EXPECT_NE(domain_error(head + " (:action a :parameters (?x) :precondition (exists (?y) (p ?y)) :effect (p ?x)))")
                .find(":existential-preconditions is not supported"),
            std::string::npos);
  EXPECT_NE(domain_error(head + " (:functions (f)))").find(":numeric-fluents is not supported"), std::string::npos);
  EXPECT_NE(domain_error(head + " (:durative-action a))").find(":durative-actions is not supported"), std::string::npos);
  EXPECT_NE(domain_error("(define (domain x) (:requirements :typing) (:types a)\n (:predicates (p ?x - (either a b))))")
                .find("'either' types is not supported"),
            std::string::npos);
}

// The true world applies an action only where the true precondition holds, and a refused
// action changes nothing; the oracle is the domain text (gripper: pick needs the robot in
// the ball's room and a free gripper).
TEST(StripsWorld, AppliesOnlyWhereTheTruePreconditionHoldsAndARefusalChangesNothing) {
  const pddl::Domain truth = domain_file("gripper");
  const pddl::Problem p = problem_file("gripper-p1", truth);
  const strips::Task task(truth.without_preconditions(), p);
  strips::World world(task, truth, task.make_state(p.init));
  const std::string before = task.to_string(world.state());
  EXPECT_NE(before.find("(at-robby rooma)"), std::string::npos) << before;
  // Picking a ball in the room where the robot is not: refused, nothing changes.
  int pick_elsewhere = -1, move = -1;
  for (int g = 0; g < static_cast<int>(task.actions().size()); ++g) {
    const std::string name = task.action_name(g);
    if (name.rfind("(pick ", 0) == 0 && name.find(" roomb ") != std::string::npos && pick_elsewhere < 0)
      pick_elsewhere = g;
    if (name == "(move rooma roomb)") move = g;
  }
  ASSERT_GE(pick_elsewhere, 0);
  ASSERT_GE(move, 0);
  EXPECT_FALSE(world.execute(pick_elsewhere));
  EXPECT_EQ(task.to_string(world.state()), before);
  EXPECT_TRUE(world.execute(move));
  const std::string after = task.to_string(world.state());
  EXPECT_NE(after.find("(at-robby roomb)"), std::string::npos) << after;
  EXPECT_EQ(after.find("(at-robby rooma)"), std::string::npos) << after;
  EXPECT_EQ(task.find_action("move", {"rooma", "roomb"}), move);
}

}  // namespace
}  // namespace rig
