#include "planning_host/fleet/config_search.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "route/map_generator.hpp"

namespace rig::planning::fleet {

namespace {

using Node = DecisionGraph::Node;
using Edge = SpaceTimeSearch::Edge;
constexpr std::uint8_t kVirtual = 0xff;  // the step before the first: holds the start

// One robot's part of a configuration, packed into 64 bits for the explored set.
struct Slot {
  Node from = 0;
  std::uint8_t motion = kVirtual;  // index into motions(from), or kVirtual
  std::uint16_t left = 0;          // [tick] until the step ends; 0: the robot decides now
  std::uint64_t key() const { return (std::uint64_t{from} << 24) | (std::uint64_t{motion} << 16) | left; }
};

struct KeyHash {
  std::size_t operator()(const std::vector<std::uint64_t>& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (std::uint64_t v : k) h = (h ^ v) * 0xff51afd7ed558ccdull + (h >> 29);
    return static_cast<std::size_t>(h);
  }
};

// A node of the low-level tree: decider `robot` takes motion `motion`; its parent holds
// the constraints on the deciders before it in the configuration's order.
struct Constraint {
  std::int32_t parent = -1;
  std::int32_t robot = -1;  // -1: the root, no constraint
  std::uint8_t motion = 0;
  std::uint16_t depth = 0;
};

struct Config {
  std::vector<Slot> slots;
  std::vector<float> priority;
  std::vector<int> order;  // the deciders, highest priority first
  std::int32_t parent = -1;
  Tick tick = 0;
  std::vector<Constraint> tree{Constraint{}};
  std::size_t next = 0;  // the next tree node to visit (breadth first)
};

// Decides the deciders' next motions at one configuration (the PIBT successor). Grids of
// the map's size are kept between calls and cleaned through the cells touched.
class Successor {
 public:
  Successor(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, std::uint64_t seed)
      : search_(search), width_(search.model().width()), rng_(seed),
        held_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(search.model().height()), -1),
        taken_(held_.size(), -1), claimed_(held_.size(), -1) {
    for (const RobotTask& t : tasks) {
      h_.push_back(&search.heuristic(t.goal));
      goals_.push_back(t.goal);
    }
  }

  Node at(const Slot& s) const { return s.motion == kVirtual ? s.from : search_.motions(s.from)[s.motion].to; }
  bool at_goal(std::size_t robot, const Slot& s) const { return search_.at_goal(at(s), goals_[robot]); }

  // The next slots under `constraints` (robot, motion), or nullopt when they cannot hold.
  std::optional<std::vector<Slot>> next(const Config& c, const std::vector<std::pair<int, int>>& constraints);

 private:
  template <class F>
  void for_cells(const Slot& s, F&& f) const {
    if (s.motion == kVirtual) return f(search_.graph().cell(DecisionGraph::dp_of(s.from)));
    for_each_held_cell(search_.step(s.from, search_.motions(s.from)[s.motion], 0), f);
  }
  std::size_t index(route::Cell c) const { return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(c.x); }
  Tick cost(int robot, const Edge& e) const { return e.ticks + (*h_[static_cast<std::size_t>(robot)])[e.to]; }
  // True when robot's motion m holds no cell another robot holds now or has just taken.
  bool free(int robot, std::uint8_t m) const;
  bool free_from(int robot, Node from, std::uint8_t m) const;
  void take(int robot, std::uint8_t m);
  bool decide(int robot, bool must_move);
  void clear();

  SpaceTimeSearch& search_;
  int width_;
  route::SplitMix64 rng_;
  std::vector<const std::vector<Tick>*> h_;
  std::vector<Goal> goals_;
  std::vector<int> held_;   // per cell: the robot whose current step holds it, or -1
  std::vector<int> taken_;  // per cell: the decider whose new step holds it, or -1
  // per cell: the waiting robot that wants it next (its better motion was blocked), or -1.
  // Robots decided after it may not take it, except to leave it: without the claim a robot
  // asked to make way drives back in as soon as its leg ends, and the two trade places
  // for ever (PIBT's pusher takes the freed vertex at once; here it must wait a tick).
  std::vector<int> claimed_;
  std::vector<std::size_t> touched_;
  std::vector<Slot> slots_;      // the configuration being decided
  std::vector<int> choice_;      // per robot: the motion decided, -1 not yet (deciders)
  std::vector<char> deciding_;   // per robot: on the inheritance chain now
};

bool Successor::free(int robot, std::uint8_t m) const { return free_from(robot, at(slots_[static_cast<std::size_t>(robot)]), m); }

bool Successor::free_from(int robot, Node from, std::uint8_t m) const {
  bool ok = true;
  const route::Cell here = search_.graph().cell(DecisionGraph::dp_of(at(slots_[static_cast<std::size_t>(robot)])));
  const Slot s{from, m, 0};
  for_cells(s, [&](route::Cell c) {
    const int a = held_[index(c)], b = taken_[index(c)], k = claimed_[index(c)];
    ok = ok && (a < 0 || a == robot) && (b < 0 || b == robot) && (k < 0 || k == robot || c == here);
  });
  return ok;
}

void Successor::take(int robot, std::uint8_t m) {
  choice_[static_cast<std::size_t>(robot)] = m;
  for_cells(Slot{at(slots_[static_cast<std::size_t>(robot)]), m, 0}, [&](route::Cell c) {
    taken_[index(c)] = robot;
    touched_.push_back(index(c));
  });
}

unsigned motion_class(Motion m) { return m == Motion::Wait ? 0 : m == Motion::GoAhead ? 1 : 2; }

// PIBT's step for one decider: its best free motion by lone cost to go; a better motion
// blocked only by undecided deciders makes them move first (they cannot free the cells at
// this tick, but will soon), and this robot waits. must_move: asked by another robot, so
// it does not choose to wait. Returns false when the robot ends up waiting.
bool Successor::decide(int robot, bool must_move) {
  const auto r = static_cast<std::size_t>(robot);
  deciding_[r] = 1;
  const Node here = at(slots_[r]);
  const auto& motions = search_.motions(here);
  std::vector<std::pair<std::uint64_t, std::uint8_t>> ranked;  // (cost, random tie-break) -> motion
  for (std::uint8_t m = 0; m < motions.size(); ++m)
    if ((*h_[r])[motions[m].to] != kForever && !(must_move && motions[m].motion == Motion::Wait))
      // A robot asked to move tries the go-aheads first: a turn leaves it where it is.
      // Among equal costs a wait comes first, then a go-ahead, then a turn: a turn that
      // gains nothing only delays the robot's arrival.
      ranked.emplace_back((std::uint64_t{must_move && motions[m].motion != Motion::GoAhead} << 62) |
                              (static_cast<std::uint64_t>(cost(robot, motions[m])) << 32) |
                              (std::uint64_t{motion_class(motions[m].motion)} << 30) | (rng_.next() & 0x3fffffffu),
                          m);
  std::sort(ranked.begin(), ranked.end());
  const Tick wait_cost = kWaitTicks + (*h_[r])[here];
  int wanted = -1;  // the best motion better than waiting, when blocked
  for (const auto& [rank, m] : ranked) {
    if (free(robot, m)) {
      take(robot, m);
      return motions[m].motion != Motion::Wait;
    }
    if (!must_move && cost(robot, motions[m]) >= wait_cost) continue;
    if (wanted < 0 && cost(robot, motions[m]) < wait_cost) wanted = m;
    // Only robots standing on the motion's cells are asked: one whose ending leg merely
    // covers them frees them at the next tick anyway.
    std::vector<int> blockers;
    for_cells(Slot{here, m, 0}, [&](route::Cell c) {
      const int a = held_[index(c)];
      if (a >= 0 && a != robot && choice_[static_cast<std::size_t>(a)] < 0 && !deciding_[static_cast<std::size_t>(a)] &&
          slots_[static_cast<std::size_t>(a)].left == 0 &&
          search_.graph().cell(DecisionGraph::dp_of(at(slots_[static_cast<std::size_t>(a)]))) == c)
        blockers.push_back(a);
    });
    for (int b : blockers)
      if (choice_[static_cast<std::size_t>(b)] < 0) decide(b, true);
  }
  take(robot, static_cast<std::uint8_t>(motions.size() - 1));  // the wait: its cell is this robot's
  if (wanted >= 0)
    for_cells(Slot{here, static_cast<std::uint8_t>(wanted), 0}, [&](route::Cell c) {
      if (claimed_[index(c)] < 0) claimed_[index(c)] = robot;
      touched_.push_back(index(c));
    });
  return false;
}

void Successor::clear() {
  for (std::size_t i : touched_) held_[i] = taken_[i] = claimed_[i] = -1;
  touched_.clear();
}

std::optional<std::vector<Slot>> Successor::next(const Config& c, const std::vector<std::pair<int, int>>& constraints) {
  slots_ = c.slots;
  const std::size_t n = slots_.size();
  choice_.assign(n, -1);
  deciding_.assign(n, 0);
  for (std::size_t r = 0; r < n; ++r)
    for_cells(slots_[r], [&](route::Cell cell) {
      held_[index(cell)] = static_cast<int>(r);
      touched_.push_back(index(cell));
    });
  bool ok = true;
  for (const auto& [robot, m] : constraints) {
    if (!free(robot, static_cast<std::uint8_t>(m))) {
      ok = false;
      break;
    }
    take(robot, static_cast<std::uint8_t>(m));
  }
  if (ok)
    for (int robot : c.order)
      if (choice_[static_cast<std::size_t>(robot)] < 0) decide(robot, false);
  clear();
  if (!ok) return std::nullopt;
  std::vector<Slot> out = slots_;
  std::uint16_t step = 0xffff;
  for (std::size_t r = 0; r < n; ++r) {
    if (out[r].left == 0) {
      const Node from = at(out[r]);
      const auto m = static_cast<std::uint8_t>(choice_[r]);
      out[r] = {from, m, static_cast<std::uint16_t>(search_.motions(from)[m].ticks)};
    }
    step = std::min(step, out[r].left);
  }
  for (Slot& s : out) s.left = static_cast<std::uint16_t>(s.left - step);
  return out;
}

std::vector<std::uint64_t> key_of(const std::vector<Slot>& slots) {
  std::vector<std::uint64_t> k(slots.size());
  std::transform(slots.begin(), slots.end(), k.begin(), [](const Slot& s) { return s.key(); });
  return k;
}

// The plan along the tree from the root to configuration `goal`: each transition starts
// the steps of the parent's deciders at the parent's tick. Trailing waits at the goal are
// dropped: parking holds the same cell.
FleetPlan plan_along(const std::vector<Config>& configs, std::int32_t goal, const SpaceTimeSearch& search,
                     const std::vector<RobotTask>& tasks) {
  FleetPlan plan;
  for (const RobotTask& t : tasks) plan.robots.push_back({t.start, {}});
  for (std::int32_t i = goal; configs[static_cast<std::size_t>(i)].parent >= 0; i = configs[static_cast<std::size_t>(i)].parent) {
    const Config& child = configs[static_cast<std::size_t>(i)];
    const Config& parent = configs[static_cast<std::size_t>(child.parent)];
    for (int r : parent.order) {
      const Slot& s = child.slots[static_cast<std::size_t>(r)];
      plan.robots[static_cast<std::size_t>(r)].steps.push_back(search.step(s.from, search.motions(s.from)[s.motion], parent.tick));
    }
  }
  for (std::size_t i = 0; i < plan.robots.size(); ++i) {
    RobotPlan& r = plan.robots[i];
    std::reverse(r.steps.begin(), r.steps.end());
    // Waits and turns at the end that the goal did not need: parking holds the same cell.
    while (!r.steps.empty() && r.steps.back().motion != Motion::GoAhead &&
           search.at_goal(search.node_of(r.steps.back().from), tasks[i].goal))
      r.steps.pop_back();
  }
  return plan;
}

}  // namespace

namespace {

// The search's state: every configuration generated, the explored set, the open stack.
class LaCam {
 public:
  LaCam(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options)
      : search_(search), tasks_(tasks), options_(options), successor_(search, tasks, options.seed) {}

  FleetResult run();

 private:
  // Adds the configuration reached from `parent` (-1: the root) with `slots`.
  void add(std::vector<Slot> slots, std::int32_t parent);
  bool is_goal(const Config& c) const;
  // Grows c's tree by one node's children and returns that node's constraints.
  std::vector<std::pair<int, int>> visit(Config& c);

  SpaceTimeSearch& search_;
  const std::vector<RobotTask>& tasks_;
  const FleetOptions& options_;
  Successor successor_;
  std::vector<Config> configs_;
  std::unordered_map<std::vector<std::uint64_t>, std::int32_t, KeyHash> explored_;
  std::vector<std::int32_t> open_;
};

void LaCam::add(std::vector<Slot> slots, std::int32_t parent) {
  Config c;
  const std::size_t n = slots.size();
  c.parent = parent;
  c.priority.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    // PIBT's priorities: a robot away from its goal gains 1 per configuration; at its goal it
    // falls back to its small distinct tie-breaker.
    const float tie = static_cast<float>(r) / static_cast<float>(n + 1);
    const float before = parent < 0 ? tie : configs_[static_cast<std::size_t>(parent)].priority[r];
    c.priority[r] = successor_.at_goal(r, slots[r]) ? tie : before + 1.0f;
    if (slots[r].left == 0) c.order.push_back(static_cast<int>(r));
  }
  std::stable_sort(c.order.begin(), c.order.end(), [&](int a, int b) {
    return c.priority[static_cast<std::size_t>(a)] > c.priority[static_cast<std::size_t>(b)];
  });
  if (parent >= 0) {
    const Config& p = configs_[static_cast<std::size_t>(parent)];
    Tick step = kForever;  // ticks from the parent: the shortest new step of its deciders
    for (int r : p.order) {
      const Slot& s = slots[static_cast<std::size_t>(r)];
      step = std::min(step, search_.motions(s.from)[s.motion].ticks - static_cast<Tick>(s.left));
    }
    c.tick = p.tick + step;
  }
  const auto id = static_cast<std::int32_t>(configs_.size());
  explored_.emplace(key_of(slots), id);
  c.slots = std::move(slots);
  configs_.push_back(std::move(c));
  open_.push_back(id);
}

bool LaCam::is_goal(const Config& c) const {
  for (std::size_t r = 0; r < c.slots.size(); ++r)
    if (!successor_.at_goal(r, c.slots[r])) return false;
  return true;
}

std::vector<std::pair<int, int>> LaCam::visit(Config& c) {
  const Constraint node = c.tree[c.next++];
  const auto self = static_cast<std::int32_t>(c.next - 1);
  if (node.depth < c.order.size()) {
    const int robot = c.order[node.depth];
    const Node from = successor_.at(c.slots[static_cast<std::size_t>(robot)]);
    const auto motions = search_.motions(from).size();
    for (std::size_t m = 0; m < motions; ++m)
      c.tree.push_back({self, robot, static_cast<std::uint8_t>(m), static_cast<std::uint16_t>(node.depth + 1)});
  }
  std::vector<std::pair<int, int>> constraints;
  for (std::int32_t i = self; c.tree[static_cast<std::size_t>(i)].robot >= 0; i = c.tree[static_cast<std::size_t>(i)].parent)
    constraints.emplace_back(c.tree[static_cast<std::size_t>(i)].robot, c.tree[static_cast<std::size_t>(i)].motion);
  std::reverse(constraints.begin(), constraints.end());
  return constraints;
}

FleetResult LaCam::run() {
  FleetResult result;
  std::vector<Slot> root;
  for (const RobotTask& t : tasks_) root.push_back({search_.node_of(t.start), kVirtual, 0});
  add(std::move(root), -1);
  while (!open_.empty()) {
    const std::int32_t top = open_.back();
    if (is_goal(configs_[static_cast<std::size_t>(top)])) {
      result.plan = plan_along(configs_, top, search_, tasks_);
      result.high_level_nodes = configs_.size();
      return result;
    }
    Config& c = configs_[static_cast<std::size_t>(top)];
    if (c.next >= c.tree.size()) {  // every constraint tried: drop it, keep it explored
      open_.pop_back();
      std::vector<Constraint>().swap(c.tree);
      continue;
    }
    if (configs_.size() >= options_.max_configs) {
      result.error = "the configuration search gave up after " + std::to_string(options_.max_configs) + " configurations";
      result.high_level_nodes = configs_.size();
      return result;
    }
    const auto constraints = visit(c);
    auto slots = successor_.next(configs_[static_cast<std::size_t>(top)], constraints);
    if (!slots) continue;
    if (auto it = explored_.find(key_of(*slots)); it != explored_.end()) {
      open_.push_back(it->second);  // LaCAM's reinsertion: search on from there
      continue;
    }
    add(std::move(*slots), top);
  }
  result.error = "no plan exists: every configuration the robots can reach was searched (" +
                 std::to_string(configs_.size()) + ")";
  result.high_level_nodes = configs_.size();
  return result;
}

}  // namespace

FleetResult plan_configurations(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, const FleetOptions& options) {
  FleetResult result;
  if (auto why = task_error(search, tasks)) {
    result.error = *why;
    return result;
  }
  for (const RobotTask& t : tasks)
    if (!search.lone_cost(t.start, t.goal)) {
      result.error = "robot " + t.name + ": goal " + to_string(t.goal) + " is unreachable from " + route::to_string(t.start);
      return result;
    }
  return LaCam(search, tasks, options).run();
}

}  // namespace rig::planning::fleet
