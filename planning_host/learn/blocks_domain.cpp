#include "planning_host/learn/blocks_domain.hpp"

#include <algorithm>
#include <functional>

namespace rig::learn {

bool BlocksDomain::contains(const State& s, const Goal& g) {
  return std::all_of(g.begin(), g.end(), [&](const Fact& f) { return s.has(f); });
}

bool BlocksDomain::contains(const Goal& a, const Goal& b) {
  return std::all_of(b.begin(), b.end(), [&](const Fact& f) { return std::find(a.begin(), a.end(), f) != a.end(); });
}

std::uint64_t BlocksDomain::key(const State& s) {
  std::vector<std::string> facts;
  for (const auto& f : s.facts()) facts.push_back(f.to_string());
  std::sort(facts.begin(), facts.end());
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the sorted fact texts
  for (const auto& t : facts)
    for (const char c : t + ";") h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

namespace {

bool is_place(const BlocksDomain::Model& m, const std::string& n) {
  return std::find(m.places.begin(), m.places.end(), n) != m.places.end();
}

pss::Rule<BlocksDomain> rule_for(const Primitive& p) {
  pss::Rule<BlocksDomain> r;
  r.name = p.to_string();
  r.action = p;
  r.applies = [p](const BlocksDomain::Model& m, const State& s) {
    const auto held = s.held();
    if (p.kind == PrimKind::Liftup && (held || !s.support_of(p.arg))) return false;
    if (p.kind == PrimKind::Release && (!held || *held == p.arg)) return false;
    return m.rules.applicable(p, s);
  };
  r.effect = [p](const BlocksDomain::Model& m, const State& s) {
    State next = s;
    if (p.kind == PrimKind::Liftup) {
      next.remove(*s.support_of(p.arg));
      next.add({Rel::Holding, p.arg, {}});
    } else {
      const std::string held = *s.held();
      next.remove({Rel::Holding, held, {}});
      next.add({is_place(m, p.arg) ? Rel::At : Rel::On, held, p.arg});
    }
    return next;
  };
  return r;
}

}  // namespace

pss::RuleBook<BlocksDomain> blocks_rule_book(const BlocksDomain::Model& model) {
  pss::RuleBook<BlocksDomain> book;
  for (const auto& b : model.blocks) book.add(rule_for(Primitive::liftup(b)));
  for (const auto& b : model.blocks) book.add(rule_for(Primitive::release(b)));
  for (const auto& p : model.places) book.add(rule_for(Primitive::release(p)));
  return book;
}

pss::Criterion<BlocksDomain> blocks_goal_distance() {
  return {"goal-distance",
          [](const BlocksDomain::Model&, const State&, const pss::Possibility<BlocksDomain>& p,
             const BlocksDomain::Goal& subgoal, const BlocksDomain::Goal&) {
            const State& s = p.reached;
            // Blocks stacked (transitively) above x: what must move before x is usable.
            auto above = [&](const std::string& x) {
              double n = 0;
              for (auto top = s.on_top_of(x); top && n < 64; top = s.on_top_of(*top)) ++n;
              return n;
            };
            double unmet = 0, buried = 0;
            for (const auto& f : subgoal) {
              if (s.has(f)) continue;
              ++unmet;
              buried += above(f.a) + above(f.b);
            }
            return pss::Score{{unmet, buried, 0}};
          }};
}

BlocksPlan plan_blocks(const BlocksDomain::Model& model, const State& start,
                       const BlocksDomain::Goal& goal, int max_pss_steps) {
  using P = pss::Pss<BlocksDomain>;
  P pss(blocks_rule_book(model), blocks_goal_distance());
  pss.start(start, goal);
  BlocksPlan plan;
  for (; plan.pss_steps < max_pss_steps; ++plan.pss_steps) {
    const auto step = pss.step(model);
    if (step.kind == P::Kind::AtGoal) {
      plan.found = true;
      break;
    }
    if (step.kind == P::Kind::Exhausted || step.kind == P::Kind::Empty) break;
  }
  if (!plan.found) return plan;
  const auto& nodes = pss.deq_p().nodes;  // front = newest
  for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)
    if (it->chosen) plan.steps.push_back(it->chosen->action);
  return plan;
}

}  // namespace rig::learn
