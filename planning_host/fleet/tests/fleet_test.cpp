// fleet: plans for several robots. The oracles are independent of the planners:
//   - first_conflict and illegal_motion replay a plan's holds and motions;
//   - a brute-force search over every pair of single-robot motion sequences (written here
//     from the model, not from SpaceTimeSearch) gives the optimal sum of arrivals on small
//     maps, which CBS must match;
//   - an event simulation executes plans with random action durations, each step waiting
//     for its execution dependencies, and checks the actual holds never overlap and every
//     robot finishes (no deadlock).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <map>
#include <queue>
#include <random>
#include <set>
#include <tuple>

#include "planning_host/fleet/fleet_command.hpp"
#include "planning_host/fleet/fleet_planner.hpp"
#include "route/map_generator.hpp"

namespace rig::planning::fleet {
namespace {

using route::Cell;
using route::Dir;
using route::State;

route::RouteMap map_of(const char* text) {
  auto parsed = route::RouteMap::parse(text, "inline");
  if (auto* e = std::get_if<route::MapError>(&parsed)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(parsed);
}

route::RouteMap etl1975() {
  auto loaded = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&loaded)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(loaded);
}

void expect_valid(const RouteModel& model, const FleetPlan& plan, const std::vector<RobotTask>& tasks) {
  ASSERT_EQ(plan.robots.size(), tasks.size());
  EXPECT_EQ(illegal_motion(model, plan), std::nullopt);
  const auto conflict = first_conflict(plan);
  EXPECT_FALSE(conflict) << "robots " << conflict->robot_a << " and " << conflict->robot_b << " both hold ("
                         << conflict->cell.x << "," << conflict->cell.y << ") at tick " << conflict->tick;
  for (std::size_t r = 0; r < tasks.size(); ++r) {
    EXPECT_EQ(plan.robots[r].start, tasks[r].start);
    const State end = plan.robots[r].final_state();
    EXPECT_EQ(end.cell(), tasks[r].goal.cell) << tasks[r].name;
    if (tasks[r].goal.dir) {
      EXPECT_EQ(end.dir, *tasks[r].goal.dir) << tasks[r].name;
    }
  }
}

Step go(State from, State to, Tick start, int cells) { return {Motion::GoAhead, from, to, start, start + cells, cells}; }

TEST(FleetPlan, FirstConflictIsTheEarliestSharedCellAndTick) {
  // A drives E along y=3 from (3,3) to (9,3) over ticks 0..6; B drives N along x=9 from
  // (9,9) to (9,3) over the same ticks: both hold (9,3) from tick 0 (whole legs are held).
  FleetPlan plan;
  plan.robots.push_back({{3, 3, Dir::E}, {go({3, 3, Dir::E}, {9, 3, Dir::E}, 0, 6)}});
  plan.robots.push_back({{9, 9, Dir::N}, {go({9, 9, Dir::N}, {9, 3, Dir::N}, 0, 6)}});
  auto c = first_conflict(plan);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->robot_a, 0);
  EXPECT_EQ(c->robot_b, 1);
  EXPECT_EQ(c->cell, (Cell{9, 3}));
  EXPECT_EQ(c->tick, 0);

  // B stays at (9,9) (parked from tick 0), A passes (9,9) on y=9 from (3,9) to (15,9) -
  // its leg ends at (9,9), so it holds (9,9) over [0, 6]: a conflict with the parked B.
  plan.robots[0] = {{3, 9, Dir::E}, {go({3, 9, Dir::E}, {9, 9, Dir::E}, 0, 6)}};
  plan.robots[1] = {{9, 9, Dir::N}, {}};
  c = first_conflict(plan);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->cell, (Cell{9, 9}));
  EXPECT_EQ(c->tick, 0);

  // Closed intervals: B leaves (9,9) northwards over [0,6], A arrives there at tick 6.
  plan.robots[1] = {{9, 9, Dir::N}, {go({9, 9, Dir::N}, {9, 3, Dir::N}, 0, 6)}};
  c = first_conflict(plan);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->cell, (Cell{9, 9}));
  EXPECT_EQ(c->tick, 0) << "A's leg holds its end cell from its start";
  // A waits one tick first: B's hold of (9,9) ends at 6, A's starts at 1: still shared.
  // A waits seven ticks: A holds (9,9) from tick 7, after B's hold ended at 6: no conflict.
  plan.robots[0].steps = {};
  for (Tick t = 0; t < 7; ++t) plan.robots[0].steps.push_back({Motion::Wait, {3, 9, Dir::E}, {3, 9, Dir::E}, t, t + 1, 0});
  plan.robots[0].steps.push_back(go({3, 9, Dir::E}, {9, 9, Dir::E}, 7, 6));
  EXPECT_FALSE(first_conflict(plan));
  plan.robots[0].steps.erase(plan.robots[0].steps.begin());
  for (Step& s : plan.robots[0].steps) s.start -= 1, s.end -= 1;
  c = first_conflict(plan);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->tick, 6);
}

TEST(FleetPlan, IllegalMotionsAreNamed) {
  const RouteModel model(etl1975());
  FleetPlan plan;
  plan.robots.push_back({{3, 3, Dir::E}, {go({3, 3, Dir::E}, {9, 3, Dir::E}, 0, 5)}});
  auto why = illegal_motion(model, plan);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("robot 0 step 0 (go-ahead from S(3,3,E)) is not an open leg"), std::string::npos) << *why;
  plan.robots[0].steps = {go({3, 3, Dir::E}, {9, 3, Dir::E}, 1, 6)};
  ASSERT_TRUE(why = illegal_motion(model, plan));
  EXPECT_NE(why->find("starts at tick 1, not 0"), std::string::npos) << *why;
  plan.robots[0].steps = {{Motion::TurnLeft, {3, 3, Dir::S}, {3, 3, Dir::E}, 0, 1, 0}};
  ASSERT_TRUE(why = illegal_motion(model, plan));
  EXPECT_NE(why->find("not where the robot is"), std::string::npos) << *why;
  plan.robots[0] = {{3, 3, Dir::S}, {{Motion::TurnRight, {3, 3, Dir::S}, {3, 3, Dir::W}, 0, 1, 0}}};
  EXPECT_EQ(illegal_motion(model, plan), std::nullopt);
  plan.robots[0] = {{3, 3, Dir::E}, {{Motion::TurnLeft, {3, 3, Dir::E}, {3, 3, Dir::N}, 0, 1, 0}}};
  ASSERT_TRUE(why = illegal_motion(model, plan));
  EXPECT_NE(why->find("turns towards no passable route"), std::string::npos) << *why << ": no line N of (3,3)";
}

TEST(FleetPlanner, TaskErrorsNameTheRobot) {
  const RouteModel model(etl1975());
  SpaceTimeSearch search(model);
  auto error_of = [&](std::vector<RobotTask> tasks) { return plan_cbs(search, tasks).error; };
  EXPECT_EQ(error_of({{"r1", {3, 3, Dir::S}, {{15, 9}, {}}}, {"r2", {3, 3, Dir::E}, {{9, 9}, {}}}}),
            "robots r1 and r2 start on the same cell");
  EXPECT_EQ(error_of({{"r1", {3, 3, Dir::S}, {{15, 9}, {}}}, {"r2", {9, 9, Dir::E}, {{15, 9}, Dir::E}}}),
            "robots r1 and r2 have the same goal cell (each parks on its own)");
  EXPECT_EQ(error_of({{"r1", {5, 3, Dir::E}, {{15, 9}, {}}}}),
            "robot r1: start S(5,3,E) is not a passable decision point (robots stop only there)");
  EXPECT_EQ(error_of({{"r1", {3, 3, Dir::E}, {{0, 0}, {}}}}),
            "robot r1: goal (0,0) is not a passable decision point (robots stop only there)");
  RouteModel blocked(etl1975());
  blocked.set_blocked({15, 8}, true);
  blocked.set_blocked({14, 9}, true);
  blocked.set_blocked({16, 9}, true);
  blocked.set_blocked({15, 10}, true);
  SpaceTimeSearch cut_off(blocked);
  const std::vector<RobotTask> tasks{{"r1", {3, 3, Dir::E}, {{15, 9}, {}}}};
  EXPECT_EQ(plan_prioritised(cut_off, tasks).error, "robot r1: goal (15,9) is unreachable from S(3,3,E)");
}

// Three robots whose routes cross on the paper's map (issue 13's first e2e scenario).
TEST(FleetPlanner, CrossingRobotsOnTheEtlMapGetConflictFreePlans) {
  const RouteModel model(etl1975());
  SpaceTimeSearch search(model);
  const std::vector<RobotTask> tasks{{"a", {3, 3, Dir::E}, {{15, 15}, {}}},
                                     {"b", {15, 3, Dir::W}, {{3, 15}, {}}},
                                     {"c", {9, 15, Dir::N}, {{9, 3}, {}}}};
  const FleetResult alone = plan_each_alone(search, tasks);
  ASSERT_TRUE(alone.plan) << alone.error;
  EXPECT_TRUE(first_conflict(*alone.plan)) << "the lone plans must cross, or the test shows nothing";
  const FleetResult prio = plan_prioritised(search, tasks);
  const FleetResult cbs = plan_cbs(search, tasks);
  ASSERT_TRUE(prio.plan) << prio.error;
  ASSERT_TRUE(cbs.plan) << cbs.error;
  expect_valid(model, *prio.plan, tasks);
  expect_valid(model, *cbs.plan, tasks);
  for (std::size_t r = 0; r < tasks.size(); ++r) {
    EXPECT_GE(cbs.plan->robots[r].arrival(), alone.plan->robots[r].arrival());
    EXPECT_GE(prio.plan->robots[r].arrival(), alone.plan->robots[r].arrival());
  }
  EXPECT_LE(cbs.plan->sum_of_costs(), prio.plan->sum_of_costs());
  EXPECT_GT(cbs.plan->sum_of_costs(), alone.plan->sum_of_costs());
}

// Two robots swap the ends of a corridor; only a siding in the middle lets them pass.
TEST(FleetPlanner, RobotsSwapEndsOfACorridorThroughTheSiding) {
  const RouteModel model(map_of("#######\n...#...\n...#...\n"));
  SpaceTimeSearch search(model);
  const std::vector<RobotTask> tasks{{"west", {0, 0, Dir::E}, {{6, 0}, {}}}, {"east", {6, 0, Dir::W}, {{0, 0}, {}}}};
  const FleetResult solved = plan_cbs(search, tasks);
  ASSERT_TRUE(solved.plan) << solved.error;
  expect_valid(model, *solved.plan, tasks);
  bool used_siding = false;
  for (const RobotPlan& p : solved.plan->robots)
    for (const Step& s : p.steps) used_siding = used_siding || s.to.cell() == Cell{3, 2};
  EXPECT_TRUE(used_siding);
  // Prioritised planning is not complete: whichever robot goes first drives straight
  // through, and the second finds the corridor held. It says so.
  const FleetResult prio = plan_prioritised(search, tasks);
  EXPECT_FALSE(prio.plan);
  EXPECT_NE(prio.error.find("found no way past the robots planned before it"), std::string::npos) << prio.error;
  // Without the siding there is no plan, and both planners say so.
  const RouteModel corridor(map_of("#######\n"));
  SpaceTimeSearch none(corridor);
  FleetOptions short_horizon;
  short_horizon.horizon = 40;
  EXPECT_FALSE(plan_prioritised(none, tasks, short_horizon).plan);
  const FleetResult cbs = plan_cbs(none, tasks, short_horizon);
  EXPECT_FALSE(cbs.plan);
  EXPECT_FALSE(cbs.error.empty());
}

// --- brute force: every motion sequence of each robot, every pair -------------------------

struct Sequence {
  std::vector<Step> steps;
  Tick arrival = 0;
};

constexpr std::size_t kMostSequences = 20000;  // per robot; beyond, the instance is too big to compare

// Every motion sequence from `start` that ends at the goal by `horizon`, built from the
// model's lines directly (go-ahead = RouteModel::leg, turns towards a passable route).
void enumerate(const RouteModel& m, State at, Tick t, const Goal& goal, Tick horizon, std::vector<Step>& prefix,
               std::vector<Sequence>& out) {
  if (out.size() > kMostSequences) return;
  if (at.cell() == goal.cell && (!goal.dir || at.dir == *goal.dir)) out.push_back({prefix, t});
  auto next = [&](Step s) {
    if (s.end > horizon) return;
    prefix.push_back(s);
    enumerate(m, s.to, s.end, goal, horizon, prefix, out);
    prefix.pop_back();
  };
  if (const auto leg = m.leg(at)) next({Motion::GoAhead, at, {leg->end.x, leg->end.y, at.dir}, t, t + leg->cells, leg->cells});
  const std::pair<Motion, Dir> turns[] = {
      {Motion::TurnLeft, route::turn_left(at.dir)}, {Motion::TurnRight, route::turn_right(at.dir)}, {Motion::TurnAround, route::turn_around(at.dir)}};
  for (const auto& [motion, d] : turns)
    if (m.passable_towards(at.cell(), d))
      next({motion, at, {at.x, at.y, d}, t, t + (motion == Motion::TurnAround ? 2 : 1), 0});
  next({Motion::Wait, at, at, t, t + 1, 0});
}

// A sequence as the set of (cell, tick) it holds up to the horizon, parking included: two
// sequences that end by the horizon on different goal cells conflict exactly when these
// sets meet (beyond the horizon both are parked apart).
struct HoldSet {
  Tick arrival = 0;
  std::vector<std::uint64_t> bits;
  bool operator<(const HoldSet& o) const { return std::tie(arrival, bits) < std::tie(o.arrival, o.bits); }
};

HoldSet hold_set(const RouteModel& m, const Sequence& seq, State start, Tick horizon) {
  const std::size_t ticks = static_cast<std::size_t>(horizon) + 1;
  HoldSet h{seq.arrival, std::vector<std::uint64_t>((static_cast<std::size_t>(m.width() * m.height()) * ticks + 63) / 64)};
  auto set = [&](Cell c, Tick t) {
    const std::size_t bit = (static_cast<std::size_t>(c.y * m.width() + c.x)) * ticks + static_cast<std::size_t>(t);
    h.bits[bit / 64] |= std::uint64_t{1} << (bit % 64);
  };
  for (const Step& st : seq.steps)
    for (Tick t = st.start; t <= st.end; ++t) for_each_held_cell(st, [&](Cell c) { set(c, t); });
  const Cell parked = seq.steps.empty() ? start.cell() : seq.steps.back().to.cell();
  for (Tick t = seq.arrival; t <= horizon; ++t) set(parked, t);
  return h;
}

// The least sum of arrivals over pairs of sequences that do not conflict, or nullopt (also
// when a robot has more than kMostSequences sequences).
// Sequences with the same holds and arrival are one (a wait then a turn = a turn then a wait).
std::optional<Tick> brute_force_optimum(const RouteModel& m, const std::vector<RobotTask>& tasks, Tick horizon) {
  std::vector<HoldSet> sets[2];
  for (int r = 0; r < 2; ++r) {
    std::vector<Sequence> seqs;
    std::vector<Step> prefix;
    const RobotTask& t = tasks[static_cast<std::size_t>(r)];
    enumerate(m, t.start, 0, t.goal, horizon, prefix, seqs);
    if (seqs.size() > kMostSequences) return std::nullopt;
    std::set<HoldSet> distinct;
    for (const Sequence& q : seqs) distinct.insert(hold_set(m, q, t.start, horizon));
    sets[r].assign(distinct.begin(), distinct.end());  // by arrival
  }
  std::optional<Tick> best;
  for (const HoldSet& a : sets[0])
    for (const HoldSet& b : sets[1]) {
      if (best && a.arrival + b.arrival >= *best) break;
      bool meet = false;
      for (std::size_t i = 0; i < a.bits.size() && !meet; ++i) meet = (a.bits[i] & b.bits[i]) != 0;
      if (!meet) best = a.arrival + b.arrival;
    }
  return best;
}

TEST(FleetPlanner, CbsMatchesTheBruteForceOptimumOnSmallMaps) {
  int compared = 0, with_conflict = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const RouteModel model(route::generate_grid_map({2, 2, 0.25, seed}));
    SpaceTimeSearch search(model);
    const auto tasks = draw_tasks(model, 2, seed * 7919);
    if (tasks.size() < 2 || task_error(search, tasks)) continue;
    const FleetResult alone = plan_each_alone(search, tasks);
    if (!alone.plan) continue;  // a goal unreachable on this seed's map
    const FleetResult cbs = plan_cbs(search, tasks);
    // The brute force sees every sequence arriving by `horizon`; an optimum it finds is
    // proven when no better pair could have one robot arrive later than that.
    const Tick lone_max = std::max(alone.plan->robots[0].arrival(), alone.plan->robots[1].arrival());
    const Tick lone_min = std::min(alone.plan->robots[0].arrival(), alone.plan->robots[1].arrival());
    // The brute force is exponential in the horizon: an instance whose optimum it cannot
    // prove within 6 ticks of slack, or with at most kMostSequences per robot, is not compared (at least 18 of the 30 must be).
    std::optional<Tick> optimum;
    for (Tick slack : {4, 6}) {
      const Tick horizon = lone_max + slack;
      optimum = brute_force_optimum(model, tasks, horizon);
      if (optimum && *optimum - lone_min > horizon) optimum.reset();  // a better pair could arrive later
      if (optimum) break;
    }
    if (!optimum) continue;
    ASSERT_TRUE(cbs.plan) << "seed " << seed << ": " << cbs.error;
    expect_valid(model, *cbs.plan, tasks);
    EXPECT_EQ(cbs.plan->sum_of_costs(), *optimum) << "seed " << seed;
    const FleetResult prio = plan_prioritised(search, tasks);
    if (prio.plan) {
      EXPECT_GE(prio.plan->sum_of_costs(), *optimum) << "seed " << seed;
    }
    ++compared;
    with_conflict += first_conflict(*alone.plan) ? 1 : 0;
  }
  std::printf("compared with the brute force: %d instances, %d with interacting robots\n", compared, with_conflict);
  EXPECT_GE(compared, 18);
  EXPECT_GE(with_conflict, 5) << "too few instances where the robots interact";
}

// --- execution with dependencies under drifting time --------------------------------------

struct Interval {
  int robot;
  double from, to;  // actual time
};

// Executes the plan with every step lasting its planned ticks times a random factor in
// [1, 4), each step starting once the robot's previous step and its dependencies have
// ended. Returns false on a deadlock; fills the actual holds per cell.
bool execute(const FleetPlan& plan, const Dependencies& deps, std::mt19937& rng,
             std::map<std::pair<int, int>, std::vector<Interval>>& holds) {
  const std::size_t n = plan.robots.size();
  std::vector<std::vector<double>> ended(n);  // actual end time per finished step
  std::vector<double> free_at(n, 0.0);        // when the robot finished its last step
  std::vector<std::size_t> next(n, 0);
  std::uniform_real_distribution<double> factor(1.0, 4.0);
  auto hold = [&](Cell c, int r, double a, double b) { holds[{c.y, c.x}].push_back({r, a, b}); };
  for (;;) {
    // The runnable step that can start earliest starts next (a discrete-event order).
    int best = -1;
    double best_start = 0;
    for (std::size_t r = 0; r < n; ++r) {
      if (next[r] == plan.robots[r].steps.size()) continue;
      double start = free_at[r];
      bool ready = true;
      for (const StepRef& d : deps[r][next[r]]) {
        if (ended[static_cast<std::size_t>(d.robot)].size() <= static_cast<std::size_t>(d.step)) ready = false;
        else start = std::max(start, ended[static_cast<std::size_t>(d.robot)][static_cast<std::size_t>(d.step)]);
      }
      // A step's dependencies that have not ended yet end after every started step: wait.
      if (ready && (best < 0 || start < best_start)) best = static_cast<int>(r), best_start = start;
    }
    if (best < 0) break;
    const auto r = static_cast<std::size_t>(best);
    const Step& s = plan.robots[r].steps[next[r]];
    if (best_start > free_at[r]) hold(s.from.cell(), best, free_at[r], best_start);  // standing, waiting
    const double end = best_start + (s.end - s.start) * factor(rng);
    for_each_held_cell(s, [&](Cell c) { hold(c, best, best_start, end); });
    ended[r].push_back(end);
    free_at[r] = end;
    ++next[r];
  }
  bool all_done = true;
  for (std::size_t r = 0; r < n; ++r) {
    all_done = all_done && next[r] == plan.robots[r].steps.size();
    if (plan.robots[r].steps.empty()) hold(plan.robots[r].start.cell(), static_cast<int>(r), 0, 1e300);
    else hold(plan.robots[r].final_state().cell(), static_cast<int>(r), free_at[r], 1e300);
  }
  return all_done;
}

TEST(FleetExecution, DependenciesKeepRobotsApartWhateverTheDurations) {
  const RouteModel model(route::generate_grid_map({5, 3, 0.15, 11}));
  SpaceTimeSearch search(model);
  int plans = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const auto tasks = draw_tasks(model, 6, seed);
    FleetOptions options;
    options.max_cbs_nodes = 2000;
    const FleetResult result = plan_fleet(search, tasks, options);
    if (!result.plan) {
      std::printf("seed %d: %s\n", static_cast<int>(seed), result.error.c_str());
      continue;
    }
    ++plans;
    const Dependencies deps = execution_dependencies(*result.plan);
    // Without the dependencies, some drift makes two robots meet (else the test shows nothing).
    Dependencies none(deps.size());
    for (std::size_t r = 0; r < deps.size(); ++r) none[r].resize(deps[r].size());
    bool unsafe_without = false;
    for (unsigned run = 0; run < 10; ++run) {
      std::mt19937 gen(static_cast<unsigned>(seed * 1000 + run));
      std::map<std::pair<int, int>, std::vector<Interval>> holds, holds_free;
      ASSERT_TRUE(execute(*result.plan, deps, gen, holds)) << "deadlock, seed " << seed << " run " << run;
      std::mt19937 gen2(static_cast<unsigned>(seed * 1000 + run));
      execute(*result.plan, none, gen2, holds_free);
      auto overlap = [](const std::vector<Interval>& v) {
        for (std::size_t i = 0; i < v.size(); ++i)
          for (std::size_t j = i + 1; j < v.size(); ++j)
            if (v[i].robot != v[j].robot && v[i].from < v[j].to && v[j].from < v[i].to) return true;
        return false;
      };
      for (const auto& [cell, v] : holds)
        ASSERT_FALSE(overlap(v)) << "two robots on (" << cell.second << "," << cell.first << "), seed " << seed;
      for (const auto& [cell, v] : holds_free) unsafe_without = unsafe_without || overlap(v);
    }
    EXPECT_TRUE(unsafe_without) << "seed " << seed;
  }
  EXPECT_GE(plans, 10);
}


// --- planning_host fleet ------------------------------------------------------------------

struct CommandRun {
  int status = 0;
  std::string out, err;
};

CommandRun fleet_command(std::vector<std::string> args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  CommandRun r;
  r.status = run_fleet_command(args);
  r.out = testing::internal::GetCapturedStdout();
  r.err = testing::internal::GetCapturedStderr();
  return r;
}

TEST(FleetCommand, PrintsEachRobotsStepsAndWhatTheyWaitFor) {
  const std::string map = std::string(RIG_MAPS_DIR) + "/etl1975.map";
  const CommandRun ok = fleet_command({"--map", map, "--robot", "a:3,3,E:15,15", "--robot", "b:15,3,W:3,15", "--robot", "c:9,15,N:9,3"});
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find("fleet: 3 robots on " + map + ", planner auto: sum of arrivals"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("robot a  S(3,3,E) -> (15,15)"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("robot c  S(9,15,N) -> (9,3)"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("  after "), std::string::npos) << "some step waits for another robot:\n" << ok.out;
  EXPECT_EQ(ok.out.find("conflict:"), std::string::npos) << ok.out;
  const CommandRun alone = fleet_command({"--map", map, "--planner", "alone", "--robot", "a:3,3,E:15,15", "--robot",
                                   "b:15,3,W:3,15", "--robot", "c:9,15,N:9,3"});
  ASSERT_EQ(alone.status, 0) << alone.err;
  EXPECT_NE(alone.out.find("conflict: robots"), std::string::npos) << alone.out;
  const CommandRun drawn = fleet_command({"--map", map, "--robots", "4", "--seed", "4"});
  ASSERT_EQ(drawn.status, 0) << drawn.err;
  EXPECT_NE(drawn.out.find("robot r4 "), std::string::npos) << drawn.out;
}

TEST(FleetCommand, BadInputIsNamed) {
  const std::string map = std::string(RIG_MAPS_DIR) + "/etl1975.map";
  CommandRun r = fleet_command({"--map", map, "--robot", "a:3,3:15,15"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--robot 'a:3,3:15,15': expected NAME:X,Y,D:X,Y"), std::string::npos) << r.err;
  r = fleet_command({"--map", map, "--robot", "a:3,3,E:15,15", "--robot", "b:3,3,S:9,9"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("robots a and b start on the same cell"), std::string::npos) << r.err;
  r = fleet_command({"--map", map});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("give either --robot (one or more) or --robots N"), std::string::npos) << r.err;
  r = fleet_command({"--map", map + ".missing", "--robots", "2"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(".missing"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace rig::planning::fleet
