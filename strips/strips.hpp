// strips: a PDDL domain and problem grounded over the problem's objects — ground atoms,
// ground actions with their effects, states as bit sets — the true world that executes
// them, and a best-first planner over a model of the preconditions.
//
// The Task knows effects only; what an action needs is a Model (one list of ground
// literals per ground action). The World holds the true domain's model; the learner
// builds its own. Costs: grounding O(actions * objects^arity); a state is atoms/64 words.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "strips/pddl.hpp"

namespace rig::strips {

// At most kMaxAtoms ground atoms: a state is a fixed bit set, so the planner copies and
// hashes it without touching the heap (Task refuses larger problems).
inline constexpr int kMaxAtoms = 512;

struct State {
  std::array<std::uint64_t, kMaxAtoms / 64> bits{};
  bool has(int atom) const { return (bits[static_cast<std::size_t>(atom) / 64] >> (atom % 64)) & 1u; }
  void set(int atom, bool on);
  friend bool operator==(const State&, const State&) = default;
};

struct GroundLiteral {
  int atom = -1;  // -1: an equality literal, already decided (value)
  bool positive = true;
  bool value = true;  // for atom == -1
  bool holds(const State& s) const { return atom < 0 ? value : s.has(atom) == positive; }
};

struct GroundAction {
  int schema = 0;                  // index in the domain's actions
  std::vector<std::string> args;   // objects, one per parameter
  std::vector<std::pair<int, bool>> effect;  // (atom, added), written order
};

// Per ground action, what it needs: a conjunction of clauses (each a disjunction of
// literals; a known precondition is a clause of one literal).
using Clause = std::vector<GroundLiteral>;
using Model = std::vector<std::vector<Clause>>;

class Task {
 public:
  // The problem's objects plus the domain's constants; every type-correct binding.
  // Throws std::length_error when the problem has more than kMaxAtoms ground atoms
  // (check first with ground_atom_count).
  Task(const pddl::Domain& domain, const pddl::Problem& problem);
  // Capped at kMaxAtoms + 1.
  static long ground_atom_count(const pddl::Domain& domain, const pddl::Problem& problem);

  const pddl::Domain& domain() const { return domain_; }
  const std::vector<pddl::Typed>& objects() const { return objects_; }
  int atom_count() const { return static_cast<int>(atoms_.size()); }
  const pddl::Atom& atom(int id) const { return atoms_[static_cast<std::size_t>(id)]; }
  int find_atom(const pddl::Atom& ground) const;  // -1 when it is not an atom of the task
  const std::vector<GroundAction>& actions() const { return actions_; }
  const std::vector<int>& of_schema(int schema) const { return by_schema_[static_cast<std::size_t>(schema)]; }
  std::string action_name(int g) const;  // "(stack a b)"
  int find_action(const std::string& schema, const std::vector<std::string>& args) const;  // -1 if none

  State make_state(const std::vector<pddl::Atom>& true_atoms) const;
  State apply(const State& s, int g) const;
  std::vector<pddl::Atom> atoms_of(const State& s) const;
  std::string to_string(const State& s) const;  // "(on a b) (clear a)"

  // A lifted literal of action g's schema (terms: its parameters or constants) under g's binding.
  GroundLiteral ground(const pddl::Literal& lifted, int g) const;
  // Ground literals (a goal) over the task's atoms.
  std::vector<GroundLiteral> ground_all(const std::vector<pddl::Literal>& ground) const;
  // The model a domain's preconditions give every ground action.
  Model model_of(const pddl::Domain& with_preconditions) const;

 private:
  std::string key(const std::string& pred, const std::vector<std::string>& args) const;

  pddl::Domain domain_;
  std::vector<pddl::Typed> objects_;
  std::vector<pddl::Atom> atoms_;
  std::unordered_map<std::string, int> atom_index_;
  std::vector<GroundAction> actions_;
  std::vector<std::vector<int>> by_schema_;
  std::unordered_map<std::string, int> action_index_;
};

bool satisfied(const std::vector<GroundLiteral>& lits, const State& s);  // all hold
bool satisfied(const std::vector<Clause>& cnf, const State& s);          // each has one that holds

// The truth: executes ground actions under the true domain's preconditions.
class World {
 public:
  World(const Task& task, const pddl::Domain& true_domain, State initial)
      : task_(task), model_(task.model_of(true_domain)), state_(std::move(initial)) {}
  // False, and no change, when the true precondition does not hold.
  bool execute(int g);
  bool applicable(int g) const { return satisfied(model_[static_cast<std::size_t>(g)], state_); }
  const State& state() const { return state_; }

 private:
  const Task& task_;
  Model model_;
  State state_;
};

// What the learner may do to the world: try a ground action, look at the atoms.
class ActionExecutor {
 public:
  virtual ~ActionExecutor() = default;
  virtual bool try_action(int g) = 0;  // a failed action leaves the world unchanged
  virtual State observe() = 0;
};

class SimulatedActionExecutor final : public ActionExecutor {
 public:
  explicit SimulatedActionExecutor(World& w) : world_(w) {}
  bool try_action(int g) override {
    ++tried_;
    return world_.execute(g);
  }
  State observe() override { return world_.state(); }
  int tried() const { return tried_; }

 private:
  World& world_;
  int tried_ = 0;
};

struct SearchLimits {
  int max_nodes = 20000;  // expanded states
  int weight = 0;         // f = steps + weight * heuristic; 0 = breadth first (shortest plan)
};

// Best-first search from `start` for a state where `distance` is 0 (distance is also the
// heuristic: e.g. unsatisfied goal literals). Never uses ground action `forbidden`.
// nullopt when no plan within the limits; `exhausted` (if given) is then set true when every
// state the model reaches was expanded (no plan exists under the model), false when the
// node limit stopped the search.
std::optional<std::vector<int>> search(const Task& task, const Model& model, const State& start,
                                       const std::function<int(const State&)>& distance, SearchLimits limits,
                                       int forbidden = -1, bool* exhausted = nullptr);
// distance = number of literals of `goal` false in the state.
int unsatisfied(const std::vector<GroundLiteral>& goal, const State& s);

}  // namespace rig::strips
