// learner: finds a rule's missing applicability condition by experiment (PAPER.md §3.2).
//
// Loop, for each primitive of the goal:
//   1. try it on the world (through the Executor). On failure:
//   2. hypotheses = the facts of the present state related to the primitive's argument
//      (for liftup also the arm: (HOLDING h)), each negated, and their conjunctions
//      (all subsets; with more than kMaxFactsForAllSubsets facts, singles and pairs);
//   3. each hypothesis gets a verification plan from the operation table (Table 1,
//      ExperimentPlanner below); a plan that needs the very primitive that failed is a
//      contradiction and is rejected without an experiment;
//   4. survivors are ranked by the evaluation criterion (default: fewest plan steps,
//      "the simplest verification first") and run in that order: the plan, then the
//      failed primitive again. The first success adopts as precondition the related facts
//      that were false just before the successful retry (a sufficient condition).
//      A plan step that fails starts the same loop one level deeper (max_depth), then
//      the experiment is re-planned from the present state.
//   5. after the goal: each literal of an adopted conjunction is re-tested alone and
//      dropped if the primitive then succeeds ("minimise"); every learned literal is
//      repeated with another object in place of its constant, then with another
//      argument; anti-unifying the instances turns constants into variables:
//      ~(ON A B), ~(ON C B) -> ∀X ~(ON X B); with liftup(E) -> ∀X ~(ON X M).
// The learner knows the primitives' effects (one block in the arm; release(~P) lands
// somewhere it cannot predict, so plans treat that spot as "elsewhere") and Table 1;
// it does not know any applicability condition.
//
// Costs: hypotheses per failure O(2^k) for k related facts (k is small: 2-3 in the
// paper's world); each plan O(steps * facts). Not thread-safe; one Learner per run.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/learn/blocks.hpp"
#include "planning_host/learn/rules.hpp"
#include "planning_host/learn/trace.hpp"
#include "planning_host/learn/world.hpp"

namespace rig::learn {

enum class Criterion {
  SimplestVerification,  // fewest plan steps first (the paper's); ties keep generation order
  GenerationOrder,       // singles in fact order, then conjunctions
};
std::string_view criterion_name(Criterion c);

struct LearnOptions {
  Criterion criterion = Criterion::SimplestVerification;
  // false: contradictions are tried too (their plan fails at the failed primitive).
  bool prune_contradictions = true;
  // true: repeat each literal with EVERY other object and every other argument instead of
  // one of each (the exhaustive baseline of the benchmark).
  bool exhaustive_generalisation = false;
  bool generalise = true;  // run step 5 at all
  int max_depth = 4;       // nested learning levels inside experiments (taller stacks need more)
};

struct LearnStats {
  int failures = 0;        // primitives that failed and started a learning episode
  int hypotheses = 0;
  int contradictions = 0;  // rejected without an experiment
  int verifications = 0;   // verification experiments run (plan + retry)
  int repeats = 0;         // generalisation trials (setup + try with other objects)
  int primitives = 0;      // every primitive tried on the world
  int experiments() const { return verifications + repeats; }
};

struct LearnResult {
  bool goal_achieved = false;
  bool all_failures_explained = true;
  RuleSet rules;  // the generalised rules at the end
  LearnStats stats;
};

// Table 1 (the operation table) as a planner. Rows, with the arm added:
//   fact         make it true              make it false
//   (AT X P)     liftup(X) ∧ release(P)    liftup(X) ∧ release(~P)
//   (ON X Y)     liftup(X) ∧ release(Y)    liftup(X) ∧ release(~Y)
//   (HOLDING X)  liftup(X)                 release(~...)
// Before a liftup it first frees the arm and clears what the tentative rules say is in
// the way (recursively, depth <= 6). Objects in `protect` are never used as the spot for
// release(~...). Works on a model state; release(~...) lands "elsewhere" there.
class ExperimentPlanner {
 public:
  ExperimentPlanner(State model, const RuleSet& rules, std::vector<std::string> protect)
      : model_(std::move(model)), rules_(rules), protect_(std::move(protect)),
        model_held_at_start_(model_.held().value_or("")) {}

  bool make_false(const Fact& f, int depth = 0);  // (AT/ON X Y): liftup(X) ∧ release(~Y)
  bool make_true(const Fact& f, int depth = 0);   // (ON X Y): liftup(X) ∧ release(Y)
  bool hold(const std::string& x, int depth = 0); // ends with x in the arm
  // The plan so far; each release(~...) also excludes every object a later step uses.
  std::vector<Primitive> steps() const;
  const State& model() const { return model_; }

 private:
  bool free_arm();
  void release_elsewhere(const std::string& also_excluded);

  State model_;
  const RuleSet& rules_;
  std::vector<std::string> protect_;
  std::vector<Primitive> steps_;
  std::string model_held_at_start_;
};

class Learner {
 public:
  Learner(Executor& executor, TraceSink* trace, LearnOptions options = {});

  // Runs the goal, learning from every failure; then generalises (options.generalise).
  LearnResult learn(const std::vector<Action>& goal);

  // Rules known so far (generalised from the instances observed).
  RuleSet rules() const;

 private:
  struct Instance {
    PrimKind kind;
    std::string arg;
    Fact fact;
  };
  struct Hypothesis {
    std::string label;       // "i", "ii", ...
    std::vector<Fact> facts; // negated in the hypothesis
    std::optional<std::vector<Primitive>> plan;
    bool contradiction = false;
  };

  struct Trial {  // one repeat of a generalisation stage: the primitive's argument, the violating fact
    std::string arg;
    Fact fact;
  };

  bool run(const Primitive& p, const std::string& purpose, int depth);
  bool attempt(const Primitive& p, const std::string& purpose, int depth);
  // Steps 2-4 for a failed p: true when a hypothesis was verified and its facts adopted.
  bool learn_precondition(const Primitive& p, int depth);
  void trace_failure(const Primitive& p, const State& at_failure, const std::vector<Fact>& related, int depth);
  // Labelled subsets of `related` (all, or singles and pairs), smallest first; no plans yet.
  static std::vector<Hypothesis> enumerate_hypotheses(const std::vector<Fact>& related);
  // Plans h from the state at the failure, marks a contradiction, traces the verdict.
  void assess_hypothesis(Hypothesis& h, const Primitive& p, const State& at_failure, int depth);
  // Indices of the hypotheses worth an experiment, in the order of the criterion; traced.
  std::vector<std::size_t> rank_hypotheses(const std::vector<Hypothesis>& hyps, int depth);
  // Re-plans h from now, runs the experiment and retries p; true (facts adopted) if p succeeds.
  bool verify_hypothesis(const Hypothesis& h, const Primitive& p, const State& at_failure,
                         const std::vector<Fact>& related, int depth);
  void trace_outcome(const Hypothesis& h, const std::string& what, const std::string& detail, int depth);
  void trace_experiment(const Hypothesis& h, const Primitive& p, const std::vector<Primitive>& plan, int depth);
  // Runs the plan with h's objects protected from nested episodes; the failed step, or "".
  std::string run_experiment(const Hypothesis& h, const Primitive& p, const State& at_failure,
                             const std::vector<Primitive>& plan, int depth);
  // Runs steps, re-planning after a failed step up to kMaxReplans times; the failed step, or "".
  std::string run_with_replans(const Hypothesis& h, const Primitive& p, const State& at_failure,
                               std::vector<Primitive> steps, int depth);
  // Runs steps in order at `depth`, stopping at the first that fails; that step, or "".
  std::string run_until_failure(const std::vector<Primitive>& steps, int depth);
  // The related facts false just before the successful retry, recorded as instances of p.
  std::vector<Fact> adopt_preconditions(const Primitive& p, const std::vector<Fact>& related,
                                        const State& before_retry);
  void record_unexplained(const Primitive& p, int depth);
  std::vector<Fact> related_facts(const Primitive& p, const State& s) const;
  std::optional<std::vector<Primitive>> plan_verification(const std::vector<Fact>& h,
                                                          const Primitive& p,
                                                          const State& at_failure,
                                                          const State& now) const;
  void generalise(const std::vector<Action>& goal);
  // One "rule" event per distinct rule the goal's actions use, tagged with `stage`.
  void trace_rules(const std::vector<Action>& goal, const std::string& stage);
  // Stage 0: drops each literal of an adopted conjunction the primitive does without;
  // false when no conjunction had been adopted.
  bool minimise_conjunctions();
  // Stages 1 and 2: the trials `trials_for` gives each literal with a constant argument
  // (rules as at the stage's start), then the rules traced.
  void run_repeat_stage(const std::vector<Action>& goal, const std::string& stage,
                        const std::function<std::vector<std::optional<Trial>>(const RuleLiteral&)>& trials_for);
  // Repeats the trials in order (nullopt: passed over): all when exhaustive, otherwise
  // until one ran (was not skipped) or one at index kMaxSkips or later was tried.
  void run_trials(PrimKind kind, const std::vector<std::optional<Trial>>& trials, const std::string& stage);
  // Stage 1: lit with another object in place of its constant, objects the goal does not
  // name first; traces "repeat_skipped" when there is none.
  std::vector<std::optional<Trial>> object_trials(const RuleLiteral& lit, const std::vector<std::string>& goal_args);
  // Stage 2: lit for each other argument of the same sort (place or block).
  std::vector<std::optional<Trial>> argument_trials(const RuleLiteral& lit) const;
  enum class RepeatResult { Skipped, Failed, Succeeded };  // what the try of the primitive did
  std::optional<std::vector<Primitive>> plan_setup(PrimKind kind, const std::string& arg,
                                                   const Fact& violating,
                                                   const std::vector<std::string>& protect) const;
  RepeatResult repeat_with(PrimKind kind, const std::string& arg, const Fact& violating,
                           const std::string& stage);
  void emit(TraceEvent e);
  void note_places(const State& s);
  static bool contains_name(const std::vector<std::string>& v, const std::string& s);

  Executor& executor_;
  TraceSink* trace_;
  LearnOptions options_;
  std::vector<Instance> instances_;
  std::vector<std::string> blocks_;     // from the first observation, in fact order
  std::vector<std::string> places_;     // every place seen in an observation or the goal
  std::vector<std::pair<Primitive, std::vector<Fact>>> adoptions_;  // multi-literal ones
  std::vector<Primitive> in_progress_;        // failures being learned (no recursion into them)
  std::vector<std::string> outer_protect_;    // objects enclosing experiments still need free
  LearnStats stats_;
  bool all_explained_ = true;
};

std::vector<std::string> to_strings(const std::vector<Fact>& facts, bool negate = false);
std::vector<std::string> to_strings(const std::vector<Primitive>& prims);

}  // namespace rig::learn
