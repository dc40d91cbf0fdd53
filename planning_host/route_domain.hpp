// route_domain: the route search of PAPER.md §3.1 as a PSS domain.
//
// State S(x, y, dir); the model is a RouteModel; the goal a state. Rules (as data, see
// standard_rules): go-ahead, turn-left, turn-right, turn-around. Each rule's effect is
// the immediate successor — go-ahead moves one cell, a turn changes the heading in place
// — and SIM (RouteDomain::simulate) runs the virtual robot on to the next decision point.
//
// Evaluation criteria (criterion_by_name):
//   manhattan  (default) [Manhattan distance from the cell the possibility enters to the
//              subgoal, or -1 when SIM reaches the subgoal state] then turns (0 for
//              go-ahead, 1 for a turn), then Manhattan distance to the goal. Ranks the
//              first possibilities of §3.1 (3,4), (4,3), (2,3).
//   euclidean  the same with Euclidean distances (the paper's note: this would put
//              (4,3) first when ranking against the goal).
//   fewest-turns  turns first, then the manhattan criterion.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "planning_host/pss/pss.hpp"
#include "planning_host/route_model.hpp"

namespace rig::planning {

// Operator instruction for an abnormal state (§2.3): a cell is impassable, or passable again.
struct CellInstruction {
  route::Cell cell;
  bool blocked = true;
};

struct RouteDomain {
  using State = route::State;
  using Action = route::Action;
  using Goal = route::State;
  using Model = RouteModel;
  using Instruction = CellInstruction;

  static bool contains(const State& s, const Goal& g) { return s == g; }
  // SIM: a go-ahead possibility runs on along the line to the next decision point (and
  // fails if a known-blocked cell lies on the way); a turn stays where it is.
  static std::optional<State> simulate(const Model& m, const State& current, const State& p, const Action& a) {
    if (a != Action::GoAhead) return m.passable(p.cell()) ? std::optional<State>(p) : std::nullopt;
    auto leg = m.leg(current);
    if (!leg) return std::nullopt;
    return State{leg->end.x, leg->end.y, p.dir};
  }
  static std::uint64_t key(const State& s) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(s.y)) << 34) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(s.x)) << 2) | static_cast<std::uint64_t>(s.dir);
  }
  static std::uint64_t place(const State& s) { return key(State{s.x, s.y, route::Dir::N}); }
};

using RouteRule = pss::Rule<RouteDomain>;
using RouteRuleBook = pss::RuleBook<RouteDomain>;
using RouteCriterion = pss::Criterion<RouteDomain>;
using RoutePossibility = pss::Possibility<RouteDomain>;
using RoutePss = pss::Pss<RouteDomain>;
using RouteOperatorEntry = pss::OperatorEntry<RouteDomain>;

// The four motion rules of §3.1, by name: "go-ahead", "turn-left", "turn-right",
// "turn-around". nullopt for any other name.
std::optional<RouteRule> standard_rule(std::string_view name);
RouteRuleBook standard_rules();  // all four, in that order

std::optional<RouteCriterion> criterion_by_name(std::string_view name);
std::vector<std::string> criterion_names();

// The cell the robot enters next if it takes the possibility: for go-ahead the cell it
// moves to, for a turn the cell ahead in the new heading. The paper lists possibilities
// by this cell ("(3,4), (4,3), (2,3)").
route::Cell entry_cell(const RoutePossibility& p);

}  // namespace rig::planning
