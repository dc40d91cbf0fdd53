#include "planning_host/route_domain.hpp"

#include <cmath>

namespace rig::planning {

using route::Action;
using route::Cell;
using route::Dir;
using route::State;

namespace {

RouteRule turn_rule(std::string name, Dir (*turn)(Dir), Action action) {
  return RouteRule{std::move(name),
                   [turn](const RouteModel& m, const State& s) { return m.passable_towards(s.cell(), turn(s.dir)); },
                   [turn](const RouteModel&, const State& s) { return State{s.x, s.y, turn(s.dir)}; }, action};
}

int turns_of(const RoutePossibility& p) { return p.action == Action::GoAhead ? 0 : 1; }

template <class Distance>
RouteCriterion distance_criterion(std::string name, Distance dist) {
  return {std::move(name), [dist](const RouteModel&, const State&, const RoutePossibility& p, const State& subgoal,
                                  const State& goal) {
            const Cell e = entry_cell(p);
            const double to_sub = p.reached == subgoal ? -1.0 : dist(e, subgoal.cell());
            return pss::Score{{to_sub, static_cast<double>(turns_of(p)), dist(e, goal.cell())}};
          }};
}

double manhattan_d(Cell a, Cell b) { return route::manhattan(a, b); }
double euclidean_d(Cell a, Cell b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

Cell entry_cell(const RoutePossibility& p) {
  return p.action == Action::GoAhead ? p.state.cell() : route::step(p.state.cell(), p.state.dir);
}

std::optional<RouteRule> standard_rule(std::string_view name) {
  if (name == "go-ahead")
    return RouteRule{"go-ahead", [](const RouteModel& m, const State& s) { return m.passable_towards(s.cell(), s.dir); },
                     [](const RouteModel&, const State& s) {
                       return State{s.x + route::dx(s.dir), s.y + route::dy(s.dir), s.dir};
                     },
                     Action::GoAhead};
  if (name == "turn-left") return turn_rule("turn-left", route::turn_left, Action::TurnLeft);
  if (name == "turn-right") return turn_rule("turn-right", route::turn_right, Action::TurnRight);
  if (name == "turn-around") return turn_rule("turn-around", route::turn_around, Action::TurnAround);
  return std::nullopt;
}

RouteRuleBook standard_rules() {
  RouteRuleBook b;
  for (const char* n : {"go-ahead", "turn-left", "turn-right", "turn-around"}) b.add(*standard_rule(n));
  return b;
}

std::optional<RouteCriterion> criterion_by_name(std::string_view name) {
  if (name == "manhattan") return distance_criterion("manhattan", manhattan_d);
  if (name == "euclidean") return distance_criterion("euclidean", euclidean_d);
  if (name == "fewest-turns") {
    auto m = distance_criterion("manhattan", manhattan_d);
    return RouteCriterion{"fewest-turns", [m](const RouteModel& model, const State& cur, const RoutePossibility& p,
                                              const State& sub, const State& goal) {
                            const pss::Score s = m.score(model, cur, p, sub, goal);
                            return pss::Score{{s.v[1], s.v[0], s.v[2]}};
                          }};
  }
  return std::nullopt;
}

std::vector<std::string> criterion_names() { return {"manhattan", "euclidean", "fewest-turns"}; }

}  // namespace rig::planning
