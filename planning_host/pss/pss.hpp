// pss: the problem solving system of PAPER.md §2, independent of any domain.
//
// What lives here (one place for each concept of the paper):
//   Rule / RuleBook        a rule as data: name, applicability condition, effect on the
//                          model, the action it turns into. Rules can be added, removed or
//                          replaced while planning (RuleBook keeps book order = tie order).
//   Score / Criterion      a pluggable evaluation criterion; smaller scores rank first,
//                          compared lexicographically.
//   Possibility            P_ij: a successor produced by a rule, with where SIM takes it.
//   build_possibilities    steps 5-6 of §2.2: apply every applicable rule, SIM each
//                          result to the next decision point, sort by the criterion.
//   DeqP / DeqE            the two deques of §2.3 (DEQ_P newest at the left = front).
//   OperatorEntry          operator input entering through DEQ_P with an interrupt.
//   Pss                    the §2.2 loop as single steps: expand, choose, SIM, push,
//                          backtrack; transfer to DEQ_E on request; confirm/cancel.
//                          A handed transition that backtracking must undo is marked
//                          `retracting` and cancel-requested; it is never re-handed, and
//                          the unwinding waits for the executor's confirmation.
//
// A domain D supplies (checked by the PssDomain concept):
//   D::State, D::Model, D::Action, D::Goal, D::Instruction (operator instruction for an
//   abnormal state; std::monostate if the domain has none), and
//   static bool D::contains(const State&, const Goal&)                    steps 1 and 3
//   static std::optional<State> D::simulate(const Model&, const State& current,
//                                           const State& possibility, const Action&)
//       SIM: runs the virtual robot from the possibility to the next decision point;
//       nullopt when the transition cannot be simulated on the model.
//   static std::uint64_t D::key(const State&)        identity of a state (visited set)
// and optionally
//   static std::uint64_t D::place(const State&)      where a state is, ignoring e.g. the
//       heading. A possibility that moves to a place already on the DEQ_P chain is a
//       loop and is not a new candidate (a transition staying in place, like a turn, is
//       allowed): this makes the planner back out of dead ends instead of planning to
//       drive in and turn round. Without place(), key() is used.
//
// Concurrency: none. Pss is single-threaded and deterministic: the same calls in the
// same order give the same results. Memory: O(states on DEQ_P x rules) plus the visited
// set, O(states expanded since the last start()).
#pragma once

#include <algorithm>
#include <array>
#include <compare>
#include <concepts>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>
#include <vector>

namespace rig::pss {

template <class D>
concept PssDomain = requires(const typename D::Model& m, const typename D::State& s,
                             const typename D::Action& a, const typename D::Goal& g) {
  typename D::Instruction;
  { D::contains(s, g) } -> std::convertible_to<bool>;
  { D::simulate(m, s, s, a) } -> std::same_as<std::optional<typename D::State>>;
  { D::key(s) } -> std::convertible_to<std::uint64_t>;
};

// Lexicographic score, smaller is better. Three components cover "primary measure, then
// tie-breakers"; unused components stay 0.
struct Score {
  std::array<double, 3> v{0.0, 0.0, 0.0};
  friend auto operator<=>(const Score&, const Score&) = default;
};

template <PssDomain D>
struct Rule {
  std::string name;
  // Applicability condition on the model in the current state.
  std::function<bool(const typename D::Model&, const typename D::State&)> applies;
  // Effect on the model: the successor state P_ij (before SIM runs it on).
  std::function<typename D::State(const typename D::Model&, const typename D::State&)> effect;
  typename D::Action action{};  // the action command this rule turns into
};

// Rules in book order. Book order breaks ties the criterion leaves (stable sort).
template <PssDomain D>
class RuleBook {
 public:
  // False (and no change) when a rule of that name exists or the rule is incomplete.
  bool add(Rule<D> r) {
    if (r.name.empty() || !r.applies || !r.effect || find(r.name)) return false;
    rules_.push_back(std::move(r));
    return true;
  }
  bool remove(std::string_view name) {
    auto it = std::find_if(rules_.begin(), rules_.end(), [&](const Rule<D>& r) { return r.name == name; });
    if (it == rules_.end()) return false;
    rules_.erase(it);
    return true;
  }
  // Replaces the rule of the same name in place (keeps its book position).
  bool replace(Rule<D> r) {
    for (auto& old : rules_)
      if (old.name == r.name && r.applies && r.effect) {
        old = std::move(r);
        return true;
      }
    return false;
  }
  const Rule<D>* find(std::string_view name) const {
    for (const auto& r : rules_)
      if (r.name == name) return &r;
    return nullptr;
  }
  const std::vector<Rule<D>>& rules() const { return rules_; }

 private:
  std::vector<Rule<D>> rules_;
};

template <PssDomain D>
struct Possibility {
  std::string rule;               // name of the rule that produced it
  typename D::Action action{};
  typename D::State state{};      // P_ij, the rule's effect on the current state
  typename D::State reached{};    // where SIM takes the virtual robot: next decision point
  Score score{};
};

template <PssDomain D>
using CriterionFn = std::function<Score(const typename D::Model&, const typename D::State& current,
                                        const Possibility<D>&, const typename D::Goal& subgoal,
                                        const typename D::Goal& goal)>;

template <PssDomain D>
struct Criterion {
  std::string name;
  CriterionFn<D> score;
};

// Steps 5-6 of §2.2 for one state. Every applicable rule (book order) gives one
// possibility; SIM runs it to the next decision point (a rule whose result SIM rejects
// gives none); with a criterion the list is stable-sorted by score.
// Cost: O(rules x (applies + effect + simulate)) + O(k log k) for k possibilities.
template <PssDomain D>
std::vector<Possibility<D>> build_possibilities(const RuleBook<D>& book, const typename D::Model& model,
                                                const typename D::State& current,
                                                const Criterion<D>* criterion,
                                                const typename D::Goal& subgoal,
                                                const typename D::Goal& goal) {
  std::vector<Possibility<D>> out;
  for (const auto& r : book.rules()) {
    if (!r.applies(model, current)) continue;
    Possibility<D> p;
    p.rule = r.name;
    p.action = r.action;
    p.state = r.effect(model, current);
    auto reached = D::simulate(model, current, p.state, p.action);
    if (!reached) continue;
    p.reached = *reached;
    out.push_back(std::move(p));
  }
  if (criterion && criterion->score) {
    for (auto& p : out) p.score = criterion->score(model, current, p, subgoal, goal);
    std::stable_sort(out.begin(), out.end(),
                     [](const Possibility<D>& a, const Possibility<D>& b) { return a.score < b.score; });
  }
  return out;
}

// Operator input (§2.3): enters DEQ_P at the newest end with an interrupt; Pss takes it
// in at the next safe point (the start of its next step, before any possibility list is
// built). Lists built before that point keep the ranking they were built with.
template <PssDomain D>
struct OperatorEntry {
  struct AddRule { Rule<D> rule; };
  struct RemoveRule { std::string name; };
  struct ReplaceRule { Rule<D> rule; };
  struct SetCriterion { Criterion<D> criterion; };
  struct Instruct { typename D::Instruction instruction; };  // abnormal-state instruction
  std::variant<AddRule, RemoveRule, ReplaceRule, SetCriterion, Instruct> what;
};

// One planned state on DEQ_P with its backtracking stack.
template <PssDomain D>
struct DeqPNode {
  typename D::State state{};
  bool expanded = false;                      // possibility list P_i built
  std::vector<Possibility<D>> untried;        // P_i minus what was taken, best first
  std::optional<Possibility<D>> chosen;       // transition to the next newer node
  std::uint32_t deq_e_id = 0;                 // != 0: `chosen` is on DEQ_E under this id
  bool retracting = false;                    // backtracking is taking `chosen` back
};

// DEQ_P: the chain of planned states, newest at the front ("left"), and operator entries
// waiting at the newest end. The oldest node is the present state of the real robot.
template <PssDomain D>
struct DeqP {
  std::deque<DeqPNode<D>> nodes;              // front = newest, back = oldest
  std::deque<OperatorEntry<D>> operator_entries;  // front = newest
};

enum class DeqEStatus : std::uint8_t {
  Handed,           // given to the executor; awaiting its report
  CancelRequested,  // retracted by the planner; awaiting the executor's confirmation
};

// DEQ_E: executable (state, action) pairs in execution order (front = next to execute).
template <PssDomain D>
struct DeqEEntry {
  std::uint32_t id = 0;
  typename D::State state{};     // where the action starts
  typename D::Action action{};
  typename D::State target{};    // the planned state after the action
  DeqEStatus status = DeqEStatus::Handed;
};

// The §2.2 loop, one step at a time, with the §2.3 deques.
template <PssDomain D>
class Pss {
 public:
  using State = typename D::State;
  using Goal = typename D::Goal;
  using Model = typename D::Model;
  // Step 2: the subgoal for the current state; empty function = the goal is the subgoal.
  using SubgoalFn = std::function<Goal(const State& current)>;
  // Receives operator instructions for abnormal states when they are taken in.
  using InstructionFn = std::function<void(const typename D::Instruction&)>;

  enum class Kind : std::uint8_t {
    TookInOperator,       // operator entries taken in at this safe point
    AtGoal,               // step 1: the newest state contains the goal
    Expanded,             // steps 5-6: possibility list built for the newest state
    Pushed,               // steps 7-9: best untried possibility simulated and pushed
    Backtracked,          // step 4: newest state popped
    AwaitingCancellation, // backtracking needs a DEQ_E entry back from the executor
    Exhausted,            // step 4 at the oldest end: re-planning (step 0) is needed
    Empty,                // nothing planned: start() not called or plan dropped
  };
  struct Step {
    Kind kind = Kind::Empty;
    State state{};                             // the state the step worked on
    Goal subgoal{};
    std::vector<Possibility<D>> possibilities; // Expanded: the ranked list
    std::optional<Possibility<D>> taken;       // Pushed: the chosen possibility
    std::uint32_t cancel_id = 0;               // AwaitingCancellation: the DEQ_E entry wanted back
    std::size_t operator_entries = 0;          // TookInOperator: how many
  };

  Pss(RuleBook<D> rules, Criterion<D> criterion) : rules_(std::move(rules)), criterion_(std::move(criterion)) {}

  void set_subgoal_fn(SubgoalFn f) { subgoal_fn_ = std::move(f); }
  // Experience ranking ("a plan once made may be kept and reused", §2): states pushed in
  // earlier planning episodes for the same goal rank after fresher ones (fewest pushes
  // first, then the criterion; a possibility reaching the goal always first). Without a
  // global mode this keeps re-planning after execution from repeating the same trial
  // forever (node counting). Off by default: with subgoals from a global route it would
  // only get in the way.
  void set_experience_ranking(bool on) { experience_ranking_ = on; }
  void set_instruction_fn(InstructionFn f) { instruction_fn_ = std::move(f); }
  const RuleBook<D>& rules() const { return rules_; }
  const Criterion<D>& criterion() const { return criterion_; }
  const DeqP<D>& deq_p() const { return deq_p_; }
  const std::deque<DeqEEntry<D>>& deq_e() const { return deq_e_; }
  const Goal& goal() const { return goal_; }
  bool interrupt_pending() const { return !deq_p_.operator_entries.empty(); }

  static std::uint64_t place_of(const State& s) {
    if constexpr (requires { D::place(s); }) return D::place(s);
    else return D::key(s);
  }

  // Step 0: plan afresh from the present state. The backtracking stack and the visited
  // set are dropped; DEQ_E is left alone (entries on it are the executor's business
  // until confirmed or cancelled). Operator entries still waiting are kept.
  void start(const State& present, const Goal& goal) {
    bool same_goal = false;
    if constexpr (std::equality_comparable<Goal>) same_goal = has_goal_ && goal == goal_;
    if (!same_goal) experience_.clear();
    has_goal_ = true;
    ++experience_[D::key(present)];
    goal_ = goal;
    deq_p_.nodes.clear();
    visited_.clear();
    chain_places_.clear();
    deq_p_.nodes.push_front(node_at(present));
    visited_.insert(D::key(present));
    chain_places_.insert(place_of(present));
  }

  // Operator input with an interrupt: queued at DEQ_P's newest end, taken in by step().
  void interrupt(OperatorEntry<D> e) { deq_p_.operator_entries.push_front(std::move(e)); }

  // One step of the §2.2 loop on the model. An expanding step costs O(rules) applications
  // and SIM runs plus the sort; every other step O(untried possibilities).
  Step step(const Model& model) {
    Step out;
    if (!deq_p_.operator_entries.empty()) {
      out.kind = Kind::TookInOperator;
      out.operator_entries = take_in_operator_entries();
      return out;
    }
    if (deq_p_.nodes.empty()) return out;  // Kind::Empty
    DeqPNode<D>& top = deq_p_.nodes.front();
    out.state = top.state;
    if (D::contains(top.state, goal_)) {
      out.kind = Kind::AtGoal;
      return out;
    }
    out.subgoal = subgoal_fn_ ? subgoal_fn_(top.state) : goal_;
    if (!top.expanded) {
      auto ps = build_possibilities<D>(rules_, model, top.state, &criterion_, out.subgoal, goal_);
      std::erase_if(ps, [&](const Possibility<D>& p) { return !is_new(top.state, p); });
      if (experience_ranking_) rank_by_experience(ps);
      top.untried = ps;
      top.expanded = true;
      out.kind = Kind::Expanded;
      out.possibilities = std::move(ps);
      return out;
    }
    std::erase_if(top.untried, [&](const Possibility<D>& p) { return !is_new(top.state, p); });
    if (top.untried.empty()) {
      if (deq_p_.nodes.size() == 1) {
        out.kind = Kind::Exhausted;
        return out;
      }
      DeqPNode<D>& older = deq_p_.nodes[1];
      if (older.deq_e_id != 0) {
        // The transition into `top` is on DEQ_E: it must come back before unwinding.
        out.cancel_id = older.deq_e_id;
        out.kind = Kind::AwaitingCancellation;
        older.retracting = true;
        request_cancel(older.deq_e_id);
        return out;
      }
      remove_chain_place(top.state);
      deq_p_.nodes.pop_front();
      deq_p_.nodes.front().chosen.reset();
      deq_p_.nodes.front().retracting = false;
      out.kind = Kind::Backtracked;
      return out;
    }
    Possibility<D> p = std::move(top.untried.front());
    top.untried.erase(top.untried.begin());
    top.chosen = p;
    visited_.insert(D::key(p.reached));
    chain_places_.insert(place_of(p.reached));
    ++experience_[D::key(p.reached)];
    out.kind = Kind::Pushed;
    out.taken = p;
    deq_p_.nodes.push_front(node_at(p.reached));
    return out;
  }

  // Number of planned transitions on DEQ_P not yet on DEQ_E.
  std::size_t transferable() const {
    std::size_t n = 0;
    for (const auto& node : deq_p_.nodes)
      if (node.chosen && node.deq_e_id == 0 && !node.retracting) ++n;
    return n;
  }
  bool cancellations_pending() const {
    return std::any_of(deq_e_.begin(), deq_e_.end(),
                       [](const DeqEEntry<D>& e) { return e.status == DeqEStatus::CancelRequested; });
  }

  // On the execution side's request: converts up to n of the oldest planned transitions
  // not yet transferred into (state, action) pairs on DEQ_E and returns them. Nothing is
  // handed out while a cancellation is unresolved (the executor's queue is in doubt).
  std::vector<DeqEEntry<D>> transfer(std::size_t n) {
    std::vector<DeqEEntry<D>> out;
    if (cancellations_pending()) return out;
    for (auto it = deq_p_.nodes.rbegin(); it != deq_p_.nodes.rend() && out.size() < n; ++it) {
      if (!it->chosen || it->retracting) break;  // nothing after a retraction is valid
      if (it->deq_e_id != 0) continue;
      DeqEEntry<D> e{next_id_++, it->state, it->chosen->action, it->chosen->reached, DeqEStatus::Handed};
      it->deq_e_id = e.id;
      deq_e_.push_back(e);
      out.push_back(e);
    }
    return out;
  }

  enum class Confirm : std::uint8_t { Ok, UnknownId, OutOfOrder, WasCancelRequested };

  // The executor confirms the oldest handed action ran: its start state leaves DEQ_P and
  // can no longer be backtracked; the next node becomes the present state.
  // A confirmation of a cancel-requested entry still counts (the cancel came too late):
  // the result says so and the caller must re-plan from the new present state.
  Confirm confirm_executed(std::uint32_t id) {
    if (deq_e_.empty() || std::none_of(deq_e_.begin(), deq_e_.end(), [&](auto& e) { return e.id == id; }))
      return Confirm::UnknownId;
    if (deq_e_.front().id != id) return Confirm::OutOfOrder;
    const bool was_cancel = deq_e_.front().status == DeqEStatus::CancelRequested;
    deq_e_.pop_front();
    if (!deq_p_.nodes.empty() && deq_p_.nodes.back().deq_e_id == id) {
      remove_chain_place(deq_p_.nodes.back().state);
      deq_p_.nodes.pop_back();
    }
    return was_cancel ? Confirm::WasCancelRequested : Confirm::Ok;
  }

  // The executor confirms it dropped a cancel-requested action without running it.
  bool confirm_cancelled(std::uint32_t id) {
    auto it = std::find_if(deq_e_.begin(), deq_e_.end(), [&](auto& e) { return e.id == id; });
    if (it == deq_e_.end() || it->status != DeqEStatus::CancelRequested) return false;
    deq_e_.erase(it);
    for (auto& node : deq_p_.nodes)
      if (node.deq_e_id == id) node.deq_e_id = 0;
    return true;
  }

  // Marks every handed DEQ_E entry cancel-requested (after a failed execution, or when
  // the plan is abandoned). Returns the ids, oldest first.
  std::vector<std::uint32_t> cancel_all_handed() {
    std::vector<std::uint32_t> ids;
    for (auto& e : deq_e_)
      if (e.status == DeqEStatus::Handed) {
        e.status = DeqEStatus::CancelRequested;
        ids.push_back(e.id);
      }
    return ids;
  }
  std::vector<std::uint32_t> pending_cancellations() const {
    std::vector<std::uint32_t> ids;
    for (const auto& e : deq_e_)
      if (e.status == DeqEStatus::CancelRequested) ids.push_back(e.id);
    return ids;
  }
  // Drops the oldest DEQ_E entry after a failed execution of it. True if it was there.
  bool drop_failed(std::uint32_t id) {
    if (deq_e_.empty() || deq_e_.front().id != id) return false;
    deq_e_.pop_front();
    return true;
  }

 private:
  // Fewest pushes first, the criterion's order among equals — except that a possibility
  // reaching the goal ranks first: having planned through the goal before is no reason
  // to go elsewhere when it is one step away.
  void rank_by_experience(std::vector<Possibility<D>>& ps) const {
    auto rank = [&](const Possibility<D>& p) {
      return std::pair{D::contains(p.reached, goal_) ? 0 : 1, pushes(p.reached)};
    };
    std::stable_sort(ps.begin(), ps.end(),
                     [&](const Possibility<D>& a, const Possibility<D>& b) { return rank(a) < rank(b); });
  }
  std::size_t pushes(const State& s) const {
    auto it = experience_.find(D::key(s));
    return it == experience_.end() ? 0 : it->second;
  }

  // Step 4's "new candidate": not visited since start(), and not a loop back to a place
  // on the chain — unless it stays in place (a turn) or reaches the goal (a goal may
  // need its place revisited to be entered with the right heading).
  bool is_new(const State& current, const Possibility<D>& p) const {
    if (visited_.contains(D::key(p.reached))) return false;
    const auto place = place_of(p.reached);
    return place == place_of(current) || !chain_places_.contains(place) || D::contains(p.reached, goal_);
  }
  void remove_chain_place(const State& s) {
    auto it = chain_places_.find(place_of(s));
    if (it != chain_places_.end()) chain_places_.erase(it);
  }

  static DeqPNode<D> node_at(const State& s) {
    DeqPNode<D> n;
    n.state = s;
    return n;
  }

  // Retracting a handed entry also retracts every newer handed one (they depend on it).
  void request_cancel(std::uint32_t from_id) {
    bool on = false;
    for (auto& e : deq_e_) {
      if (e.id == from_id) on = true;
      if (on && e.status == DeqEStatus::Handed) e.status = DeqEStatus::CancelRequested;
    }
  }

  std::size_t take_in_operator_entries() {
    std::size_t n = 0;
    // Oldest first, so a later entry overrides an earlier one.
    while (!deq_p_.operator_entries.empty()) {
      OperatorEntry<D> e = std::move(deq_p_.operator_entries.back());
      deq_p_.operator_entries.pop_back();
      ++n;
      std::visit(
          [&](auto& w) {
            using W = std::decay_t<decltype(w)>;
            if constexpr (std::is_same_v<W, typename OperatorEntry<D>::AddRule>) rules_.add(std::move(w.rule));
            else if constexpr (std::is_same_v<W, typename OperatorEntry<D>::RemoveRule>) rules_.remove(w.name);
            else if constexpr (std::is_same_v<W, typename OperatorEntry<D>::ReplaceRule>) rules_.replace(std::move(w.rule));
            else if constexpr (std::is_same_v<W, typename OperatorEntry<D>::SetCriterion>) criterion_ = std::move(w.criterion);
            else if (instruction_fn_) instruction_fn_(w.instruction);
          },
          e.what);
    }
    return n;
  }

  RuleBook<D> rules_;
  Criterion<D> criterion_;
  SubgoalFn subgoal_fn_;
  InstructionFn instruction_fn_;
  Goal goal_{};
  DeqP<D> deq_p_;
  std::deque<DeqEEntry<D>> deq_e_;
  std::unordered_set<std::uint64_t> visited_;
  std::unordered_multiset<std::uint64_t> chain_places_;  // place_of() of every DEQ_P node
  std::unordered_map<std::uint64_t, std::size_t> experience_;  // pushes per state, this goal
  bool experience_ranking_ = false;
  bool has_goal_ = false;
  std::uint32_t next_id_ = 1;
};

}  // namespace rig::pss
