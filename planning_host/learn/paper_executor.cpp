#include "planning_host/learn/paper_executor.hpp"

#include <algorithm>
#include <cctype>

namespace rig::learn {

namespace {

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}
std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

std::variant<std::unique_ptr<PaperExecutor>, std::string> PaperExecutor::make(const pddl::Domain& d,
                                                                               const pddl::Problem& p,
                                                                               strips::ActionExecutor* world) {
  for (const char* pred : {"at", "on", "holding"})
    if (!d.predicate(pred)) return std::string("the paper's notation needs a predicate '") + pred + "'";
  for (const char* type : {"block", "place"})
    if (!d.is_subtype(type, "object") || std::none_of(d.types.begin(), d.types.end(),
                                                      [&](const pddl::Typed& t) { return t.name == type; }))
      return std::string("the paper's notation needs a type '") + type + "'";
  bool lift = false, release = false;
  for (const auto& a : d.actions) {
    lift = lift || starts_with(a.name, "liftup");
    release = release || starts_with(a.name, "release");
  }
  if (!lift || !release) return std::string("the paper's notation needs liftup-* and release-* actions");
  if (strips::Task::ground_atom_count(d, p) > strips::kMaxAtoms) return std::string("the problem is too large");
  return std::unique_ptr<PaperExecutor>(new PaperExecutor(d, p, world));
}

PaperExecutor::PaperExecutor(const pddl::Domain& d, const pddl::Problem& p, strips::ActionExecutor* world)
    : task_(d, p),
      own_world_(world ? nullptr : std::make_unique<strips::World>(task_, d, task_.make_state(p.init))),
      own_executor_(world ? nullptr : std::make_unique<strips::SimulatedActionExecutor>(*own_world_)),
      world_(world ? *world : *own_executor_),
      state_(world_.observe()) {
  for (const auto& o : task_.objects()) {
    if (d.is_subtype(o.type, "place")) places_.push_back(o.name);
    if (d.is_subtype(o.type, "block")) blocks_.push_back(o.name);
  }
  for (const auto& a : p.init)
    if (const int id = task_.find_atom(a); id >= 0)
      if (const auto f = fact_of(id)) observed_.add(*f);
}

std::optional<Fact> PaperExecutor::fact_of(int atom) const {
  const auto& a = task_.atom(atom);
  if (a.pred == "at") return Fact{Rel::At, upper(a.args[0]), upper(a.args[1])};
  if (a.pred == "on") return Fact{Rel::On, upper(a.args[0]), upper(a.args[1])};
  if (a.pred == "holding") return Fact{Rel::Holding, upper(a.args[0]), ""};
  return std::nullopt;
}

bool PaperExecutor::deletes_hold(int g) const {
  for (const auto& [atom, added] : task_.actions()[static_cast<std::size_t>(g)].effect)
    if (!added && fact_of(atom) && !state_.has(atom)) return false;
  return true;
}

std::vector<int> PaperExecutor::candidates(const std::string& prefix, const std::string& first) const {
  std::vector<int> out;
  for (std::size_t g = 0; g < task_.actions().size(); ++g) {
    const auto& ga = task_.actions()[g];
    if (starts_with(task_.domain().actions[static_cast<std::size_t>(ga.schema)].name, prefix) && !ga.args.empty() &&
        ga.args[0] == first)
      out.push_back(static_cast<int>(g));
  }
  return out;
}

bool PaperExecutor::run(int g) {
  if (!world_.try_action(g)) return false;
  state_ = world_.observe();
  const auto& eff = task_.actions()[static_cast<std::size_t>(g)].effect;
  for (const auto& [atom, added] : eff)  // deletes first, then adds in written order
    if (!added)
      if (const auto f = fact_of(atom)) observed_.remove(*f);
  for (const auto& [atom, added] : eff)
    if (added)
      if (const auto f = fact_of(atom)) observed_.add(*f);
  return true;
}

bool PaperExecutor::try_primitive(const Primitive& p) {
  ++tried_;
  if (p.kind == PrimKind::Liftup) {
    for (const int g : candidates("liftup", lower(p.arg)))
      if (deletes_hold(g)) return run(g);
    return false;
  }
  const auto held = observed_.held();
  if (!held) return false;
  const std::string h = lower(*held);
  const auto options = candidates("release", h);
  auto release_onto = [&](const std::string& target) {
    for (const int g : options) {
      const auto& args = task_.actions()[static_cast<std::size_t>(g)].args;
      if (args.size() == 2 && args[1] == target && run(g)) return true;
    }
    return false;
  };
  if (!p.anywhere()) return release_onto(lower(p.arg));
  std::vector<std::string> targets = places_;
  targets.insert(targets.end(), blocks_.begin(), blocks_.end());
  for (const auto& t : targets) {
    const bool excluded = t == h || std::any_of(p.excluded.begin(), p.excluded.end(),
                                                [&](const std::string& x) { return lower(x) == t; });
    if (!excluded && release_onto(t)) return true;
  }
  return false;
}

}  // namespace rig::learn
