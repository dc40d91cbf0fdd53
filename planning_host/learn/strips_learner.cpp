#include "planning_host/learn/strips_learner.hpp"

#include <algorithm>
#include <functional>
#include <optional>

namespace rig::learn {

using strips::GroundLiteral;
using SState = strips::State;

namespace {

constexpr int kMaxReplans = 2;
constexpr int kMaxRounds = 10;      // hypothesis rounds of one episode
constexpr std::size_t kMaxConjunction = 4;  // literals a conjunction hypothesis grows to
constexpr int kMaxEpisodeTries = 8; // verifications of one episode (learner; baseline: all)
constexpr int kMaxGoalRounds = 12;
constexpr int kMaxPasses = 4;       // step-3 passes over the actions
constexpr int kMaxFinishRounds = 400;  // plans of the last phase (each ends at the goal or teaches)

std::string roman(std::size_t i) {
  static const char* const kNames[] = {"i", "ii", "iii", "iv", "v", "vi", "vii", "viii", "ix", "x"};
  return i < 10 ? kNames[i] : std::to_string(i + 1);
}

bool same_literal(const GroundLiteral& a, const GroundLiteral& b) {
  return a.atom == b.atom && a.positive == b.positive && (a.atom >= 0 || a.value == b.value);
}

bool contains(const std::vector<GroundLiteral>& v, const GroundLiteral& l) {
  return std::any_of(v.begin(), v.end(), [&](const GroundLiteral& x) { return same_literal(x, l); });
}

std::vector<pddl::Literal> sorted(std::vector<pddl::Literal> v) {
  std::sort(v.begin(), v.end(), [](const pddl::Literal& a, const pddl::Literal& b) {
    return a.to_string() < b.to_string();
  });
  return v;
}

}  // namespace

StripsLearner::StripsLearner(const strips::Task& task, strips::ActionExecutor& executor, std::ostream* trace,
                             StripsLearnOptions options)
    : task_(task), executor_(executor), trace_(trace), options_(options) {
  build_candidates();
  now_ = executor_.observe();
  start_ = now_;
}

const char* to_string(GoalStatus s) {
  switch (s) {
    case GoalStatus::Reached: return "reached";
    case GoalStatus::NoPlan: return "no plan exists";
    case GoalStatus::DeadEnd: return "unreachable from the present state";
    case GoalStatus::Budget: return "experiment budget spent";
    case GoalStatus::SearchLimit: return "undecided within the search limit";
  }
  return "?";
}

void StripsLearner::build_candidates() {
  const auto& d = task_.domain();
  know_.resize(d.actions.size());
  for (std::size_t a = 0; a < d.actions.size(); ++a) {
    auto& k = know_[a];
    std::vector<pddl::Typed> terms = d.actions[a].params;
    terms.insert(terms.end(), d.constants.begin(), d.constants.end());
    for (const auto& p : d.predicates) {
      std::vector<std::string> args(p.params.size());
      std::function<void(std::size_t)> rec = [&](std::size_t i) {
        if (i == args.size()) {
          for (const bool pos : {true, false}) k.candidates.push_back({pos, {p.name, args}});
          return;
        }
        for (const auto& t : terms)
          if (d.is_subtype(t.type, p.params[i].type)) {
            args[i] = t.name;
            rec(i + 1);
          }
      };
      rec(0);
    }
    const auto& ps = d.actions[a].params;
    for (std::size_t i = 0; i < ps.size(); ++i)
      for (std::size_t j = i + 1; j < ps.size(); ++j)
        if (d.is_subtype(ps[i].type, ps[j].type) || d.is_subtype(ps[j].type, ps[i].type))
          for (const bool pos : {true, false}) k.candidates.push_back({pos, {"=", {ps[i].name, ps[j].name}}});
    // Candidates come in pairs (positive, negative): the opposite of c is c ^ 1.
    k.fixed.assign(k.candidates.size(), 0);
    for (std::size_t c = 0; c < k.candidates.size(); ++c) {
      const std::string& pred = k.candidates[c].atom.pred;
      k.fixed[c] = pred == "=" || std::none_of(d.actions.begin(), d.actions.end(), [&](const pddl::ActionSchema& act) {
                     return std::any_of(act.effect.begin(), act.effect.end(),
                                        [&](const pddl::Literal& e) { return e.atom.pred == pred; });
                   });
    }
    k.possible.assign(k.candidates.size(), 1);
    k.necessary.assign(k.candidates.size(), 0);
    k.untestable.assign(k.candidates.size(), 0);
  }
  grounded_.resize(task_.actions().size());
  for (std::size_t g = 0; g < task_.actions().size(); ++g) {
    const auto& k = know_[static_cast<std::size_t>(task_.actions()[g].schema)];
    for (const auto& c : k.candidates) grounded_[g].push_back(task_.ground(c, static_cast<int>(g)));
  }
}

void StripsLearner::say(int depth, const std::string& line) {
  if (trace_) *trace_ << std::string(static_cast<std::size_t>(2 * depth), ' ') << line << "\n";
}

std::string StripsLearner::lit_text(const GroundLiteral& l) const {
  if (l.atom < 0) return l.value ? "(true)" : "(false)";
  const std::string a = task_.atom(l.atom).to_string();
  return l.positive ? a : "(not " + a + ")";
}

const strips::Model& StripsLearner::known_model() {
  if (!known_dirty_) return known_;
  known_.assign(task_.actions().size(), {});
  for (std::size_t g = 0; g < task_.actions().size(); ++g) {
    const auto& k = know_[static_cast<std::size_t>(task_.actions()[g].schema)];
    for (const auto& clause : k.clauses) {
      strips::Clause ground;
      for (const int c : clause) ground.push_back(grounded_[g][static_cast<std::size_t>(c)]);
      known_[g].push_back(std::move(ground));
    }
    // A literal no experiment can change (an equality, or a predicate no action's effect
    // touches), false under g's binding: a failure of g there teaches nothing a state could
    // fix, so plans avoid g while the literal is possible and its opposite has been excluded
    // (a (not (= ?a ?b)) from the start: bindings of equal objects are the odd ones). Step 3
    // tries such bindings on purpose. The baseline plans without this.
    if (options_.exhaustive) continue;
    for (std::size_t c = 0; c < k.candidates.size(); ++c) {
      const GroundLiteral& l = grounded_[g][c];
      const bool odd_binding = l.atom < 0 && !k.candidates[c].positive;
      if (k.possible[c] && k.fixed[c] && !l.holds(now_) && (odd_binding || !k.possible[c ^ 1]))
        known_[g].push_back({l});
    }
  }
  known_dirty_ = false;
  return known_;
}

strips::Model StripsLearner::relaxed_model() const {
  strips::Model m(task_.actions().size());
  for (std::size_t g = 0; g < task_.actions().size(); ++g) {
    const auto& k = know_[static_cast<std::size_t>(task_.actions()[g].schema)];
    for (const auto& clause : k.clauses) {
      strips::Clause ground;
      for (const int c : clause) ground.push_back(grounded_[g][static_cast<std::size_t>(c)]);
      m[g].push_back(std::move(ground));
    }
  }
  return m;
}

strips::Model StripsLearner::safe_model() const {
  strips::Model m(task_.actions().size());
  for (std::size_t g = 0; g < task_.actions().size(); ++g) {
    const auto& k = know_[static_cast<std::size_t>(task_.actions()[g].schema)];
    for (std::size_t c = 0; c < k.candidates.size(); ++c)
      if (k.possible[c]) m[g].push_back({grounded_[g][c]});
  }
  return m;
}

std::optional<std::vector<int>> StripsLearner::plan_goal(const std::vector<GroundLiteral>& goal, bool* exhausted) {
  const auto distance = [&](const SState& s) { return strips::unsatisfied(goal, s); };
  if (auto plan = strips::search(task_, known_model(), now_, distance, options_.goal_limits)) return plan;
  if (options_.exhaustive) return strips::search(task_, known_model(), now_, distance, options_.goal_limits, -1, exhausted);
  // The known model also avoids bindings whose fixed literals are only suspected: without
  // that preference the plan may still exist.
  return strips::search(task_, relaxed_model(), now_, distance, options_.goal_limits, -1, exhausted);
}

void StripsLearner::observe_success(int g, const SState& s) {
  auto& k = know_[static_cast<std::size_t>(task_.actions()[static_cast<std::size_t>(g)].schema)];
  k.succeeded = true;
  for (std::size_t c = 0; c < k.candidates.size(); ++c)
    if (k.possible[c] && !grounded_[static_cast<std::size_t>(g)][c].holds(s)) k.possible[c] = 0;
  propagate();
}

void StripsLearner::observe_failure(int g, const SState& s) {
  auto& k = know_[static_cast<std::size_t>(task_.actions()[static_cast<std::size_t>(g)].schema)];
  std::vector<int> clause;
  for (std::size_t c = 0; c < k.candidates.size(); ++c)
    if (k.possible[c] && !grounded_[static_cast<std::size_t>(g)][c].holds(s)) clause.push_back(static_cast<int>(c));
  if (std::find(k.clauses.begin(), k.clauses.end(), clause) == k.clauses.end()) k.clauses.push_back(std::move(clause));
  known_dirty_ = true;
  propagate();
}

void StripsLearner::propagate() {
  known_dirty_ = true;  // clauses shrink with `possible`
  for (std::size_t a = 0; a < know_.size(); ++a) {
    auto& k = know_[a];
    for (auto& clause : k.clauses) {
      clause.erase(std::remove_if(clause.begin(), clause.end(),
                                  [&](int c) { return !k.possible[static_cast<std::size_t>(c)]; }),
                   clause.end());
      if (clause.empty()) {
        if (consistent_) say(0, "INCONSISTENT: a failure of " + task_.domain().actions[a].name +
                                    " that no STRIPS precondition explains");
        consistent_ = false;
      } else if (clause.size() == 1 && !k.necessary[static_cast<std::size_t>(clause[0])]) {
        k.necessary[static_cast<std::size_t>(clause[0])] = 1;
        known_dirty_ = true;
        say(0, "proved: " + task_.domain().actions[a].name + " needs " +
                   k.candidates[static_cast<std::size_t>(clause[0])].to_string());
      }
    }
  }
}

bool StripsLearner::execute(int g, const std::string& purpose, int depth) {
  const SState before = now_;
  const bool ok = executor_.try_action(g);
  ++stats_.primitives;
  now_ = executor_.observe();
  say(depth, purpose + " " + task_.action_name(g) + (ok ? " ok" : " FAILS"));
  if (ok) observe_success(g, before);
  else observe_failure(g, before);
  return ok;
}

bool StripsLearner::run_plan(const std::vector<int>& plan, const std::string& purpose, int depth) {
  for (const int g : plan) {
    // After the goal (guard_goal_), also the steps of episodes nested in a test: none that
    // could leave the goal unreachable under the safe model.
    if (guard_goal_ && !goal_stays_reachable({}, g)) {
      say(depth, purpose + " " + task_.action_name(g) + " not tried: it could leave the goal unreachable");
      return false;
    }
    if (execute(g, purpose, depth)) continue;
    if (depth < options_.max_depth && std::find(in_episode_.begin(), in_episode_.end(), g) == in_episode_.end())
      episode(g, depth + 1);
    return false;
  }
  return true;
}

bool StripsLearner::run_with_replans(std::optional<std::vector<int>> first,
                                     const std::function<std::optional<std::vector<int>>()>& replan,
                                     const std::string& purpose, int depth) {
  for (int attempt = 0; attempt <= kMaxReplans; ++attempt) {
    const auto plan = attempt == 0 && first ? first : replan();
    if (!plan) return false;
    if (run_plan(*plan, purpose, depth)) return true;
    say(depth, "a " + purpose + " step failed: re-planning from the present state");
  }
  return false;
}

std::vector<StripsLearner::Hypothesis> StripsLearner::hypotheses(int g, const std::vector<GroundLiteral>& kept,
                                                                 const std::vector<GroundLiteral>& excluded,
                                                                 int depth) {
  const auto& k = know_[static_cast<std::size_t>(task_.actions()[static_cast<std::size_t>(g)].schema)];
  std::vector<Hypothesis> out;
  for (std::size_t c = 0; c < k.candidates.size(); ++c) {
    const GroundLiteral& l = grounded_[static_cast<std::size_t>(g)][c];
    if (!k.possible[c] || l.holds(now_) || l.atom < 0 || contains(excluded, l)) continue;
    GroundLiteral opposite = l;
    opposite.positive = !l.positive;
    if (contains(kept, opposite)) continue;  // would undo what this conjunction keeps
    if (std::any_of(out.begin(), out.end(), [&](const Hypothesis& h) { return same_literal(h.lit, l); })) continue;
    out.push_back({l, lit_text(l), {}, now_, "candidate"});
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    auto& h = out[i];
    std::vector<GroundLiteral> want = kept;
    want.push_back(h.lit);
    const auto plan = strips::search(task_, known_model(), now_, [&](const SState& s) { return strips::unsatisfied(want, s); },
                                     options_.experiment_limits, g);
    const SState after = task_.apply(now_, g);
    if (plan) h.plan = *plan;
    else h.verdict = h.lit.holds(after) ? "contradiction" : "unplannable";
    ++stats_.hypotheses;
    stats_.contradictions += h.verdict == "contradiction";
    std::string line = "(" + roman(i) + ") " + h.text + ": ";
    if (h.verdict == "candidate") {
      line += "verification";
      for (const int s : h.plan) line += " " + task_.action_name(s);
      line += " (" + std::to_string(h.plan.size()) + " steps)";
    } else {
      line += h.verdict == "contradiction" ? "only " + task_.action_name(g) + " itself makes it true: contradiction"
                                           : "no plan makes it true: unplannable";
    }
    say(depth, line);
  }
  std::stable_sort(out.begin(), out.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return (a.verdict == "candidate") > (b.verdict == "candidate") ||
           ((a.verdict == "candidate") == (b.verdict == "candidate") && a.plan.size() < b.plan.size());
  });
  return out;
}

StripsLearner::Outcome StripsLearner::verify(int g, const Hypothesis& h, const std::vector<GroundLiteral>& kept, int depth) {
  ++stats_.verifications;
  std::vector<GroundLiteral> want = kept;
  want.push_back(h.lit);
  say(depth, "experiment " + std::to_string(stats_.verifications) + ": make " + h.text + " true, then retry " +
                 task_.action_name(g));
  return experiment_then_retry(
      g, now_ == h.planned_from ? std::optional<std::vector<int>>(h.plan) : std::nullopt,
      [&] {
        return strips::search(task_, known_model(), now_, [&](const SState& s) { return strips::unsatisfied(want, s); },
                              options_.experiment_limits, g);
      },
      depth);
}

StripsLearner::Outcome StripsLearner::experiment_then_retry(
    int g, std::optional<std::vector<int>> plan, const std::function<std::optional<std::vector<int>>()>& replan,
    int depth) {
  const bool ran = run_with_replans(std::move(plan), replan, "experiment", depth);
  if (!ran || (guard_goal_ && !goal_stays_reachable({}, g))) {
    say(depth, "-> inconclusive: the experiment could not be run");
    return Outcome::Inconclusive;
  }
  const bool ok = execute(g, "retry", depth);
  say(depth, ok ? "-> verified" : "-> refuted (still fails)");
  return ok ? Outcome::Verified : Outcome::Refuted;
}

StripsLearner::Outcome StripsLearner::verify_joint(int g, const std::vector<Hypothesis>& hyps,
                                                   const std::vector<GroundLiteral>& kept,
                                                   std::vector<GroundLiteral>& joined, int depth) {
  auto plan_for = [&](const std::vector<GroundLiteral>& want) {
    return strips::search(task_, known_model(), now_, [&](const SState& s) { return strips::unsatisfied(want, s); },
                          options_.experiment_limits, g);
  };
  joined = kept;
  std::optional<std::vector<int>> plan;
  std::vector<std::string> names;
  for (const auto& h : hyps) {
    if (h.verdict != "candidate") continue;
    std::vector<GroundLiteral> want = joined;
    want.push_back(h.lit);
    auto p = names.empty() && now_ == h.planned_from ? std::optional<std::vector<int>>(h.plan) : plan_for(want);
    if (!p) continue;  // not together with the simpler ones: a later round's
    joined = std::move(want);
    plan = std::move(p);
    names.push_back(h.text);
  }
  if (!plan) return Outcome::Inconclusive;
  ++stats_.verifications;
  std::string what = names.front();
  for (std::size_t i = 1; i < names.size(); ++i) what += (i + 1 == names.size() ? " and " : ", ") + names[i];
  say(depth, "experiment " + std::to_string(stats_.verifications) + ": make " + what +
                 (names.size() > 1 ? " true together" : " true") + ", then retry " + task_.action_name(g));
  return experiment_then_retry(g, plan, [&] { return plan_for(joined); }, depth);
}

void StripsLearner::drop_settled(int g, std::vector<GroundLiteral>& kept) const {
  const auto& k = know_[static_cast<std::size_t>(task_.actions()[static_cast<std::size_t>(g)].schema)];
  std::erase_if(kept, [&](const GroundLiteral& l) {
    for (std::size_t c = 0; c < k.candidates.size(); ++c)
      if (k.possible[c] && same_literal(grounded_[static_cast<std::size_t>(g)][c], l)) return false;
    return true;  // no reading of it is possible any more: no reason to keep it true
  });
}

bool StripsLearner::episode(int g, int depth) {
  ++stats_.failures;
  in_episode_.push_back(g);
  say(depth, "failure of " + task_.action_name(g) + " in " + task_.to_string(now_));
  std::vector<GroundLiteral> kept, excluded;
  int tries = 0;
  bool learned = false;
  for (int round = 0; round < kMaxRounds && !learned && budget_left(); ++round) {
    drop_settled(g, kept);
    if (!kept.empty()) {
      std::string k = "keeping";
      for (const auto& l : kept) k += " " + lit_text(l);
      say(depth, k + ", one more literal:");
    }
    auto hyps = hypotheses(g, kept, excluded, depth);
    bool grew = false;
    if (!options_.exhaustive) {  // one experiment tests every candidate one plan makes true
      if (tries >= kMaxEpisodeTries || !budget_left()) break;
      std::vector<GroundLiteral> joined;
      ++tries;
      const Outcome out = verify_joint(g, hyps, kept, joined, depth);
      if (out == Outcome::Verified) {
        learned = true;
        break;
      }
      if (out == Outcome::Refuted && joined.size() > kept.size()) {
        kept = std::move(joined);
        grew = true;
      }
      if (!grew) {  // nothing more to make true with these kept: begin without the first
        if (kept.empty()) break;
        excluded.push_back(kept.front());
        say(depth, "dropping " + lit_text(kept.front()) + " and starting again");
        kept.clear();
      }
      continue;
    }
    for (const auto& h : hyps) {
      if (h.verdict != "candidate" || !budget_left()) continue;
      if (!options_.exhaustive && tries >= kMaxEpisodeTries) break;
      ++tries;
      const Outcome out = verify(g, h, kept, depth);
      if (out == Outcome::Verified) {
        learned = true;
        if (!options_.exhaustive) break;
        continue;  // baseline: verify the next hypothesis from here too
      }
      if (out == Outcome::Refuted && !options_.exhaustive) {  // keep it true, add one more literal
        kept.push_back(h.lit);
        grew = true;
        break;
      }
    }
    if (learned || (!options_.exhaustive && tries >= kMaxEpisodeTries)) break;
    if (!grew || kept.size() >= kMaxConjunction) {  // this start led nowhere: begin without it
      if (kept.empty()) break;
      excluded.push_back(kept.front());
      say(depth, "dropping " + lit_text(kept.front()) + " and starting again");
      kept.clear();
    }
  }
  in_episode_.pop_back();
  if (!learned) say(depth, "unexplained: " + task_.action_name(g));
  return learned;
}

bool StripsLearner::pursue_goal(const std::vector<GroundLiteral>& goal) {
  for (int round = 0; round < kMaxGoalRounds; ++round) {
    if (strips::satisfied(goal, now_)) return true;
    if (!budget_left()) return false;
    const auto plan = plan_goal(goal, nullptr);
    if (!plan) {
      say(0, "no plan for the goal with what is known: testing literals first");
      return false;
    }
    std::string line = "plan for the goal:";
    for (const int g : *plan) line += " " + task_.action_name(g);
    say(0, line);
    for (const int g : *plan) {
      if (execute(g, "goal", 0)) continue;
      episode(g, 1);
      break;
    }
  }
  return strips::satisfied(goal, now_);
}

int StripsLearner::test_distance(int schema, int c, const SState& s, int* best_g) const {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  int best = 1 << 20;
  for (const int g : task_.of_schema(schema)) {
    const auto& lits = grounded_[static_cast<std::size_t>(g)];
    int d = lits[static_cast<std::size_t>(c)].holds(s) ? 1 : 0;
    if (d && lits[static_cast<std::size_t>(c)].atom < 0) continue;  // an equality no state changes
    for (std::size_t o = 0; o < k.candidates.size() && d < best; ++o)
      if (static_cast<int>(o) != c && k.possible[o] && !lits[o].holds(s)) ++d;
    if (d < best) {
      best = d;
      if (best_g) *best_g = g;
    }
  }
  return best;
}

bool StripsLearner::goal_stays_reachable(const std::vector<int>& plan, int last) const {
  if (!guard_goal_) return true;
  // What would be known if every step so far succeeded (a success excludes every literal
  // false before it): the safe model of that knowledge must reach the goal from each state.
  std::vector<std::vector<char>> possible;
  for (const auto& k : know_) possible.push_back(k.possible);
  const auto reachable = [&](const SState& s) {
    if (strips::satisfied(*guard_goal_, s)) return true;
    strips::Model safe(task_.actions().size());
    for (std::size_t g = 0; g < task_.actions().size(); ++g) {
      const auto& poss = possible[static_cast<std::size_t>(task_.actions()[g].schema)];
      for (std::size_t c = 0; c < poss.size(); ++c)
        if (poss[c]) safe[g].push_back({grounded_[g][c]});
    }
    return strips::search(task_, safe, s, [&](const SState& x) { return strips::unsatisfied(*guard_goal_, x); },
                          {10 * options_.experiment_limits.max_nodes, 2})
        .has_value();
  };
  const auto succeed = [&](SState& s, int g) {
    auto& poss = possible[static_cast<std::size_t>(task_.actions()[static_cast<std::size_t>(g)].schema)];
    for (std::size_t c = 0; c < poss.size(); ++c)
      if (!grounded_[static_cast<std::size_t>(g)][c].holds(s)) poss[c] = 0;
    s = task_.apply(s, g);
  };
  // A step may fail (the world then stays where it was) or succeed: every prefix's state.
  SState s = now_;
  for (const int g : plan) {
    succeed(s, g);
    if (!reachable(s)) return false;
  }
  if (last < 0) return true;
  succeed(s, last);
  return reachable(s);
}

void StripsLearner::probe(int schema) {
  ++stats_.probes;
  int g = -1;
  for (const int cand : task_.of_schema(schema))
    if (strips::satisfied(known_model()[static_cast<std::size_t>(cand)], now_) && goal_stays_reachable({}, cand)) {
      g = cand;
      break;
    }
  if (g < 0)
    for (const int cand : task_.of_schema(schema))
      if (goal_stays_reachable({}, cand)) {
        g = cand;
        break;
      }
  say(0, "probe: " + task_.domain().actions[static_cast<std::size_t>(schema)].name + " has never succeeded");
  if (g < 0) {
    say(0, "-> not tried: every binding could leave the goal unreachable");
    return;
  }
  if (!execute(g, "probe", 0) && std::find(in_episode_.begin(), in_episode_.end(), g) == in_episode_.end())
    episode(g, 1);
}

void StripsLearner::test_literal(int schema, int c) {
  auto& k = know_[static_cast<std::size_t>(schema)];
  const std::string what = task_.domain().actions[static_cast<std::size_t>(schema)].name + ": " +
                           k.candidates[static_cast<std::size_t>(c)].to_string();
  auto distance = [&](const SState& s) { return test_distance(schema, c, s, nullptr); };
  auto guarded = [&](std::optional<std::vector<int>> plan) {
    if (!plan || !guard_goal_) return plan;
    SState end = now_;
    for (const int step : *plan) end = task_.apply(end, step);
    int last = -1;
    test_distance(schema, c, end, &last);
    if (!goal_stays_reachable(*plan, last)) plan.reset();
    return plan;
  };
  const auto plan = guarded(strips::search(task_, known_model(), now_, distance, options_.experiment_limits));
  if (!plan) {
    k.untestable[static_cast<std::size_t>(c)] = 1;
    say(0, "test " + what + ": no reachable state separates it (uncertain, kept)");
    return;
  }
  ++stats_.tests;
  say(0, "test " + std::to_string(stats_.tests) + " " + what + ": a state where it is false and the rest true");
  const bool ran = run_with_replans(
      plan,
      [&]() -> std::optional<std::vector<int>> {
        return guarded(strips::search(task_, known_model(), now_, distance, options_.experiment_limits));
      },
      "setup", 0);
  int g = -1;
  if (!ran || test_distance(schema, c, now_, &g) != 0) {
    say(0, "-> inconclusive: the setup did not reach such a state");
    return;
  }
  const bool ok = execute(g, "test", 0);
  say(0, ok ? "-> not needed" : "-> needed");
}

std::vector<char> StripsLearner::suspects(int schema) const {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  std::vector<char> out(k.necessary.begin(), k.necessary.end());
  for (const auto& clause : k.clauses)
    for (const int c : clause) out[static_cast<std::size_t>(c)] = 1;
  return out;
}

int StripsLearner::group_distance(int schema, const std::vector<int>& group, const std::vector<char>& keep_true,
                                  const SState& s, int* best_g) const {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  std::vector<char> in_group(k.candidates.size(), 0);
  for (const int c : group) in_group[static_cast<std::size_t>(c)] = 1;
  int best = 1 << 20;
  for (const int g : task_.of_schema(schema)) {
    const auto& lits = grounded_[static_cast<std::size_t>(g)];
    int d = 0;
    bool fixed = false;  // an equality of the group holds under this binding: no state changes it
    for (const int c : group) {
      const GroundLiteral& l = lits[static_cast<std::size_t>(c)];
      if (!l.holds(s)) continue;
      if (l.atom < 0) fixed = true;
      ++d;
    }
    if (fixed) continue;
    for (std::size_t o = 0; o < k.candidates.size() && d < best; ++o)
      if (!in_group[o] && k.possible[o] && keep_true[o] && !lits[o].holds(s)) ++d;
    if (d < best) {
      best = d;
      if (best_g) *best_g = g;
    }
  }
  return best;
}

std::vector<int> StripsLearner::open_literals(int schema, const std::vector<int>& among) const {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  std::vector<int> out;
  for (const int c : among)
    if (k.possible[static_cast<std::size_t>(c)] && !k.necessary[static_cast<std::size_t>(c)]) out.push_back(c);
  return out;
}

std::string StripsLearner::group_text(int schema, const std::vector<int>& group) const {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  std::string out = task_.domain().actions[static_cast<std::size_t>(schema)].name + ":";
  for (const int c : group) out += " " + k.candidates[static_cast<std::size_t>(c)].to_string();
  return out;
}

StripsLearner::TestOutcome StripsLearner::test_group(int schema, const std::vector<int>& group, bool strict) {
  const auto& k = know_[static_cast<std::size_t>(schema)];
  const std::vector<char> keep_true = strict ? std::vector<char>(k.candidates.size(), 1) : suspects(schema);
  auto distance = [&](const SState& s) { return group_distance(schema, group, keep_true, s, nullptr); };
  auto replan = [&]() {
    auto plan = strips::search(task_, known_model(), now_, distance, options_.experiment_limits);
    // The known model's avoided bindings may hide the only separating states.
    // The safe model first (its plans surely run, and it branches least), then the relaxed one.
    if (!plan && !options_.exhaustive) plan = strips::search(task_, safe_model(), now_, distance, options_.experiment_limits);
    if (!plan && !options_.exhaustive) plan = strips::search(task_, relaxed_model(), now_, distance, options_.experiment_limits);
    if (plan && guard_goal_) {  // after the goal: no test that could leave it unreachable
      SState end = now_;
      for (const int step : *plan) end = task_.apply(end, step);
      int last = -1;
      group_distance(schema, group, keep_true, end, &last);
      if (!goal_stays_reachable(*plan, last)) {
        say(0, "test " + group_text(schema, group) + ": its setup could leave the goal unreachable (not run)");
        plan.reset();
      }
    }
    return plan;
  };
  const auto plan = replan();
  if (!plan || !budget_left()) return TestOutcome::Unplannable;
  ++stats_.tests;
  say(0, "test " + std::to_string(stats_.tests) + " " + group_text(schema, group) +
             (strict ? ": a state where " + std::string(group.size() > 1 ? "all are" : "it is") + " false and the rest true"
                     : ": a state where it is false and every literal a failure named true"));
  const bool ran = run_with_replans(plan, replan, "setup", 0);
  int g = -1;
  if (!ran || group_distance(schema, group, keep_true, now_, &g) != 0) {
    say(0, "-> inconclusive: the setup did not reach such a state");
    return TestOutcome::NotRun;
  }
  if (!strict) {  // what else this state tests: every open literal false in it
    std::vector<int> also;
    for (const int c : open_literals(schema, all_candidates(schema)))
      if (std::find(group.begin(), group.end(), c) == group.end() &&
          !grounded_[static_cast<std::size_t>(g)][static_cast<std::size_t>(c)].holds(now_))
        also.push_back(c);
    if (!also.empty()) say(0, "   also false here: " + group_text(schema, also));
  }
  const bool ok = execute(g, "test", 0);
  say(0, ok ? "-> not needed" : "-> needed (or one of those false with it)");
  return ok ? TestOutcome::Excluded : TestOutcome::Failed;
}

std::vector<int> StripsLearner::all_candidates(int schema) const {
  std::vector<int> all(know_[static_cast<std::size_t>(schema)].candidates.size());
  for (std::size_t c = 0; c < all.size(); ++c) all[c] = static_cast<int>(c);
  return all;
}

// Binary splitting: a failed test's clause holds a needed literal; test its first half
// (false, every other possible literal true): a success excludes that half and leaves the
// needed one in the other, a failure narrows to the half. A clause of one literal is
// proved (propagate).
void StripsLearner::bisect_failed(int schema, std::vector<int> group) {
  for (int step = 0; step < 16 && budget_left(); ++step) {
    group = open_literals(schema, group);
    if (group.size() <= 1) return;
    const std::vector<int> first(group.begin(), group.begin() + static_cast<long>(group.size() / 2));
    const std::vector<int> second(group.begin() + static_cast<long>(group.size() / 2), group.end());
    const TestOutcome a = test_group(schema, first, true);
    if (a == TestOutcome::Failed || a == TestOutcome::Excluded) {
      group = a == TestOutcome::Failed ? first : second;
      continue;
    }
    const TestOutcome b = test_group(schema, second, true);  // the first half cannot be set up
    if (b != TestOutcome::Failed && b != TestOutcome::Excluded) return;  // they stay open (uncertain)
    group = b == TestOutcome::Failed ? second : first;
  }
}

// Step 3 of the learner: each open literal, those no failure named first, is made false in
// a state where every literal a failure named (and every proved one) is true; the others
// are left to fall where they may, so one success excludes every open literal false there.
// A failure records its clause, which binary splitting resolves.
void StripsLearner::complete_by_groups(int schema) {
  auto& k = know_[static_cast<std::size_t>(schema)];
  for (int round = 0; round < 2 * static_cast<int>(k.candidates.size()) && budget_left(); ++round) {
    const std::vector<char> suspect = suspects(schema);
    std::vector<int> seeds = open_literals(schema, all_candidates(schema));
    std::erase_if(seeds, [&](int c) { return k.untestable[static_cast<std::size_t>(c)] != 0; });
    if (seeds.empty()) return;
    std::stable_partition(seeds.begin(), seeds.end(), [&](int c) { return !suspect[static_cast<std::size_t>(c)]; });
    const int seed = seeds.front();
    const std::vector<char> before = k.possible;
    const std::size_t clauses_before = k.clauses.size();
    const TestOutcome out = test_group(schema, {seed}, false);
    if (out == TestOutcome::Failed && k.clauses.size() > clauses_before) bisect_failed(schema, k.clauses.back());
    if (k.possible[static_cast<std::size_t>(seed)] && !k.necessary[static_cast<std::size_t>(seed)]) {
      k.untestable[static_cast<std::size_t>(seed)] = 1;  // not separated this pass
      if (out == TestOutcome::Unplannable)
        say(0, "test " + group_text(schema, {seed}) + ": no reachable state separates it (uncertain, kept)");
    }
  }
}

void StripsLearner::complete_model() {
  // Passes until one tests nothing: a test that excludes a literal can make another
  // literal's test plannable (its "every other literal true" got weaker).
  for (int pass = 0; pass < kMaxPasses && budget_left(); ++pass) {
    const int before = stats_.tests + stats_.probes;
    for (int a = 0; a < static_cast<int>(know_.size()) && budget_left(); ++a) {
      auto& k = know_[static_cast<std::size_t>(a)];
      if (task_.of_schema(a).empty()) continue;
      for (int attempt = 0; attempt < 2 && !k.succeeded && budget_left(); ++attempt) probe(a);
      if (!k.succeeded) continue;
      std::fill(k.untestable.begin(), k.untestable.end(), 0);
      if (!options_.exhaustive) {
        complete_by_groups(a);
        continue;
      }
      for (int c = 0; c < static_cast<int>(k.candidates.size()) && budget_left(); ++c) {
        const auto i = static_cast<std::size_t>(c);
        if (k.necessary[i] || k.untestable[i]) continue;
        // The baseline tests every candidate once, known or not; the learner only open ones.
        const bool open = k.possible[i];
        if (options_.exhaustive ? pass == 0 : open) test_literal(a, c);
      }
    }
    if (stats_.tests + stats_.probes == before) break;
  }
}

GoalStatus StripsLearner::finish_goal(const std::vector<GroundLiteral>& goal) {
  for (int round = 0;; ++round) {
    if (strips::satisfied(goal, now_)) return GoalStatus::Reached;
    if (!budget_left() || round >= kMaxFinishRounds) return GoalStatus::Budget;
    const auto distance = [&](const SState& s) { return strips::unsatisfied(goal, s); };
    if (const auto safe = strips::search(task_, safe_model(), now_, distance, options_.goal_limits)) {
      std::string line = "plan for the goal with the safe model:";
      for (const int g : *safe) line += " " + task_.action_name(g);
      say(0, line);
      for (const int g : *safe)
        if (!execute(g, "goal", 0)) {  // cannot happen in a deterministic world of the subset
          say(0, "a step of a safe plan failed: the world is not a STRIPS world of the given domain");
          consistent_ = false;
          break;
        }
      continue;
    }
    // No plan that surely works: an optimistic one (the known, else the relaxed model).
    bool exhausted = false;
    const auto plan = plan_goal(goal, &exhausted);
    if (!plan) {
      if (!exhausted) return GoalStatus::SearchLimit;
      if (now_ == start_) return GoalStatus::NoPlan;
      bool from_start_exhausted = false;
      const auto from_start = strips::search(task_, relaxed_model(), start_, distance, options_.goal_limits, -1,
                                             &from_start_exhausted);
      if (!from_start) return from_start_exhausted ? GoalStatus::NoPlan : GoalStatus::SearchLimit;
      return GoalStatus::DeadEnd;
    }
    std::string line = "no plan for the goal with the safe model; an optimistic plan:";
    for (const int g : *plan) line += " " + task_.action_name(g);
    say(0, line);
    for (const int g : *plan) {
      if (execute(g, "goal", 0)) continue;
      ++stats_.attempts;  // what the failure taught is in its clause; an episode adds to it
      if (std::find(in_episode_.begin(), in_episode_.end(), g) == in_episode_.end()) episode(g, 1);
      break;
    }
  }
}

StripsLearnResult StripsLearner::learn(const std::vector<GroundLiteral>& goal) {
  say(0, "state: " + task_.to_string(now_));
  const bool reached = pursue_goal(goal);
  say(0, reached ? "goal reached" : "goal NOT reached yet: going on with what is learnt");
  if (options_.complete_model) {
    // Once at the goal, the tests keep it reachable under the safe model (a test in an
    // irreversible domain could otherwise undo what was reached).
    if (reached) guard_goal_ = &goal;
    complete_model();
    guard_goal_ = nullptr;
  }
  // The tests moved the world (or the goal was not reached): plan the goal again, with
  // the safe model first.
  GoalStatus status = reached && strips::satisfied(goal, now_) ? GoalStatus::Reached : finish_goal(goal);
  if (!(reached && status == GoalStatus::Reached && !options_.complete_model))
    say(0, status == GoalStatus::Reached ? "end: goal reached" : std::string("end: goal NOT reached: ") + to_string(status));
  return result(status);
}

StripsLearnResult StripsLearner::result(GoalStatus status) const {
  StripsLearnResult r;
  r.goal_achieved = status == GoalStatus::Reached;
  r.status = status;
  r.consistent = consistent_;
  r.stats = stats_;
  r.learned = task_.domain();
  for (std::size_t a = 0; a < know_.size(); ++a) {
    const auto& k = know_[a];
    ActionFindings f;
    f.action = r.learned.actions[a].name;
    f.ever_succeeded = k.succeeded;
    auto& pre = r.learned.actions[a].precondition;
    pre.clear();
    for (std::size_t c = 0; c < k.candidates.size(); ++c) {
      if (!k.possible[c]) {
        ++f.excluded;
        continue;
      }
      pre.push_back(k.candidates[c]);
      (k.necessary[c] ? f.proved : f.uncertain).push_back(k.candidates[c]);
    }
    r.findings.push_back(std::move(f));
  }
  return r;
}

std::vector<std::vector<std::string>> StripsLearnResult::comments() const {
  std::vector<std::vector<std::string>> out;
  for (const auto& f : findings) {
    std::vector<std::string> lines;
    std::string p = "proved by experiment:";
    for (const auto& l : f.proved) p += " " + l.to_string();
    lines.push_back(p);
    if (!f.uncertain.empty()) {
      std::string u = "uncertain (kept, so plans stay safe):";
      for (const auto& l : f.uncertain) u += " " + l.to_string();
      lines.push_back(u);
    }
    if (!f.ever_succeeded) lines.push_back("never seen to succeed: no plan will use it");
    out.push_back(std::move(lines));
  }
  return out;
}

bool same_preconditions(const pddl::Domain& a, const pddl::Domain& b) {
  if (a.actions.size() != b.actions.size()) return false;
  for (std::size_t i = 0; i < a.actions.size(); ++i)
    if (sorted(a.actions[i].precondition) != sorted(b.actions[i].precondition)) return false;
  return true;
}

}  // namespace rig::learn
