#include "planning_host/learn/bench/checker.hpp"

#include <deque>
#include <functional>
#include <map>

namespace rig::learn::bench {

namespace {

// The type's ancestors, itself included, from the domain's declarations (written again
// here on purpose: nothing of the learner's or strips/'s is used).
std::set<std::string> ancestors(const pddl::Domain& d, const std::string& type) {
  std::set<std::string> out{type, "object"};
  std::string t = type;
  for (int guard = 0; guard < 64; ++guard) {
    std::string parent;
    for (const auto& decl : d.types)
      if (decl.name == t) parent = decl.type;
    if (parent.empty() || out.count(parent)) break;
    out.insert(parent);
    t = parent;
  }
  return out;
}

std::string atom_text(const std::string& pred, const std::vector<std::string>& args) {
  std::string s = "(" + pred;
  for (const auto& a : args) s += " " + a;
  return s + ")";
}

struct Ground {
  std::string name;
  std::map<std::string, std::string> binding;  // ?param -> object
  const pddl::ActionSchema* truth = nullptr;
  const pddl::ActionSchema* learned = nullptr;
};

std::string subst(const std::string& term, const std::map<std::string, std::string>& b) {
  const auto it = b.find(term);
  return it == b.end() ? term : it->second;
}

bool literal_holds(const pddl::Literal& l, const std::map<std::string, std::string>& b,
                   const std::set<std::string>& state) {
  std::vector<std::string> args;
  for (const auto& t : l.atom.args) args.push_back(subst(t, b));
  const bool value = l.atom.pred == "=" ? args.at(0) == args.at(1) : state.count(atom_text(l.atom.pred, args)) > 0;
  return value == l.positive;
}

bool all_hold(const std::vector<pddl::Literal>& pre, const std::map<std::string, std::string>& b,
              const std::set<std::string>& state) {
  for (const auto& l : pre)
    if (!literal_holds(l, b, state)) return false;
  return true;
}

std::set<std::string> successor(const Ground& g, const std::set<std::string>& s) {
  std::set<std::string> out = s;
  for (const auto& e : g.truth->effect) {  // deletes first, then adds
    if (e.positive) continue;
    std::vector<std::string> args;
    for (const auto& t : e.atom.args) args.push_back(subst(t, g.binding));
    out.erase(atom_text(e.atom.pred, args));
  }
  for (const auto& e : g.truth->effect) {
    if (!e.positive) continue;
    std::vector<std::string> args;
    for (const auto& t : e.atom.args) args.push_back(subst(t, g.binding));
    out.insert(atom_text(e.atom.pred, args));
  }
  return out;
}

std::string state_text(const std::set<std::string>& s) {
  std::string out = "{";
  for (const auto& a : s) out += (out.size() > 1 ? " " : "") + a;
  return out + "}";
}

}  // namespace

bool goal_holds(const std::vector<pddl::Literal>& goal, const std::set<std::string>& atoms) {
  return all_hold(goal, {}, atoms);
}

CheckReport check_models(const pddl::Domain& truth, const pddl::Domain& learned, const pddl::Problem& problem,
                         long max_states) {
  std::vector<pddl::Typed> objects = truth.constants;
  objects.insert(objects.end(), problem.objects.begin(), problem.objects.end());
  std::vector<std::set<std::string>> types_of;
  for (const auto& o : objects) types_of.push_back(ancestors(truth, o.type));

  std::vector<Ground> grounds;
  for (const auto& schema : truth.actions) {
    const pddl::ActionSchema* twin = nullptr;
    for (const auto& a : learned.actions)
      if (a.name == schema.name) twin = &a;
    std::map<std::string, std::string> b;
    std::function<void(std::size_t)> rec = [&](std::size_t i) {
      if (i == schema.params.size()) {
        std::string name = "(" + schema.name;
        for (const auto& p : schema.params) name += " " + b[p.name];
        grounds.push_back({name + ")", b, &schema, twin});
        return;
      }
      for (std::size_t o = 0; o < objects.size(); ++o)
        if (types_of[o].count(schema.params[i].type)) {
          b[schema.params[i].name] = objects[o].name;
          rec(i + 1);
        }
    };
    rec(0);
  }

  CheckReport r;
  std::set<std::string> init;
  for (const auto& a : problem.init) init.insert(atom_text(a.pred, a.args));
  std::set<std::set<std::string>> seen{init};
  std::deque<std::set<std::string>> queue{init};
  while (!queue.empty()) {
    if (r.states >= max_states) {
      r.complete = false;
      break;
    }
    const std::set<std::string> s = queue.front();
    queue.pop_front();
    ++r.states;
    if (goal_holds(problem.goal, s)) r.goal_reachable = true;
    for (const auto& g : grounds) {
      ++r.pairs;
      const bool t = all_hold(g.truth->precondition, g.binding, s);
      // An action the learned domain lacks is never applicable under it.
      const bool l = g.learned && all_hold(g.learned->precondition, g.binding, s);
      r.truly_applicable += t;
      if (l && !t) {
        if (r.unsafe++ == 0) r.first_unsafe = g.name + " in " + state_text(s);
      }
      if (t && !l) {
        if (r.missed++ == 0) r.first_missed = g.name + " in " + state_text(s);
      }
      if (t) {
        auto next = successor(g, s);
        if (seen.insert(next).second) queue.push_back(std::move(next));
      }
    }
  }
  return r;
}

}  // namespace rig::learn::bench
