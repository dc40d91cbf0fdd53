#include "strips/strips.hpp"

#include <algorithm>
#include <queue>
#include <stdexcept>
#include <unordered_set>

namespace rig::strips {

namespace {

struct StateHash {
  std::size_t operator()(const State& s) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (const auto w : s.bits) {  // splitmix64 of each word, chained
      std::uint64_t z = (h ^ w) + 0x9e3779b97f4a7c15ull;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
      h = z ^ (z >> 31);
    }
    return static_cast<std::size_t>(h);
  }
};

// Every tuple of objects whose types fit `params`, in object order; calls f for each.
void for_each_binding(const pddl::Domain& d, const std::vector<pddl::Typed>& objects,
                      const std::vector<pddl::Typed>& params,
                      const std::function<void(const std::vector<std::string>&)>& f) {
  std::vector<std::string> args(params.size());
  std::function<void(std::size_t)> rec = [&](std::size_t i) {
    if (i == params.size()) {
      f(args);
      return;
    }
    for (const auto& o : objects)
      if (d.is_subtype(o.type, params[i].type)) {
        args[i] = o.name;
        rec(i + 1);
      }
  };
  rec(0);
}

}  // namespace

void State::set(int atom, bool on) {
  const auto bit = std::uint64_t{1} << (atom % 64);
  auto& w = bits[static_cast<std::size_t>(atom) / 64];
  w = on ? (w | bit) : (w & ~bit);
}

long Task::ground_atom_count(const pddl::Domain& domain, const pddl::Problem& problem) {
  std::vector<pddl::Typed> objects = domain.constants;
  objects.insert(objects.end(), problem.objects.begin(), problem.objects.end());
  long total = 0;
  for (const auto& p : domain.predicates) {  // bindings are a product over the parameters
    long n = 1;
    for (const auto& param : p.params) {
      const long fit = std::count_if(objects.begin(), objects.end(),
                                     [&](const pddl::Typed& o) { return domain.is_subtype(o.type, param.type); });
      n = std::min<long>(n * fit, kMaxAtoms + 1L);
    }
    total = std::min<long>(total + n, kMaxAtoms + 1L);
  }
  return total;
}

Task::Task(const pddl::Domain& domain, const pddl::Problem& problem) : domain_(domain) {
  objects_ = domain.constants;
  objects_.insert(objects_.end(), problem.objects.begin(), problem.objects.end());
  if (ground_atom_count(domain, problem) > kMaxAtoms)
    throw std::length_error("the problem has more than " + std::to_string(kMaxAtoms) + " ground atoms");
  for (const auto& p : domain.predicates)
    for_each_binding(domain, objects_, p.params, [&](const std::vector<std::string>& args) {
      atom_index_.emplace(key(p.name, args), static_cast<int>(atoms_.size()));
      atoms_.push_back({p.name, args});
    });
  by_schema_.resize(domain.actions.size());
  for (std::size_t a = 0; a < domain.actions.size(); ++a) {
    const auto& schema = domain.actions[a];
    for_each_binding(domain, objects_, schema.params, [&](const std::vector<std::string>& args) {
      GroundAction g{static_cast<int>(a), args, {}};
      const int id = static_cast<int>(actions_.size());
      actions_.push_back(g);
      for (const auto& e : schema.effect) {
        const GroundLiteral gl = ground(e, id);
        actions_.back().effect.emplace_back(gl.atom, e.positive);
      }
      by_schema_[a].push_back(id);
      action_index_.emplace(key(schema.name, args), id);
    });
  }
}

std::string Task::key(const std::string& pred, const std::vector<std::string>& args) const {
  std::string k = pred;
  for (const auto& a : args) k += " " + a;
  return k;
}

int Task::find_atom(const pddl::Atom& ground) const {
  const auto it = atom_index_.find(key(ground.pred, ground.args));
  return it == atom_index_.end() ? -1 : it->second;
}

int Task::find_action(const std::string& schema, const std::vector<std::string>& args) const {
  const auto it = action_index_.find(key(schema, args));
  return it == action_index_.end() ? -1 : it->second;
}

std::string Task::action_name(int g) const {
  const auto& a = actions_[static_cast<std::size_t>(g)];
  return "(" + key(domain_.actions[static_cast<std::size_t>(a.schema)].name, a.args) + ")";
}

State Task::make_state(const std::vector<pddl::Atom>& true_atoms) const {
  State s;
  for (const auto& a : true_atoms) {
    const int id = find_atom(a);
    if (id >= 0) s.set(id, true);
  }
  return s;
}

State Task::apply(const State& s, int g) const {
  State out = s;
  const auto& eff = actions_[static_cast<std::size_t>(g)].effect;
  for (const auto& [atom, added] : eff)  // deletes first, then adds (STRIPS semantics)
    if (!added) out.set(atom, false);
  for (const auto& [atom, added] : eff)
    if (added) out.set(atom, true);
  return out;
}

std::vector<pddl::Atom> Task::atoms_of(const State& s) const {
  std::vector<pddl::Atom> out;
  for (int i = 0; i < atom_count(); ++i)
    if (s.has(i)) out.push_back(atoms_[static_cast<std::size_t>(i)]);
  return out;
}

std::string Task::to_string(const State& s) const {
  std::string out;
  for (const auto& a : atoms_of(s)) out += (out.empty() ? "" : " ") + a.to_string();
  return out;
}

GroundLiteral Task::ground(const pddl::Literal& lifted, int g) const {
  const auto& ga = actions_[static_cast<std::size_t>(g)];
  const auto& params = domain_.actions[static_cast<std::size_t>(ga.schema)].params;
  std::vector<std::string> args;
  for (const auto& t : lifted.atom.args) {
    std::string v = t;
    for (std::size_t i = 0; i < params.size(); ++i)
      if (params[i].name == t) v = ga.args[i];
    args.push_back(v);
  }
  if (lifted.atom.pred == "=") return {-1, true, (args[0] == args[1]) == lifted.positive};
  const int id = find_atom({lifted.atom.pred, args});
  if (id < 0) return {-1, true, !lifted.positive};  // an atom no binding makes: always false
  return {id, lifted.positive, true};
}

std::vector<GroundLiteral> Task::ground_all(const std::vector<pddl::Literal>& lits) const {
  std::vector<GroundLiteral> out;
  for (const auto& l : lits) {
    if (l.atom.pred == "=") out.push_back({-1, true, (l.atom.args[0] == l.atom.args[1]) == l.positive});
    else if (const int id = find_atom(l.atom); id >= 0) out.push_back({id, l.positive, true});
    else out.push_back({-1, true, !l.positive});
  }
  return out;
}

Model Task::model_of(const pddl::Domain& d) const {
  Model m(actions_.size());
  for (std::size_t g = 0; g < actions_.size(); ++g) {
    const auto& schema = d.actions[static_cast<std::size_t>(actions_[g].schema)];
    for (const auto& l : schema.precondition) m[g].push_back({ground(l, static_cast<int>(g))});
  }
  return m;
}

bool satisfied(const std::vector<GroundLiteral>& lits, const State& s) {
  return std::all_of(lits.begin(), lits.end(), [&](const GroundLiteral& l) { return l.holds(s); });
}

bool satisfied(const std::vector<Clause>& cnf, const State& s) {
  return std::all_of(cnf.begin(), cnf.end(), [&](const Clause& c) {
    return std::any_of(c.begin(), c.end(), [&](const GroundLiteral& l) { return l.holds(s); });
  });
}

int unsatisfied(const std::vector<GroundLiteral>& goal, const State& s) {
  return static_cast<int>(std::count_if(goal.begin(), goal.end(), [&](const GroundLiteral& l) { return !l.holds(s); }));
}

bool World::execute(int g) {
  if (!applicable(g)) return false;
  state_ = task_.apply(state_, g);
  return true;
}

std::optional<std::vector<int>> search(const Task& task, const Model& model, const State& start,
                                       const std::function<int(const State&)>& distance, SearchLimits limits,
                                       int forbidden, bool* exhausted) {
  struct Node {
    State s;
    int parent;
    int action;
    int steps;
    int distance;
  };
  const int d0 = distance(start);
  std::vector<Node> nodes{{start, -1, -1, 0, d0}};
  using Entry = std::tuple<int, int, int>;  // f, insertion order, node
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  std::unordered_set<State, StateHash> seen{start};
  open.emplace(limits.weight * d0, 0, 0);
  int order = 1;
  for (int expanded = 0; !open.empty() && expanded < limits.max_nodes; ++expanded) {
    const int n = std::get<2>(open.top());
    open.pop();
    if (nodes[static_cast<std::size_t>(n)].distance == 0) {
      std::vector<int> plan;
      for (int k = n; nodes[static_cast<std::size_t>(k)].parent >= 0; k = nodes[static_cast<std::size_t>(k)].parent)
        plan.push_back(nodes[static_cast<std::size_t>(k)].action);
      std::reverse(plan.begin(), plan.end());
      return plan;
    }
    for (int g = 0; g < static_cast<int>(task.actions().size()); ++g) {
      if (g == forbidden) continue;
      const State& s = nodes[static_cast<std::size_t>(n)].s;
      if (!satisfied(model[static_cast<std::size_t>(g)], s)) continue;
      State next = task.apply(s, g);
      if (!seen.insert(next).second) continue;
      const int steps = nodes[static_cast<std::size_t>(n)].steps + 1;
      const int d = distance(next);
      const int f = steps + limits.weight * d;
      nodes.push_back({std::move(next), n, g, steps, d});
      open.emplace(f, order++, static_cast<int>(nodes.size()) - 1);
    }
  }
  if (exhausted) *exhausted = open.empty();
  return std::nullopt;
}

}  // namespace rig::strips
