// plan_checker: an oracle for fleet plans written from the route map and the motion rules
// alone (fleet_plan.hpp's file comment), sharing no code with the planners or with
// first_conflict / illegal_motion:
//   - every robot's steps are contiguous from its start at tick 0, start and stop at
//     decision points, follow the lines (a go-ahead runs cell by cell to the first decision
//     point), turn only towards a passable line, and last their motion's ticks;
//   - the cells each robot holds (its step's cells over the step's closed interval, its
//     goal once parked) are never shared at any tick;
//   - bodies: sampled every half tick, each robot's body centre (moving one cell per tick
//     along its leg) stays at least one body length from every other's (no swaps: two
//     robots trading cells pass through each other's centre half-way).
// Returns the first violation, or the empty string. Cost: O(ticks * robots^2).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "planning_host/fleet/fleet_planner.hpp"

namespace rig::planning::fleet::check {

constexpr double kBodyLength_cells = 0.30 / 0.5;  // 0.30 m body, 0.5 m cells

inline route::Dir rotated(Motion m, route::Dir d) {
  switch (m) {
    case Motion::TurnLeft: return route::turn_left(d);
    case Motion::TurnRight: return route::turn_right(d);
    case Motion::TurnAround: return route::turn_around(d);
    default: return d;
  }
}

// The cells a step holds, walked on the model; empty when the go-ahead leaves the lines.
inline std::vector<route::Cell> cells_of(const RouteModel& m, const Step& s, std::string& why) {
  std::vector<route::Cell> out{s.from.cell()};
  if (s.motion != Motion::GoAhead) return out;
  route::Cell c = s.from.cell();
  do {
    c = route::step(c, s.from.dir);
    if (!m.passable(c)) {
      why = "a go-ahead off the passable lines";
      return {};
    }
    out.push_back(c);
  } while (!m.lines().is_decision_point(c));
  return out;
}

inline std::string step_error(const RouteModel& m, const Step& s, route::State at, Tick t, std::vector<route::Cell>& cells) {
  if (!(s.from == at) || s.start != t) return "not contiguous";
  if (!m.lines().is_decision_point(at.cell())) return "starts between decision points";
  std::string why;
  cells = cells_of(m, s, why);
  if (!why.empty()) return why;
  const Tick ticks = s.end - s.start;
  switch (s.motion) {
    case Motion::GoAhead: {
      const int n = static_cast<int>(cells.size()) - 1;
      if (!(s.to == route::State{cells.back().x, cells.back().y, at.dir}) || s.cells != n) return "a go-ahead that does not end at the next decision point";
      return ticks == n ? "" : "a go-ahead of the wrong duration";
    }
    case Motion::Wait: return s.to == at && ticks == 1 ? "" : "not a wait of one tick";
    default: {
      const route::Dir d = rotated(s.motion, at.dir);
      if (!(s.to == route::State{at.x, at.y, d})) return "a turn to the wrong heading";
      if (!m.passable(route::step(at.cell(), d))) return "a turn towards no passable line";
      return ticks == (s.motion == Motion::TurnAround ? 2 : 1) ? "" : "a turn of the wrong duration";
    }
  }
}

struct Track {
  std::vector<Step> steps;
  std::vector<std::vector<route::Cell>> cells;  // per step
  route::State start;
  Tick arrival = 0;
};

// The body centre at time t [ticks] in cell units.
inline std::pair<double, double> centre(const Track& tr, double t) {
  for (std::size_t k = 0; k < tr.steps.size(); ++k) {
    const Step& s = tr.steps[k];
    if (t > s.end) continue;
    if (s.motion != Motion::GoAhead || t <= s.start) return {s.from.x, s.from.y};
    const double f = t - s.start;
    const route::Cell d = route::step(route::Cell{0, 0}, s.from.dir);
    return {s.from.x + f * d.x, s.from.y + f * d.y};
  }
  const route::State end = tr.steps.empty() ? tr.start : tr.steps.back().to;
  return {end.x, end.y};
}

inline std::string violation(const RouteModel& m, const FleetPlan& plan, const std::vector<RobotTask>& tasks) {
  if (plan.robots.size() != tasks.size()) return "one plan per robot expected";
  std::vector<Track> tracks;
  Tick last = 0;
  for (std::size_t r = 0; r < tasks.size(); ++r) {
    const RobotPlan& p = plan.robots[r];
    Track tr{p.steps, {}, tasks[r].start, p.arrival()};
    if (!(p.start == tasks[r].start)) return tasks[r].name + ": not from its start";
    route::State at = p.start;
    Tick t = 0;
    for (std::size_t k = 0; k < p.steps.size(); ++k) {
      std::vector<route::Cell> cells;
      if (auto why = step_error(m, p.steps[k], at, t, cells); !why.empty())
        return tasks[r].name + " step " + std::to_string(k) + ": " + why;
      tr.cells.push_back(cells);
      at = p.steps[k].to;
      t = p.steps[k].end;
    }
    if (!(at.cell() == tasks[r].goal.cell) || (tasks[r].goal.dir && at.dir != *tasks[r].goal.dir))
      return tasks[r].name + ": does not end at its goal";
    last = std::max(last, t);
    tracks.push_back(std::move(tr));
  }
  // The cells a robot holds at tick t.
  auto held = [&](const Track& tr, Tick t) {
    std::vector<route::Cell> out;
    for (std::size_t k = 0; k < tr.steps.size(); ++k)
      if (tr.steps[k].start <= t && t <= tr.steps[k].end) out.insert(out.end(), tr.cells[k].begin(), tr.cells[k].end());
    const route::State end = tr.steps.empty() ? tr.start : tr.steps.back().to;
    if (t >= tr.arrival) out.push_back(end.cell());
    return out;
  };
  std::vector<int> owner(static_cast<std::size_t>(m.width() * m.height()));
  for (Tick t = 0; t <= last + 1; ++t) {
    std::fill(owner.begin(), owner.end(), -1);
    for (std::size_t a = 0; a < tracks.size(); ++a)
      for (const route::Cell& c : held(tracks[a], t)) {
        int& o = owner[static_cast<std::size_t>(c.y * m.width() + c.x)];
        if (o >= 0 && o != static_cast<int>(a))
          return tasks[static_cast<std::size_t>(o)].name + " and " + tasks[a].name + " both hold (" + std::to_string(c.x) +
                 "," + std::to_string(c.y) + ") at tick " + std::to_string(t);
        o = static_cast<int>(a);
      }
    for (std::size_t a = 0; a < tracks.size(); ++a)
      for (std::size_t b = a + 1; b < tracks.size(); ++b)
        for (double half : {0.0, 0.5}) {
          const auto [ax, ay] = centre(tracks[a], t + half);
          const auto [bx, by] = centre(tracks[b], t + half);
          if (std::hypot(ax - bx, ay - by) < kBodyLength_cells)
            return tasks[a].name + " and " + tasks[b].name + " closer than a body at tick " + std::to_string(t + half);
        }
  }
  return "";
}

}  // namespace rig::planning::fleet::check
