#include "planning_host/learn/learner.hpp"

#include <algorithm>
#include <map>
#include <tuple>

namespace rig::learn {

namespace {

// Spot where release(~...) put a block in the learner's model: the learner cannot
// predict which one the world picks, only that it is none of the excluded objects.
const char* const kElsewhere = "*";

// Above this many related facts only singles and pairs are formed (2^k grows fast).
constexpr std::size_t kMaxFactsForAllSubsets = 5;
constexpr int kMaxPlanDepth = 6;  // nesting of "clear this first" inside one plan
constexpr int kMaxReplans = 2;    // fresh plans for one experiment after a failed step
constexpr long kMaxSkips = 3;     // objects tried for one repeat before giving up

std::string roman(int n) {
  static const std::pair<int, const char*> kTable[] = {
      {50, "l"}, {40, "xl"}, {10, "x"}, {9, "ix"}, {5, "v"}, {4, "iv"}, {1, "i"}};
  std::string s;
  for (const auto& [v, r] : kTable)
    while (n >= v) s += r, n -= v;
  return s;
}

bool contains(const std::vector<Primitive>& plan, const Primitive& p) {
  return std::find(plan.begin(), plan.end(), p) != plan.end();
}

void push_unique(std::vector<std::string>& v, const std::string& s) {
  if (!s.empty() && std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
}

// The fact `lit` names for argument `arg`: the parameter positions get `arg`, the others
// the fillers (filler_b is unused for HOLDING).
Fact instantiate(const RuleLiteral& lit, const std::string& arg, const std::string& filler_a,
                 const std::string& filler_b) {
  auto value = [&](const Term& t, const std::string& filler) { return t.kind == TermKind::Param ? arg : filler; };
  Fact f{lit.rel, value(lit.a, filler_a), {}};
  if (lit.rel != Rel::Holding) f.b = value(lit.b, filler_b);
  return f;
}

}  // namespace

std::string_view criterion_name(Criterion c) {
  return c == Criterion::SimplestVerification ? "simplest-verification" : "generation-order";
}

std::vector<std::string> to_strings(const std::vector<Fact>& facts, bool negate) {
  std::vector<std::string> out;
  for (const auto& f : facts) out.push_back((negate ? "~" : "") + f.to_string());
  return out;
}

std::vector<std::string> to_strings(const std::vector<Primitive>& prims) {
  std::vector<std::string> out;
  for (const auto& p : prims) out.push_back(p.to_string());
  return out;
}

// ---------------------------------------------------------------------------------
// ExperimentPlanner: Table 1 on a model state.

void ExperimentPlanner::release_elsewhere(const std::string& also_excluded) {
  const auto held = model_.held();
  std::vector<std::string> excluded;
  push_unique(excluded, also_excluded);
  for (const auto& p : protect_)
    if (p != *held) push_unique(excluded, p);
  steps_.push_back(Primitive::release_except(excluded));
  model_.remove({Rel::Holding, *held, {}});
  model_.add({Rel::At, *held, kElsewhere});
}

std::vector<Primitive> ExperimentPlanner::steps() const {
  // release(~...) must not land on anything a later step lifts or puts a block on: the
  // world picks the spot, and the learner only controls the exclusions.
  std::vector<Primitive> out = steps_;
  std::string held = model_held_at_start_;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].kind == PrimKind::Liftup) {
      held = out[i].arg;
      continue;
    }
    if (out[i].anywhere())
      for (std::size_t j = i + 1; j < out.size(); ++j)
        if (out[j].arg != held) push_unique(out[i].excluded, out[j].arg);
    held.clear();
  }
  return out;
}

bool ExperimentPlanner::free_arm() {
  if (model_.held()) release_elsewhere({});
  return true;
}

bool ExperimentPlanner::hold(const std::string& x, int depth) {
  if (depth > kMaxPlanDepth) return false;
  if (model_.held() == x) return true;
  free_arm();
  for (int guard = 0; guard < kMaxPlanDepth; ++guard) {
    auto in_way = rules_.violations(PrimKind::Liftup, x, model_, /*tentative=*/true);
    std::erase_if(in_way, [](const Fact& f) { return f.rel == Rel::Holding; });
    if (in_way.empty()) break;
    if (!make_false(in_way.front(), depth + 1)) return false;
  }
  if (model_.held()) free_arm();
  if (const auto sup = model_.support_of(x)) model_.remove(*sup);
  steps_.push_back(Primitive::liftup(x));
  model_.add({Rel::Holding, x, {}});
  return true;
}

bool ExperimentPlanner::make_false(const Fact& f, int depth) {
  if (!model_.has(f)) return true;
  if (f.rel == Rel::Holding) {
    release_elsewhere({});
    return true;
  }
  if (!hold(f.a, depth)) return false;
  release_elsewhere(f.b);
  return true;
}

bool ExperimentPlanner::make_true(const Fact& f, int depth) {
  if (model_.has(f)) return true;
  if (f.rel == Rel::Holding) return hold(f.a, depth);
  for (int guard = 0; guard < kMaxPlanDepth; ++guard) {
    auto in_way = rules_.violations(PrimKind::Release, f.b, model_, /*tentative=*/true);
    std::erase_if(in_way, [&](const Fact& g) { return g.rel == Rel::Holding || g.a == f.a; });
    if (in_way.empty()) break;
    if (!make_false(in_way.front(), depth + 1)) return false;
  }
  if (!hold(f.a, depth)) return false;
  steps_.push_back(Primitive::release(f.b));
  model_.remove({Rel::Holding, f.a, {}});
  model_.add(f);
  return true;
}

// ---------------------------------------------------------------------------------
// Learner

Learner::Learner(Executor& executor, TraceSink* trace, LearnOptions options)
    : executor_(executor), trace_(trace), options_(options) {}

void Learner::emit(TraceEvent e) {
  if (trace_) trace_->emit(e);
}

RuleSet Learner::rules() const {
  // Anti-unification: instances of one primitive kind with the same relation and the
  // argument in the same positions form one literal; a position where the instances
  // disagree becomes a variable, an argument seen with two objects becomes a parameter.
  using Key = std::tuple<int, int, bool, bool>;
  std::map<Key, std::vector<const Instance*>> groups;
  std::vector<Key> order;
  for (const auto& in : instances_) {
    const Key k{static_cast<int>(in.kind), static_cast<int>(in.fact.rel), in.fact.a == in.arg,
                in.fact.rel != Rel::Holding && in.fact.b == in.arg};
    if (!groups.count(k)) order.push_back(k);
    groups[k].push_back(&in);
  }
  RuleSet out;
  for (const auto& k : order) {
    const auto& members = groups[k];
    const Instance& first = *members.front();
    RuleLiteral lit;
    lit.kind = first.kind;
    lit.rel = first.fact.rel;
    const bool one_arg = std::all_of(members.begin(), members.end(),
                                     [&](const Instance* m) { return m->arg == first.arg; });
    lit.arg_const = one_arg ? first.arg : "";
    auto position = [&](bool is_arg, auto get) {
      if (is_arg) return Term{TermKind::Param, {}};
      const bool same = std::all_of(members.begin(), members.end(),
                                    [&](const Instance* m) { return get(*m) == get(first); });
      return same ? Term{TermKind::Const, get(first)} : Term{TermKind::Forall, "v"};
    };
    lit.a = position(std::get<2>(k), [](const Instance& m) { return m.fact.a; });
    if (lit.rel != Rel::Holding) {
      lit.b = position(std::get<3>(k), [](const Instance& m) { return m.fact.b; });
      if (lit.a.kind == TermKind::Forall && lit.b.kind == TermKind::Forall) lit.b.name = "w";
    }
    out.add(lit);
  }
  return out;
}

std::vector<Fact> Learner::related_facts(const Primitive& p, const State& s) const {
  std::vector<Fact> out;
  for (const auto& f : s.facts()) {
    const bool arm = p.kind == PrimKind::Liftup && f.rel == Rel::Holding;
    const bool about_arg = f.mentions(p.arg) && (p.kind == PrimKind::Liftup || f.rel != Rel::Holding);
    if (arm || about_arg) out.push_back(f);
  }
  return out;
}

std::optional<std::vector<Primitive>> Learner::plan_verification(const std::vector<Fact>& h,
                                                                 const Primitive& p,
                                                                 const State& at_failure,
                                                                 const State& now) const {
  std::vector<std::string> protect;
  push_unique(protect, p.arg);
  for (const auto& f : h) {
    push_unique(protect, f.a);
    push_unique(protect, f.b);
  }
  // release(Y) can only be retried with the block it was to put down back in the arm.
  const auto retake = p.kind == PrimKind::Release ? at_failure.held() : std::nullopt;
  if (retake) push_unique(protect, *retake);
  for (const auto& o : outer_protect_) push_unique(protect, o);
  const RuleSet known = rules();
  ExperimentPlanner planner(now, known, protect);
  for (const auto& f : h)
    if (!planner.make_false(f)) return std::nullopt;
  if (retake && planner.model().held() != *retake && !planner.hold(*retake)) return std::nullopt;
  return planner.steps();
}

bool Learner::attempt(const Primitive& p, const std::string& purpose, int depth) {
  ++stats_.primitives;
  const bool ok = executor_.try_primitive(p);
  TraceEvent e{"execute", depth, {}};
  e.set("purpose", purpose).set("primitive", p.to_string()).set("ok", ok);
  emit(std::move(e));
  return ok;
}

bool Learner::run(const Primitive& p, const std::string& purpose, int depth) {
  if (attempt(p, purpose, depth)) return true;
  if (p.anywhere()) {
    // No spot outside the exclusions: give up the least important ones (the plan appends
    // "used later" objects after the ones the experiment is about), one at a time.
    Primitive fewer = p;
    while (fewer.excluded.size() > 1) {
      fewer.excluded.pop_back();
      if (attempt(fewer, purpose, depth)) return true;
    }
    return false;
  }
  if (depth > options_.max_depth || contains(in_progress_, p)) return false;
  return learn_precondition(p, depth);
}

bool Learner::learn_precondition(const Primitive& p, int depth) {
  ++stats_.failures;
  const State at_failure = executor_.observe();
  note_places(at_failure);
  const auto related = related_facts(p, at_failure);
  trace_failure(p, at_failure, related, depth);
  std::vector<Hypothesis> hyps = enumerate_hypotheses(related);
  for (Hypothesis& h : hyps) assess_hypothesis(h, p, at_failure, depth);
  const std::vector<std::size_t> order = rank_hypotheses(hyps, depth);
  in_progress_.push_back(p);
  for (const auto i : order)
    if (verify_hypothesis(hyps[i], p, at_failure, related, depth)) {
      in_progress_.pop_back();
      return true;
    }
  in_progress_.pop_back();
  record_unexplained(p, depth);
  return false;
}

void Learner::trace_failure(const Primitive& p, const State& at_failure, const std::vector<Fact>& related,
                            int depth) {
  TraceEvent e{"failure", depth, {}};
  e.set("primitive", p.to_string())
      .set("state", to_strings(at_failure.facts()))
      .set("related", to_strings(related));
  emit(std::move(e));
}

std::vector<Learner::Hypothesis> Learner::enumerate_hypotheses(const std::vector<Fact>& related) {
  // Every non-empty subset of the related facts, smallest first.
  std::vector<Hypothesis> hyps;
  const std::size_t k = related.size();
  const std::size_t max_size = k <= kMaxFactsForAllSubsets ? k : 2;
  for (std::size_t size = 1; size <= max_size; ++size) {
    std::vector<bool> pick(k, false);
    std::fill(pick.begin(), pick.begin() + static_cast<long>(size), true);
    do {
      Hypothesis h;
      h.label = roman(static_cast<int>(hyps.size()) + 1);
      for (std::size_t i = 0; i < k; ++i)
        if (pick[i]) h.facts.push_back(related[i]);
      hyps.push_back(std::move(h));
    } while (std::prev_permutation(pick.begin(), pick.end()));
  }
  return hyps;
}

void Learner::assess_hypothesis(Hypothesis& h, const Primitive& p, const State& at_failure, int depth) {
  h.plan = plan_verification(h.facts, p, at_failure, at_failure);
  h.contradiction = h.plan && contains(*h.plan, p);
  ++stats_.hypotheses;
  if (h.contradiction && options_.prune_contradictions) ++stats_.contradictions;
  TraceEvent e{"hypothesis", depth, {}};
  e.set("label", h.label)
      .set("primitive", p.to_string())
      .set("literals", to_strings(h.facts, true))
      .set("plan", h.plan ? to_strings(*h.plan) : std::vector<std::string>{})
      .set("cost", static_cast<long>(h.plan ? h.plan->size() : 0))
      .set("verdict", std::string(!h.plan ? "unplannable" : h.contradiction ? "contradiction" : "candidate"));
  emit(std::move(e));
}

std::vector<std::size_t> Learner::rank_hypotheses(const std::vector<Hypothesis>& hyps, int depth) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < hyps.size(); ++i)
    if (hyps[i].plan && (!hyps[i].contradiction || !options_.prune_contradictions)) order.push_back(i);
  if (options_.criterion == Criterion::SimplestVerification)
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return hyps[a].plan->size() < hyps[b].plan->size();
    });
  std::vector<std::string> labels;
  for (const auto i : order) labels.push_back(hyps[i].label);
  TraceEvent e{"ranking", depth, {}};
  e.set("criterion", std::string(criterion_name(options_.criterion))).set("order", labels);
  emit(std::move(e));
  return order;
}

bool Learner::verify_hypothesis(const Hypothesis& h, const Primitive& p, const State& at_failure,
                                const std::vector<Fact>& related, int depth) {
  // The world may have moved since the failure: plan again from what is there now.
  const auto plan = plan_verification(h.facts, p, at_failure, executor_.observe());
  if (!plan) {
    trace_outcome(h, "unplannable", "no plan from the present state", depth);
    return false;
  }
  if (contains(*plan, p) && options_.prune_contradictions) {
    trace_outcome(h, "contradiction", "the plan now needs " + p.to_string(), depth);
    return false;
  }
  ++stats_.verifications;
  trace_experiment(h, p, *plan, depth);
  const std::string failed_step = run_experiment(h, p, at_failure, *plan, depth);
  if (!failed_step.empty()) {
    trace_outcome(h, "inconclusive", "step " + failed_step + " failed", depth);
    return false;
  }
  const State before_retry = executor_.observe();
  if (!attempt(p, "retry", depth)) {
    trace_outcome(h, "refuted", p.to_string() + " still fails", depth);
    return false;
  }
  const std::vector<Fact> adopted = adopt_preconditions(p, related, before_retry);
  trace_outcome(h, "verified", p.to_string() + " succeeds", depth);
  TraceEvent e{"adopted", depth, {}};
  e.set("primitive", p.to_string()).set("literals", to_strings(adopted, true));
  emit(std::move(e));
  return true;
}

void Learner::trace_outcome(const Hypothesis& h, const std::string& what, const std::string& detail, int depth) {
  TraceEvent e{"outcome", depth, {}};
  e.set("label", h.label).set("outcome", what).set("detail", detail);
  emit(std::move(e));
}

void Learner::trace_experiment(const Hypothesis& h, const Primitive& p, const std::vector<Primitive>& plan,
                               int depth) {
  TraceEvent e{"experiment", depth, {}};
  e.set("number", static_cast<long>(stats_.verifications))
      .set("label", h.label)
      .set("plan", to_strings(plan))
      .set("primitive", p.to_string());
  emit(std::move(e));
}

std::string Learner::run_experiment(const Hypothesis& h, const Primitive& p, const State& at_failure,
                                    const std::vector<Primitive>& plan, int depth) {
  // Nested episodes started by a failing step must not bury what this one needs.
  const std::size_t outer_mark = outer_protect_.size();
  outer_protect_.push_back(p.arg);
  for (const auto& f : h.facts) {
    outer_protect_.push_back(f.a);
    if (!f.b.empty()) outer_protect_.push_back(f.b);
  }
  if (const auto held = at_failure.held(); held && p.kind == PrimKind::Release) outer_protect_.push_back(*held);
  const std::string failed_step = run_with_replans(h, p, at_failure, plan, depth);
  outer_protect_.resize(outer_mark);
  return failed_step;
}

std::string Learner::run_with_replans(const Hypothesis& h, const Primitive& p, const State& at_failure,
                                      std::vector<Primitive> steps, int depth) {
  for (int replans = 0;; ++replans) {
    const std::string failed_step = run_until_failure(steps, depth + 1);
    if (failed_step.empty() || replans >= kMaxReplans) return failed_step;
    // The world moved in a way the plan did not foresee (release(~P) chose a spot, or a
    // nested episode moved blocks): plan the rest again from what is there now.
    auto again = plan_verification(h.facts, p, at_failure, executor_.observe());
    if (!again || (contains(*again, p) && options_.prune_contradictions)) return failed_step;
    TraceEvent e{"replan", depth, {}};
    e.set("label", h.label).set("after", failed_step).set("plan", to_strings(*again));
    emit(std::move(e));
    steps = std::move(*again);
  }
}

std::string Learner::run_until_failure(const std::vector<Primitive>& steps, int depth) {
  for (const auto& step : steps)
    if (!run(step, "experiment", depth)) return step.to_string();
  return {};
}

std::vector<Fact> Learner::adopt_preconditions(const Primitive& p, const std::vector<Fact>& related,
                                               const State& before_retry) {
  std::vector<Fact> adopted;
  for (const auto& f : related)
    if (!before_retry.has(f)) adopted.push_back(f);
  for (const auto& f : adopted) {
    const Instance in{p.kind, p.arg, f};
    const bool dup = std::any_of(instances_.begin(), instances_.end(), [&](const Instance& o) {
      return o.kind == in.kind && o.arg == in.arg && o.fact == in.fact;
    });
    if (!dup) instances_.push_back(in);
  }
  if (adopted.size() > 1) adoptions_.push_back({p, adopted});
  return adopted;
}

void Learner::record_unexplained(const Primitive& p, int depth) {
  all_explained_ = false;
  TraceEvent e{"unexplained", depth, {}};
  e.set("primitive", p.to_string());
  emit(std::move(e));
}

std::optional<std::vector<Primitive>> Learner::plan_setup(PrimKind kind, const std::string& arg,
                                                        const Fact& violating,
                                                        const std::vector<std::string>& protect) const {
  const RuleSet known = rules();
  ExperimentPlanner planner(executor_.observe(), known, protect);
  bool ok = planner.make_true(violating);
  // Every other literal known for this primitive must hold, so that only `violating`
  // can make the try fail.
  for (int guard = 0; ok && guard < 8; ++guard) {
    auto others = known.violations(kind, arg, planner.model(), /*tentative=*/true);
    std::erase_if(others, [&](const Fact& f) { return f == violating || f.rel == Rel::Holding; });
    if (others.empty()) break;
    ok = planner.make_false(others.front());
  }
  if (ok && kind == PrimKind::Release) {
    // release(Y) is tried with some other block in the arm.
    const auto held = planner.model().held();
    if (!held || contains_name(protect, *held)) {
      std::string h;
      for (const auto& b : blocks_)
        if (h.empty() && !contains_name(protect, b)) h = b;
      ok = !h.empty() && planner.hold(h);
    }
  }
  if (!ok || !planner.model().has(violating)) return std::nullopt;
  return planner.steps();
}

Learner::RepeatResult Learner::repeat_with(PrimKind kind, const std::string& arg,
                                           const Fact& violating, const std::string& stage) {
  const Primitive target{kind, arg, {}};
  auto skipped = [&](const std::string& why) {
    TraceEvent e{"repeat_skipped", 0, {}};
    e.set("stage", stage).set("detail", target.to_string() + " with " + violating.to_string() + ": " + why);
    emit(std::move(e));
  };
  std::vector<std::string> protect{arg, violating.a};
  push_unique(protect, violating.b);
  for (const auto& o : outer_protect_) push_unique(protect, o);
  auto plan = plan_setup(kind, arg, violating, protect);
  if (!plan) {
    skipped("no setup plan");
    return RepeatResult::Skipped;
  }
  ++stats_.repeats;
  {
    TraceEvent e{"repeat", 0, {}};
    e.set("stage", stage)
        .set("primitive", target.to_string())
        .set("fact", violating.to_string())
        .set("plan", to_strings(*plan));
    emit(std::move(e));
  }
  const std::size_t outer_mark = outer_protect_.size();
  outer_protect_.insert(outer_protect_.end(), protect.begin(), protect.end());
  bool ready = false;
  for (int attempt_no = 0; !ready && plan && attempt_no <= kMaxReplans; ++attempt_no) {
    if (attempt_no > 0) {
      TraceEvent e{"replan", 0, {}};
      e.set("label", "setup").set("plan", to_strings(*plan));
      emit(std::move(e));
    }
    bool steps_ok = true;
    for (const auto& step : *plan)
      if (steps_ok && !run(step, "setup", 1)) steps_ok = false;
    // The world may have put things elsewhere than the plan assumed: check, plan again.
    ready = steps_ok && executor_.observe().has(violating);
    if (!ready) plan = plan_setup(kind, arg, violating, protect);
  }
  outer_protect_.resize(outer_mark);
  if (!ready) {
    skipped("the setup could not put " + violating.to_string() + " in place");
    return RepeatResult::Skipped;
  }
  if (attempt(target, "repeat", 0)) {
    skipped(target.to_string() + " succeeded: not confirmed");
    return RepeatResult::Succeeded;
  }
  learn_precondition(target, 0);
  return RepeatResult::Failed;
}

void Learner::note_places(const State& s) {
  for (const auto& f : s.facts())
    if (f.rel == Rel::At) push_unique(places_, f.b);
}

bool Learner::contains_name(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

void Learner::generalise(const std::vector<Action>& goal) {
  trace_rules(goal, "instance");
  if (!options_.generalise) return;
  if (minimise_conjunctions()) trace_rules(goal, "minimised");

  std::vector<std::string> goal_args;
  for (const auto& a : goal)
    for (const auto& o : a.args) goal_args.push_back(o);
  // Stage 1: other objects in place of the constants (A, C -> X, Y).
  run_repeat_stage(goal, "objects", [&](const RuleLiteral& lit) { return object_trials(lit, goal_args); });
  // Stage 2: another argument (B, D -> M, N).
  run_repeat_stage(goal, "arguments", [&](const RuleLiteral& lit) { return argument_trials(lit); });
}

void Learner::trace_rules(const std::vector<Action>& goal, const std::string& stage) {
  const RuleSet r = rules();
  std::vector<std::string> seen;
  for (const auto& a : goal) {
    const std::string rule = r.describe(a);
    if (contains_name(seen, rule)) continue;
    seen.push_back(rule);
    TraceEvent e{"rule", 0, {}};
    e.set("stage", stage).set("action", a.to_string()).set("rule", rule);
    emit(std::move(e));
  }
}

bool Learner::minimise_conjunctions() {
  // Stage 0: a conjunction adopted from one experiment may contain side effects of its
  // plan. Each literal is tried alone (it violated, the others kept); if the primitive
  // then succeeds, that literal is dropped.
  const auto conjunctions = adoptions_;  // the repeats may adopt more
  for (const auto& [p, facts] : conjunctions) {
    for (const auto& f : facts) {
      if (repeat_with(p.kind, p.arg, f, "minimise") != RepeatResult::Succeeded) continue;
      // Clang 14 cannot capture a structured binding: take it through an init-capture.
      std::erase_if(instances_, [&, &prim = p](const Instance& in) {
        return in.kind == prim.kind && in.arg == prim.arg && in.fact == f;
      });
      TraceEvent e{"dropped", 0, {}};
      e.set("primitive", p.to_string()).set("literal", "~" + f.to_string());
      emit(std::move(e));
    }
  }
  return !conjunctions.empty();
}

void Learner::run_repeat_stage(const std::vector<Action>& goal, const std::string& stage,
                               const std::function<std::vector<std::optional<Trial>>(const RuleLiteral&)>& trials_for) {
  const RuleSet stage_rules = rules();
  for (const auto& lit : stage_rules.literals()) {
    if (lit.arg_const.empty()) continue;
    run_trials(lit.kind, trials_for(lit), stage);
  }
  trace_rules(goal, stage);
}

void Learner::run_trials(PrimKind kind, const std::vector<std::optional<Trial>>& trials, const std::string& stage) {
  int tried = 0;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (!trials[i]) continue;
    // One repeat that ran is the paper's; a skipped one gives way to the next object.
    if (repeat_with(kind, trials[i]->arg, trials[i]->fact, stage) != RepeatResult::Skipped) ++tried;
    if (!options_.exhaustive_generalisation && (tried == 1 || static_cast<long>(i) >= kMaxSkips)) break;
  }
}

std::vector<std::optional<Learner::Trial>> Learner::object_trials(const RuleLiteral& lit,
                                                                  const std::vector<std::string>& goal_args) {
  const Term* constant = lit.a.kind == TermKind::Const ? &lit.a
                         : (lit.rel != Rel::Holding && lit.b.kind == TermKind::Const) ? &lit.b
                                                                                        : nullptr;
  if (!constant) return {};
  // Prefer objects the goal does not name (the paper puts C in place of A, not D).
  const auto& pool = contains_name(places_, constant->name) ? places_ : blocks_;
  std::vector<std::string> others, goal_objects;
  for (const auto& b : pool)
    if (b != lit.arg_const && b != constant->name && !contains_name(goal_args, b)) others.push_back(b);
  for (const auto& b : pool)
    if (b != lit.arg_const && b != constant->name && contains_name(goal_args, b)) goal_objects.push_back(b);
  others.insert(others.end(), goal_objects.begin(), goal_objects.end());
  if (others.empty()) {
    TraceEvent e{"repeat_skipped", 0, {}};
    e.set("stage", std::string("objects")).set("detail", std::string("no other object for ") + constant->name);
    emit(std::move(e));
  }
  std::vector<std::optional<Trial>> trials;
  for (const auto& other : others) {
    const std::string fa = lit.a.kind == TermKind::Const && &lit.a == constant ? other : lit.a.name;
    const std::string fb = &lit.b == constant ? other : lit.b.name;
    trials.push_back(Trial{lit.arg_const, instantiate(lit, lit.arg_const, fa, fb)});
  }
  return trials;
}

std::vector<std::optional<Learner::Trial>> Learner::argument_trials(const RuleLiteral& lit) const {
  // A place argument is repeated with another place, a block argument with a block.
  const auto& pool = contains_name(places_, lit.arg_const) ? places_ : blocks_;
  std::vector<std::optional<Trial>> trials;
  for (const auto& arg : pool) {
    if (arg == lit.arg_const) continue;
    std::string filler;
    for (const auto& b : blocks_)
      if (filler.empty() && b != arg) filler = b;
    const std::string fa = lit.a.kind == TermKind::Const ? lit.a.name : filler;
    const std::string fb = lit.b.kind == TermKind::Const ? lit.b.name : filler;
    // A candidate the literal's fixed objects already name is passed over (it keeps its place).
    if (fa == arg || (lit.rel != Rel::Holding && fb == arg && lit.b.kind != TermKind::Param))
      trials.push_back(std::nullopt);
    else
      trials.push_back(Trial{arg, instantiate(lit, arg, fa, fb)});
  }
  return trials;
}

LearnResult Learner::learn(const std::vector<Action>& goal) {
  const State start = executor_.observe();
  blocks_ = start.blocks();
  note_places(start);
  for (const auto& a : goal)
    for (const auto& o : a.args)
      if (!contains_name(blocks_, o)) push_unique(places_, o);
  {
    std::vector<std::string> goal_text, expansion;
    for (const auto& a : goal) {
      goal_text.push_back(a.to_string());
      for (const auto& p : a.expansion()) expansion.push_back(p.to_string());
    }
    std::string g;
    for (const auto& s : goal_text) g += (g.empty() ? "" : " ") + s;
    TraceEvent e{"goal", 0, {}};
    e.set("goal", g).set("expansion", expansion).set("state", to_strings(start.facts()));
    emit(std::move(e));
  }
  LearnResult result;
  result.goal_achieved = true;
  for (const auto& a : goal)
    for (const auto& p : a.expansion())
      if (result.goal_achieved && !run(p, "goal", 0)) result.goal_achieved = false;
  if (result.goal_achieved) generalise(goal);
  result.rules = rules();
  result.stats = stats_;
  result.all_failures_explained = all_explained_;
  TraceEvent e{"summary", 0, {}};
  e.set("goal_achieved", result.goal_achieved)
      .set("experiments", static_cast<long>(stats_.experiments()))
      .set("verifications", static_cast<long>(stats_.verifications))
      .set("repeats", static_cast<long>(stats_.repeats))
      .set("primitives", static_cast<long>(stats_.primitives))
      .set("hypotheses", static_cast<long>(stats_.hypotheses))
      .set("contradictions", static_cast<long>(stats_.contradictions))
      .set("failures", static_cast<long>(stats_.failures));
  emit(std::move(e));
  return result;
}

}  // namespace rig::learn
