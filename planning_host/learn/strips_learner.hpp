// strips_learner: learns the preconditions of a STRIPS domain by experiment (PAPER.md §3.2
// generalised; issue 11). The learner is given the domain with every precondition removed
// (it knows what actions do, not when they apply), the objects, the observed state and a
// goal, and acts on the world only through an ActionExecutor.
//
// Hypothesis space: for each action, every literal over its parameters and the domain's
// constants that the predicates' types allow, positive and negative, and (= ?a ?b) /
// (not (= ?a ?b)) for pairs of parameters — the STRIPS preconditions the domain could have.
// Knowledge per action, kept sound:
//   possible   literals no observation has excluded. A success of a(σ) in state s
//              excludes every literal false there (SAM learning's rule). The conjunction of
//              the possible literals is the adopted, SAFE precondition: the true one is a
//              subset of it, so a plan that respects it never fails in the true world.
//   clauses    a failure of a(σ) in s: one of the possible literals false there is needed.
//   necessary  a clause with one possible literal left: proved.
// Loop:
//   1. plan the goal with what is proved (best first), execute it; on a failure:
//   2. hypotheses = the ground literals false around the failure (the failing action's
//      possible literals, as facts about its arguments, positive and negative); each is
//      given a verification plan that makes it true without the failing action (the plan
//      needs it: contradiction, rejected), ranked by plan length (simplest first); one
//      experiment makes true as many of them, in rank order, as one plan can, and retries
//      (the baseline: one each). A refuted set stays true and the next round adds what is
//      left (conjunctions grow); a lifted reading of a ground fact
//      ((clear ?x) or the constant's (clear b)) is kept until an observation excludes one.
//   3. after the goal, each literal still possible but not proved is tested: the learner
//      plans to a state and binding where it is false and every literal a failure named is
//      true, and tries the action: success excludes it and every open literal false there,
//      failure is resolved by binary splitting (the baseline: one literal per test, every
//      other possible one true: success excludes it, failure proves it). A
//      literal no reachable state separates (within the search limit) stays, reported as
//      uncertain: it is kept, so the model stays safe.
// Baseline (options.exhaustive): every hypothesis of an episode is verified and every
// candidate literal of every action gets its own test, whatever is already known.
// Not thread-safe; one learner per run.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "strips/pddl.hpp"
#include "strips/strips.hpp"

namespace rig::learn {

struct StripsLearnOptions {
  bool exhaustive = false;      // the baseline: verify every hypothesis, test every literal
  bool complete_model = true;   // step 3
  int max_depth = 3;            // nested learning inside experiments
  int max_experiments = 2000;   // all experiments of one run
  strips::SearchLimits experiment_limits{2000, 0};  // breadth first: shortest verification
  strips::SearchLimits goal_limits{200000, 2};
};

struct StripsLearnStats {
  int failures = 0;        // failed primitives that started an episode
  int hypotheses = 0;
  int contradictions = 0;  // rejected without an experiment
  int verifications = 0;   // hypothesis experiments (plan + retry)
  int tests = 0;           // step-3 experiments (plan + try)
  int probes = 0;          // tries of an action never seen to succeed
  int attempts = 0;        // optimistic goal plans of the last phase that a step of failed
  int primitives = 0;      // every ground action tried on the world
  int experiments() const { return verifications + tests + probes + attempts; }
};

struct ActionFindings {
  std::string action;
  std::vector<pddl::Literal> proved;     // necessary
  std::vector<pddl::Literal> uncertain;  // possible, not proved: kept (safe), maybe not needed
  int excluded = 0;                      // candidates excluded by observation
  bool ever_succeeded = false;
};

// How a run ended (issue 28): the learner stops short of the goal only when it can say why.
enum class GoalStatus {
  Reached,
  NoPlan,       // no plan from the start state under any domain consistent with the
                // observations (the relaxed model, searched exhaustively): none in the true one
  DeadEnd,      // a plan existed from the start, none from the present state: the
                // experiments led where the goal cannot be reached from (irreversible domains)
  Budget,       // the experiment budget (max_experiments) is spent
  SearchLimit,  // the planner's node limit stopped it before deciding
};
const char* to_string(GoalStatus s);

struct StripsLearnResult {
  bool goal_achieved = false;
  GoalStatus status = GoalStatus::Reached;
  bool consistent = true;  // false: a failure no candidate explains (outside the subset)
  pddl::Domain learned;    // the given domain with the possible literals as preconditions
  std::vector<ActionFindings> findings;  // per action, domain order
  StripsLearnStats stats;
  // ';' comment lines per action for to_pddl (proved / uncertain).
  std::vector<std::vector<std::string>> comments() const;
};

class StripsLearner {
 public:
  // `given` has no preconditions; `task` is grounded from it and the problem.
  StripsLearner(const strips::Task& task, strips::ActionExecutor& executor, std::ostream* trace,
                StripsLearnOptions options = {});

  StripsLearnResult learn(const std::vector<strips::GroundLiteral>& goal);

 private:
  struct Knowledge {
    std::vector<pddl::Literal> candidates;
    std::vector<char> possible, necessary, untestable;
    std::vector<char> fixed;  // an equality or a predicate no effect changes: no experiment sets it
    std::vector<std::vector<int>> clauses;
    bool succeeded = false;
  };
  struct Hypothesis {
    strips::GroundLiteral lit;
    std::string text;
    std::vector<int> plan;
    strips::State planned_from;  // the plan is valid from this state
    std::string verdict;  // candidate, contradiction, unplannable
  };

  void build_candidates();
  bool execute(int g, const std::string& purpose, int depth);
  void observe_success(int g, const strips::State& s);
  void observe_failure(int g, const strips::State& s);
  void propagate();
  // What is known, as the planner's model: every recorded clause (one of these literals is
  // needed), grounded; the proved literals are the clauses of one literal. Optimistic:
  // an action no clause rules out is planned as if applicable.
  const strips::Model& known_model();
  // Only the recorded clauses: a relaxation of the true model (the true precondition makes
  // every clause hold), so no plan under it means no plan in the true world.
  strips::Model relaxed_model() const;
  // Every possible literal required: the safe model (a plan under it never fails).
  strips::Model safe_model() const;
  // A plan for the goal with what is known, falling back on the relaxed model (the known
  // model also avoids bindings the learner only suspects); `exhausted` as strips::search.
  std::optional<std::vector<int>> plan_goal(const std::vector<strips::GroundLiteral>& goal, bool* exhausted);
  // After the tests: the goal planned with the safe model, else an optimistic plan tried
  // (its failure learned from), until the goal or a reason it cannot be reached.
  GoalStatus finish_goal(const std::vector<strips::GroundLiteral>& goal);
  bool run_plan(const std::vector<int>& plan, const std::string& purpose, int depth);
  // Runs `first` (or replan()'s plan when there is none), re-planning with `replan` after a
  // failed step, at most twice; true when all ran.
  bool run_with_replans(std::optional<std::vector<int>> first, const std::function<std::optional<std::vector<int>>()>& replan,
                        const std::string& purpose, int depth);
  bool episode(int g, int depth);
  // Removes from `kept` the literals no possible candidate of g reads as any more.
  void drop_settled(int g, std::vector<strips::GroundLiteral>& kept) const;
  std::vector<Hypothesis> hypotheses(int g, const std::vector<strips::GroundLiteral>& kept,
                                     const std::vector<strips::GroundLiteral>& excluded, int depth);
  enum class Outcome { Verified, Refuted, Inconclusive };
  Outcome verify(int g, const Hypothesis& h, const std::vector<strips::GroundLiteral>& kept, int depth);
  // Runs an experiment's plan (re-planning with `replan`), then retries g: verified when it
  // now succeeds, refuted when it still fails, inconclusive when the plan could not run.
  Outcome experiment_then_retry(int g, std::optional<std::vector<int>> plan,
                                const std::function<std::optional<std::vector<int>>()>& replan, int depth);
  // The learner's verification: the kept literals and as many candidates as one plan can
  // make true together, taken simplest first; one experiment tests them all (`joined`
  // receives them). A success ends the episode, a failure keeps them all true.
  Outcome verify_joint(int g, const std::vector<Hypothesis>& hyps, const std::vector<strips::GroundLiteral>& kept,
                       std::vector<strips::GroundLiteral>& joined, int depth);
  bool pursue_goal(const std::vector<strips::GroundLiteral>& goal);
  void complete_model();
  void probe(int schema);
  // With guard_goal_ set: from every state `plan` (then `last`, if >= 0) can leave the world
  // in, a plan under the safe model reaches the goal.
  bool goal_stays_reachable(const std::vector<int>& plan, int last) const;
  void test_literal(int schema, int c);
  int test_distance(int schema, int c, const strips::State& s, int* best_g) const;
  // Step 3 by group testing (the learner; the baseline tests literal by literal).
  // Unplannable: no setup found; NotRun: the setup did not reach the state.
  enum class TestOutcome { Excluded, Failed, NotRun, Unplannable };
  // Literals a failure has named (in a clause) or proved: kept true by a loose test.
  std::vector<char> suspects(int schema) const;
  // Steps to a binding where every literal of `group` is false and every possible literal
  // marked in `keep_true` is true (0: there).
  int group_distance(int schema, const std::vector<int>& group, const std::vector<char>& keep_true,
                     const strips::State& s, int* best_g) const;
  // strict: every other possible literal true (a failure names the group); loose: only
  // the suspects true (a success excludes every open literal false there).
  TestOutcome test_group(int schema, const std::vector<int>& group, bool strict);
  void bisect_failed(int schema, std::vector<int> group);  // `group` holds a needed literal
  std::vector<int> open_literals(int schema, const std::vector<int>& among) const;  // possible, not proved
  std::vector<int> all_candidates(int schema) const;
  std::string group_text(int schema, const std::vector<int>& group) const;
  void complete_by_groups(int schema);
  std::string lit_text(const strips::GroundLiteral& l) const;
  void say(int depth, const std::string& line);
  StripsLearnResult result(GoalStatus status) const;
  bool budget_left() const { return stats_.experiments() < options_.max_experiments; }

  const strips::Task& task_;
  strips::ActionExecutor& executor_;
  std::ostream* trace_;
  StripsLearnOptions options_;
  std::vector<Knowledge> know_;  // per schema
  std::vector<std::vector<strips::GroundLiteral>> grounded_;  // [g][candidate]
  strips::State now_;
  strips::State start_;
  strips::Model known_;
  bool known_dirty_ = true;
  const std::vector<strips::GroundLiteral>* guard_goal_ = nullptr;  // during the tests after the goal
  std::vector<int> in_episode_;  // failing actions being learned (no recursion into them)
  bool consistent_ = true;
  StripsLearnStats stats_;
};

// The learned domain's preconditions equal the true domain's as sets, per action
// (variable names are the given domain's, so no renaming is needed).
bool same_preconditions(const pddl::Domain& a, const pddl::Domain& b);

}  // namespace rig::learn
