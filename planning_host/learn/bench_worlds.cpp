#include "planning_host/learn/bench_worlds.hpp"

#include <algorithm>
#include <stdexcept>

#include "planning_host/learn/rules.hpp"

namespace rig::learn {

BenchWorld make_bench_world(int blocks, Layout layout) {
  if (blocks < 3 || blocks > 26) throw std::invalid_argument("make_bench_world: 3..26 blocks");
  BenchWorld w;
  std::string facts;
  int places = 0;
  if (blocks == 3) {
    facts = "(AT B 1) (ON A B) (AT C 2)\n";
    places = 4;
    w.goal_text = "puton(B C) puton(A C)";
  } else {
    facts = "(AT B 1) (ON A B) (AT D 2) (ON C D)\n";
    places = 2;
    std::string top_b = "A", top_d = "C";
    for (int i = 4; i < blocks; ++i) {
      const std::string name(1, static_cast<char>('A' + i));
      if (layout == Layout::Tall) {
        std::string& top = i % 2 == 0 ? top_b : top_d;
        facts += "(ON " + name + " " + top + ")\n";
        top = name;
      } else {
        ++places;
        facts += "(AT " + name + " " + std::to_string(places) + ")\n";
      }
    }
    places += layout == Layout::Tall ? 3 : 2;
    w.goal_text = "puton(B D)";
  }
  w.text = "; generated: " + std::to_string(blocks) + " blocks\nplaces";
  for (int p = 1; p <= places; ++p) w.text += " " + std::to_string(p);
  w.text += "\n" + facts;
  w.spec = std::get<WorldSpec>(parse_world(w.text, "<bench>"));
  w.goal = std::get<std::vector<Action>>(parse_goal(w.goal_text));
  return w;
}

bool is_general_puton_rule(const RuleSet& rules) {
  auto general = [](PrimKind k) {
    return RuleLiteral{k, "", Rel::On, Term{TermKind::Forall, "X"}, Term{TermKind::Param, {}}};
  };
  const auto& lits = rules.literals();
  auto has = [&](const RuleLiteral& want) { return std::find(lits.begin(), lits.end(), want) != lits.end(); };
  return lits.size() == 2 && has(general(PrimKind::Liftup)) && has(general(PrimKind::Release));
}

}  // namespace rig::learn
