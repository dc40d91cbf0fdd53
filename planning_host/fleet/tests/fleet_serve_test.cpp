// FleetServer over the in-process bus: one planning host (FleetServer on a FleetLink, one
// port) and 2-3 control hosts (LinkActionSource, each its own node and port), each driving
// a robot in a SimExecutor world of its own with an executive that takes simulated time
// per cell. The oracle is the robots' execution, not the planner: every action's start and
// end times and the cells it covers, and where each robot stood between actions, recorded
// by the executives; no two robots may ever occupy one cell at once.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <deque>
#include <functional>
#include <set>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "control_host/link_action_source.hpp"
#include "link/fleet_link.hpp"
#include "link/inproc_bus.hpp"
#include "tests/action_source_support.hpp"
#include <nlohmann/json.hpp>

#include "planning_host/fleet/fleet_console.hpp"
#include "planning_host/fleet/fleet_report.hpp"
#include "planning_host/fleet/fleet_serve.hpp"
#include "planning_host/sim_executor.hpp"
#include "util/fleet_colours.hpp"

namespace rig::planning::fleet {
namespace {

using route::Dir;

route::RouteMap etl1975() {
  auto loaded = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  return std::get<route::RouteMap>(std::move(loaded));
}

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

// A cell occupied by a robot over [from_us, to_us].
struct Occupancy {
  int robot = 0;
  route::Cell cell;
  std::uint64_t from_us = 0, to_us = 0;
};

// A control host's executive reduced to its contract with the ActionSource, with time: one
// action at a time, `us_per_cell` of simulated time per cell driven (a turn counts as one
// cell), the rest of the queue discarded after a failure. It records where its robot is.
class TimedExecutive {
 public:
  TimedExecutive(int robot, control::ActionSource& source, SimExecutor& world, std::uint64_t us_per_cell,
                 std::vector<Occupancy>& log)
      : robot_(robot), source_(source), world_(world), us_per_cell_(us_per_cell), log_(log) {}

  void step(std::uint64_t now_us) {
    test_support::serve_action_source(source_, queue_);
    if (running_ && now_us >= running_end_us_) finish(now_us);
    if (!running_ && !queue_.empty()) start(now_us);
  }
  // Where the robot stands from its last action's end on, for ever (the end of a run); a
  // robot frozen mid-action stays on every cell of that action for ever.
  void park() {
    if (frozen_ && running_) hold_running_cells(frozen_at_us_, kNever);
    else log_.push_back({robot_, world_.robot().cell(), since_us_, kNever});
  }
  // The control host is gone from now on (killed, cable pulled): its body stops where it
  // is, which for a running action may be any of its cells.
  void freeze(std::uint64_t now_us) {
    frozen_ = true;
    frozen_at_us_ = now_us;
  }
  // Back: a running action resumes where it stopped, so it ends that much later.
  void thaw(std::uint64_t now_us) {
    if (running_) {
      hold_running_cells(frozen_at_us_, now_us);
      running_end_us_ += now_us - frozen_at_us_;
    }
    frozen_ = false;
  }
  std::size_t actions = 0;

 private:
  void start(std::uint64_t now_us) {
    const control::ActionItem a = queue_.front();
    queue_.pop_front();
    source_.on_action_started(a.id);
    const route::State before = world_.robot();
    log_.push_back({robot_, before.cell(), since_us_, now_us});  // stood here until now
    const int travelled0 = world_.cells_travelled();
    report_ = world_.execute({a.id, a.from, a.action, a.to});
    const int cells = world_.cells_travelled() - travelled0;
    running_id_ = a.id;
    running_ = true;
    running_end_us_ = now_us + static_cast<std::uint64_t>(std::max(cells, 1)) * us_per_cell_;
    // The action covers its start cell and every cell it drove through, start to end.
    route::Cell c = before.cell();
    running_cells_.assign(1, c);
    for (int k = 0; k < cells; ++k) {
      c = route::step(c, a.action == route::Action::TurnAround ? route::turn_around(before.dir) : before.dir);
      running_cells_.push_back(c);
    }
    hold_running_cells(now_us, running_end_us_);
    ++actions;
  }
  void hold_running_cells(std::uint64_t from_us, std::uint64_t to_us) {
    for (const route::Cell& c : running_cells_) log_.push_back({robot_, c, from_us, to_us});
  }
  void finish(std::uint64_t now_us) {
    running_ = false;
    since_us_ = now_us;
    source_.on_action_finished(running_id_, report_);
    if (!report_.ok) {
      for (const auto& d : queue_) source_.on_action_discarded(d.id);
      queue_.clear();
    }
  }

  int robot_;
  control::ActionSource& source_;
  SimExecutor& world_;
  std::uint64_t us_per_cell_;
  std::vector<Occupancy>& log_;
  std::deque<control::ActionItem> queue_;
  std::vector<route::Cell> running_cells_;  // the running action's start cell and the cells it drives through
  bool running_ = false;
  bool frozen_ = false;
  std::uint64_t frozen_at_us_ = 0;
  std::uint16_t running_id_ = 0;
  std::uint64_t running_end_us_ = 0, since_us_ = 0;
  route::ExecReport report_{};
};

struct RobotCase {
  FleetRobotSpec spec;
  std::uint64_t us_per_cell = 200'000;
};

// One control host: its world, source, endpoint and executive on a bus port of its own.
struct ControlHost {
  ControlHost(int robot, const RobotCase& rc, const route::RouteMap& map, const std::vector<route::Cell>& obstacles,
              link::FrameTransport& p, std::vector<Occupancy>& log)
      : port(p), world(map, obstacles, rc.spec.start), source(map, nullptr),
        endpoint(p, source, link::LinkConfig{.role = link::Role::ControlHost, .control_host_node = rc.spec.node,
                                             .local_epoch = static_cast<std::uint16_t>(300 + robot)}),
        exec(robot, source, world, rc.us_per_cell, log) {
    source.attach(endpoint);
  }
  link::FrameTransport& port;
  SimExecutor world;
  control::LinkActionSource source;
  link::LinkEndpoint endpoint;
  TimedExecutive exec;
};

// Robot `robot`'s control host is gone over [from_us, until_us): it neither hears nor sends
// a frame, and its executive stands still (kNever: gone for good).
struct Away {
  std::size_t robot = 0;
  std::uint64_t from_us = 0;
  std::uint64_t until_us = kNever;
  bool covers(std::uint64_t now_us) const { return now_us >= from_us && now_us < until_us; }
};

struct Outcome {
  bool finished = false;
  std::vector<bool> left;   // by the server, at the end
  std::vector<route::State> final_states;  // the worlds' truth
  std::vector<Occupancy> occupancy;
  FleetServeStats stats;
  std::vector<std::size_t> actions;
  std::size_t shared_findings = 0;
  std::string error;
};

// What a test sees at every 1 ms step, before the planner's pump (its safe point: where
// fleet-serve takes the operator's commands), and once at the end: the fleet, its link,
// the simulated time and each control host's actions started so far.
struct Probe {
  FleetServer& fleet;
  link::FleetLink& link;
  std::uint64_t now_us;
  std::vector<std::size_t> actions;
  bool end = false;  // the fleet has finished
};
using ProbeFn = std::function<void(Probe&)>;

Outcome run_fleet(const std::vector<RobotCase>& cases, const std::vector<route::Cell>& obstacles, std::uint64_t seed,
                  double loss, const ProbeFn& probe = {}, const std::vector<Away>& away = {},
                  std::uint64_t leave_after_us = 2'000'000) {
  const route::RouteMap map = etl1975();
  link::InprocBus bus(seed, link::BusFaults{.drop = loss});
  link::FrameTransport& planner_port = bus.add_port();
  std::vector<FleetRobotSpec> specs;
  for (const auto& c : cases) specs.push_back(c.spec);
  Outcome out;
  FleetServer server(map, HistoryMap{}, specs, PlannerConfig{}, std::getenv("FLEET_LOG") ? stderr : nullptr, [] { return std::string("t"); });
  server.set_leave_after(leave_after_us);
  if (auto err = server.begin()) {
    out.error = *err;
    return out;
  }
  auto link = std::make_unique<link::FleetLink>(planner_port);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(link->add_node(cases[i].spec.node, server.server(i), link::LinkConfig{.local_epoch = 100}), "");
    server.attach(i, *link->endpoint(cases[i].spec.node));
  }
  std::vector<std::unique_ptr<ControlHost>> hosts;
  for (std::size_t i = 0; i < cases.size(); ++i)
    hosts.push_back(std::make_unique<ControlHost>(static_cast<int>(i), cases[i], map, obstacles, bus.add_port(),
                                                  out.occupancy));
  auto gone = [&](std::size_t i, std::uint64_t now) {
    return std::any_of(away.begin(), away.end(), [&](const Away& a) { return a.robot == i && a.covers(now); });
  };
  std::vector<bool> was_gone(cases.size(), false);
  for (std::uint64_t now = 1000; now < 900'000'000; now += 1000) {  // 1 ms steps, 900 s cap
    bus.advance_to(now);
    link::CanFrame f;
    while (planner_port.receive(f)) link->on_frame(f, now);
    for (std::size_t i = 0; i < hosts.size(); ++i) {
      const bool is_gone = gone(i, now);
      if (is_gone != was_gone[i]) is_gone ? hosts[i]->exec.freeze(now) : hosts[i]->exec.thaw(now);
      was_gone[i] = is_gone;
      while (hosts[i]->port.receive(f))
        if (!is_gone) hosts[i]->endpoint.on_frame(f, now);
    }
    const auto look = [&](bool end) {
      if (!probe) return;
      Probe p{server, *link, now, {}, end};
      for (auto& h : hosts) p.actions.push_back(h->exec.actions);
      probe(p);
    };
    look(false);
    server.pump(now);
    link->poll(now);
    for (std::size_t i = 0; i < hosts.size(); ++i) {
      if (was_gone[i]) continue;
      auto& h = hosts[i];
      h->source.pump(now);
      h->endpoint.poll(now);
      if (now % 20'000 == 0) h->exec.step(now);  // 50 Hz executives
    }
    if (server.finished()) {
      look(true);  // once more: the end
      out.finished = !server.unreachable();
      out.error = server.unreachable_reason();
      break;
    }
  }
  for (auto& h : hosts) {
    h->exec.park();
    out.final_states.push_back(h->world.robot());
    out.actions.push_back(h->exec.actions);
  }
  for (std::size_t i = 0; i < cases.size(); ++i) out.left.push_back(server.left(i));
  out.stats = server.stats();
  out.shared_findings = server.history().entries().size();
  return out;
}

// The independent oracle: two robots' occupancies of one cell never overlap in time.
std::string first_overlap(const std::vector<Occupancy>& log) {
  std::map<std::pair<int, int>, std::vector<const Occupancy*>> by_cell;
  for (const Occupancy& o : log) by_cell[{o.cell.x, o.cell.y}].push_back(&o);
  for (const auto& [cell, list] : by_cell)
    for (std::size_t a = 0; a < list.size(); ++a)
      for (std::size_t b = a + 1; b < list.size(); ++b)
        if (list[a]->robot != list[b]->robot && list[a]->from_us <= list[b]->to_us && list[b]->from_us <= list[a]->to_us)
          return "robots " + std::to_string(list[a]->robot) + " and " + std::to_string(list[b]->robot) + " both on (" +
                 std::to_string(cell.first) + "," + std::to_string(cell.second) + ") at " +
                 std::to_string(std::max(list[a]->from_us, list[b]->from_us)) + " us";
  return "";
}

// Three robots whose lone routes cross on the paper's map (fleet_test's crossing case).
std::vector<RobotCase> crossing() {
  return {{{"a", 1, {3, 3, Dir::E}, {{15, 15}, {}}}},
          {{"b", 2, {15, 3, Dir::W}, {{3, 15}, {}}}},
          {{"c", 3, {9, 15, Dir::N}, {{9, 3}, {}}}}};
}

void expect_every_robot_at_its_goal(const Outcome& out, const std::vector<RobotCase>& cases) {
  ASSERT_TRUE(out.finished) << out.error;
  ASSERT_EQ(out.final_states.size(), cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i)
    EXPECT_EQ(out.final_states[i].cell(), cases[i].spec.goal.cell) << "robot " << cases[i].spec.name;
}

TEST(FleetServe, ThreeCrossingRobotsReachTheirGoalsAndNeverShareACell) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto cases = crossing();
    const Outcome out = run_fleet(cases, {}, seed, 0.10);
    expect_every_robot_at_its_goal(out, cases);
    EXPECT_EQ(first_overlap(out.occupancy), "");
    EXPECT_EQ(out.stats.plans, 1u);
  }
}

// Robot c is five times slower than planned: the others' steps that need its cells wait
// for its reports, and still nobody shares a cell. The oracle can fail: its own check
// below; and with the dependencies switched off by hand (dependencies_ended() always true)
// this run and the crossing runs put two robots on (9,3).
TEST(FleetServe, ALateRobotMakesTheOthersWaitRatherThanCollide) {
  auto cases = crossing();
  cases[2].us_per_cell = 1'000'000;
  const Outcome out = run_fleet(cases, {}, 4, 0.0);
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_GT(out.stats.waits_for_others, 0u);
  EXPECT_NE(first_overlap({{0, {5, 5}, 0, 100}, {1, {5, 5}, 100, 200}}), "");
  EXPECT_EQ(first_overlap({{0, {5, 5}, 0, 100}, {1, {5, 5}, 101, 200}, {0, {5, 5}, 150, 160}}), "robots 1 and 0 both on (5,5) at 150 us");
}

// An obstacle the planner does not know on robot a's fleet route: a's go-ahead fails, the
// finding enters the shared history map, a goes back to where its step set out, the fleet
// re-plans around the cell, and every robot reaches its goal, apart at all times.
TEST(FleetServe, ABlockageOneRobotFindsIsSharedAndTheFleetReplansAroundIt) {
  const auto cases = crossing();
  const Outcome out = run_fleet(cases, {{7, 3}}, 5, 0.05);
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.shared_findings, 1u);
  EXPECT_GE(out.stats.plans, 2u);
}

// Robot b drives north from (9,15) through (9,9) to (9,3); robot a south from (3,3) to (3,9)
// and then east along y = 9 through (9,9) to (15,9). Robot b is planned first, so its leg
// (9,15) -> (9,9) starts at once and a's way east waits for it.
std::vector<RobotCase> through_the_centre() {
  return {{{"b", 1, {9, 15, Dir::N}, {{9, 3}, {}}}},
          {{"a", 2, {3, 3, Dir::S}, {{15, 9}, {}}}}};
}

// Robot b's control host goes for good 0.6 s in, in the middle of b's leg (9,15) -> (9,9).
// After 2 s of link down the fleet takes b to have left, its body an obstacle on every cell
// of that leg, (9,9) included, and plans a around it (back north, along y = 3, down x = 15);
// a reaches its goal, and never comes onto a cell b's body may be on (b's executive holds
// them for ever from the moment it froze).
TEST(FleetServe, ARobotThatLeavesIsPlannedAroundAndTheOthersReachTheirGoals) {
  const auto cases = through_the_centre();
  const Outcome out = run_fleet(cases, {}, 6, 0.05, {}, {{0, 600'000}});
  ASSERT_TRUE(out.finished) << out.error;
  EXPECT_EQ(out.left, (std::vector<bool>{true, false}));
  EXPECT_EQ(out.final_states[1].cell(), cases[1].spec.goal.cell);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.leaves, 1u);
  EXPECT_EQ(out.stats.rejoins, 0u);
  EXPECT_GE(out.stats.plans, 2u);
}

// The same robot away for 4 s, then back with its link (a cable pulled and plugged in
// again): it ends the step it was on, the fleet is planned again with it, and both reach
// their goals, apart at all times.
TEST(FleetServe, ARobotThatComesBackIsPlannedAgainAndReachesItsGoal) {
  const auto cases = through_the_centre();
  const Outcome out = run_fleet(cases, {}, 7, 0.05, {}, {{0, 600'000, 4'600'000}});
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(out.left, (std::vector<bool>{false, false}));
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.leaves, 1u);
  EXPECT_EQ(out.stats.rejoins, 1u);
  EXPECT_GE(out.stats.plans, 3u);  // the first, around c, with c again
}

// Robot b's control host starts 3 s late: b is planned around where it stands until it
// joins, then with a; both reach their goals.
TEST(FleetServe, ARobotJoiningLateIsPlannedAroundUntilItJoins) {
  const auto cases = through_the_centre();
  const Outcome out = run_fleet(cases, {}, 8, 0.0, {}, {{0, 0, 3'000'000}});
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.leaves, 1u);
  EXPECT_EQ(out.stats.rejoins, 1u);
}

// A kill and restart shorter than leave_after is no leave (fleet3_loss's case).
TEST(FleetServe, ALinkDownShorterThanLeaveAfterIsNoLeave) {
  const auto cases = crossing();
  const Outcome out = run_fleet(cases, {}, 9, 0.0, {}, {{2, 1'500'000, 2'500'000}});
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.leaves, 0u);
}

TEST(FleetServe, TwoRobotsGivenOneNodeIdAreRefusedByName) {
  auto cases = crossing();
  cases[1].spec.node = 1;
  const Outcome out = run_fleet(cases, {}, 1, 0.0);
  EXPECT_FALSE(out.finished);
  EXPECT_EQ(out.error, "robot b: node id 1 is another robot's too");
}

// ---- The operator's commands for a fleet (FleetServer::operate) and the console's messages
// (FleetConsoleView). Commands are given from the probe, i.e. where fleet-serve takes them:
// on the loop's thread before the fleet's pump.

OperatorCommand cmd(std::string_view text) { return std::get<OperatorCommand>(parse_operator_command(text)); }

std::vector<FleetRobotSpec> specs_of(const std::vector<RobotCase>& cases) {
  std::vector<FleetRobotSpec> s;
  for (const auto& c : cases) s.push_back(c.spec);
  return s;
}

TEST(FleetOperator, ARobotsCommandNamesItAndTheRestAreRefusedWithTheReason) {
  FleetServer fleet(etl1975(), HistoryMap{}, specs_of(crossing()), PlannerConfig{}, nullptr, [] { return std::string("t"); });
  ASSERT_FALSE(fleet.begin());
  const auto refused = [&](std::string_view text) {
    const OperatorAnswer a = fleet.operate(cmd(text));
    EXPECT_FALSE(a.accepted) << text << ": " << a.text;
    return a.text;
  };
  EXPECT_EQ(refused("pause"), "a fleet: name the robot first ('NAME: pause'; robots: a, b, c)");
  EXPECT_EQ(refused("goal 3,9,E"), "a fleet: name the robot first ('NAME: goal 3,9,E'; robots: a, b, c)");
  EXPECT_EQ(refused("d: pause"), "no robot 'd' in the fleet (robots: a, b, c)");
  EXPECT_TRUE(fleet.operate(cmd("b: pause")).accepted);
  EXPECT_TRUE(fleet.server(1).paused());
  EXPECT_FALSE(fleet.server(0).paused());
  EXPECT_EQ(refused("b: pause"), "the hand-over is already paused");
  EXPECT_TRUE(fleet.operate(cmd("b: resume")).accepted);
  EXPECT_FALSE(fleet.server(1).paused());
  EXPECT_NE(refused("a: cancel").find("its actions are its fleet plan's steps"), std::string::npos);
  for (const char* t : {"a: criterion euclidean", "a: rule remove go-ahead", "a: mode stream"})
    EXPECT_NE(refused(t).find("the fleet plan chooses every robot's route"), std::string::npos) << t;
  EXPECT_EQ(refused("a: answer 1 retry"), "no question is open: fleet-serve asks the operator none");
  EXPECT_NE(refused("a: quit").find("fleet-serve ends when every robot is at its goal"), std::string::npos);
  // A goal: a decision point nobody else parks on.
  EXPECT_NE(refused("a: goal 7,9,E").find("robot a: "), std::string::npos);
  EXPECT_EQ(refused("a: goal 9,3,N"), "robots a and c have the same goal cell (each parks on its own)");
  EXPECT_FALSE(fleet.replan_due());
  EXPECT_TRUE(fleet.operate(cmd("a: goal 3,9,E")).accepted);
  EXPECT_TRUE(fleet.replan_due());
  EXPECT_EQ(to_string(fleet.spec(0).goal), "S(3,9,E)");
  // The model is the fleet's: block and unblock, with or without a name.
  EXPECT_EQ(refused("block 4,4"), "(4,4) is not on a route of the map");
  EXPECT_EQ(refused("block 3,3"), "robot a stands on (3,3)");
  EXPECT_EQ(refused("x: block 7,3"), "no robot 'x' in the fleet (robots: a, b, c)");
  EXPECT_TRUE(fleet.operate(cmd("block 7,3")).accepted);
  EXPECT_TRUE(fleet.history().records_blocked({7, 3}));
  EXPECT_EQ(fleet.history().entries().back().source, "operator");
  EXPECT_EQ(refused("a: block 7,3"), "(7,3) is already impassable in the fleet's model");
  EXPECT_TRUE(fleet.operate(cmd("c: unblock 7,3")).accepted);
  EXPECT_FALSE(fleet.history().records_blocked({7, 3}));
  EXPECT_EQ(refused("unblock 7,3"), "(7,3) is not impassable in the fleet's model");
  const OperatorAnswer status = fleet.operate(cmd("status"));
  EXPECT_TRUE(status.accepted);
  EXPECT_EQ(status.text, fleet.status_line());
  EXPECT_TRUE(fleet.operate(cmd("c: status")).accepted);
}

// Robot b paused from the start: it is handed nothing while a and c drive their first
// steps, and a then waits for b (its next step needs the cell b stands on, fleet_plan.hpp:
// b was to make way into the siding at (18,3) first); resumed, every robot reaches its
// goal and nobody ever shares a cell.
TEST(FleetOperator, PausingOneRobotHoldsItWhileTheOthersDriveOn) {
  const auto cases = crossing();
  bool resumed = false;
  std::size_t b_actions_while_paused = 99;
  const Outcome out = run_fleet(cases, {}, 1, 0.0, [&](Probe& p) {
    if (p.now_us == 1000) {
      ASSERT_TRUE(p.fleet.operate(cmd("b: pause")).accepted);
    }
    const auto a = p.fleet.progress(0);
    const bool a_waits_for_b = std::any_of(a.waits_for.begin(), a.waits_for.end(), [](const StepRef& d) { return d.robot == 1; });
    if (!resumed && a.step >= 1 && a_waits_for_b && p.actions[2] >= 1) {
      b_actions_while_paused = p.actions[1];
      ASSERT_TRUE(p.fleet.operate(cmd("b: resume")).accepted);
      resumed = true;
    }
  });
  ASSERT_TRUE(resumed) << "a and c did not drive on, or a did not wait for b, while b was paused";
  EXPECT_EQ(b_actions_while_paused, 0u);
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
}

// Robot c is given a new goal once it has started: the fleet re-plans when every robot has
// ended the step it is on, and c ends on the new goal, facing as asked (the worlds' truth).
TEST(FleetOperator, ANewGoalForOneRobotIsReachedAfterTheFleetReplans) {
  auto cases = crossing();
  bool given = false;
  const Outcome out = run_fleet(cases, {}, 2, 0.05, [&](Probe& p) {
    if (!given && p.actions[2] >= 1) {
      const OperatorAnswer a = p.fleet.operate(cmd("c: goal 3,9,E"));
      ASSERT_TRUE(a.accepted) << a.text;
      given = true;
    }
  });
  ASSERT_TRUE(given);
  cases[2].spec.goal = {{3, 9}, Dir::E};
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(out.final_states[2], (route::State{3, 9, Dir::E}));
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.plans, 2u);
}

// The operator blocks (7,3), on robot a's first route, before any step starts: the fleet
// re-plans around it and no robot ever stands on it (the world would let them: it is
// the planner's model only).
TEST(FleetOperator, AnOperatorsBlockIsTheFleetsAndNoRobotEntersTheCell) {
  const auto cases = crossing();
  const Outcome out = run_fleet(cases, {}, 3, 0.05, [&](Probe& p) {
    if (p.now_us == 1000) {
      ASSERT_TRUE(p.fleet.operate(cmd("block 7,3")).accepted);
    }
  });
  expect_every_robot_at_its_goal(out, cases);
  EXPECT_EQ(first_overlap(out.occupancy), "");
  EXPECT_EQ(out.stats.plans, 2u);
  EXPECT_EQ(out.shared_findings, 1u);
  for (const Occupancy& o : out.occupancy)
    EXPECT_FALSE(o.cell == (route::Cell{7, 3})) << "robot " << o.robot << " on (7,3)";
  // The oracle can fail: without the block, robot a's plan drives through (7,3).
  const Outcome plain = run_fleet(cases, {}, 3, 0.05);
  EXPECT_TRUE(std::any_of(plain.occupancy.begin(), plain.occupancy.end(),
                          [](const Occupancy& o) { return o.cell == route::Cell{7, 3}; }));
}

// What the console receives during a crossing run with a slow robot c: the map once with
// every robot's colour (run.png's), then snapshots of every robot (its belief, route,
// DEQ_E, its node's link) and of the fleet (steps, who waits for whom), and every robot's
// trace events, named.
TEST(FleetConsole, ShowsEveryRobotItsQueueAndWhoWaitsForWhom) {
  using nlohmann::json;
  auto cases = crossing();
  cases[2].us_per_cell = 1'000'000;
  ConsoleHub hub(1 << 20);
  std::shared_ptr<ClientQueue> client;
  std::unique_ptr<FleetConsoleView> view;
  std::vector<json> messages;
  const auto take = [&] {
    while (auto m = client->pop(std::chrono::milliseconds(0))) messages.push_back(json::parse(*m));
  };
  const Outcome out = run_fleet(cases, {}, 4, 0.0, [&](Probe& p) {
    if (!view) {
      hub.set_welcome(fleet_map_message(etl1975(), p.fleet));
      client = hub.connect();
      view = std::make_unique<FleetConsoleView>(p.fleet);  // 50 ms between snapshots, as fleet-serve
    }
    // As fleet-serve: an update every loop step (at most 20 ms), and one at the end.
    if (p.now_us % 20'000 != 0 && !p.end) return;
    view->update(p.fleet, &p.link, p.end ? p.now_us + 1'000'000 : p.now_us, hub);
    take();
  });
  expect_every_robot_at_its_goal(out, cases);
  ASSERT_FALSE(messages.empty());
  const json& map = messages.front();
  ASSERT_EQ(map["type"], "map");
  ASSERT_EQ(map["robots"].size(), 3u);
  EXPECT_FALSE(map["routes"].empty());
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(map["robots"][i]["name"], cases[i].spec.name);
    EXPECT_EQ(map["robots"][i]["colour"], util::hex(util::fleet_colour(i)));
  }
  EXPECT_EQ(util::hex(util::fleet_colour(0)), "#145ac8");  // run.png's first robot, BGR (200,90,20)
  std::vector<std::set<std::uint32_t>> deq_e_ids(3);
  std::vector<std::set<std::string>> presents(3);
  std::vector<bool> at_goal(3, false), link_up(3, false), events(3, false);
  std::set<std::string> waits;  // "a waits for c#2"
  std::size_t snapshots = 0;
  for (const json& m : messages) {
    if (m["type"] == "event") {
      for (std::size_t i = 0; i < 3; ++i) events[i] = events[i] || m["robot"] == cases[i].spec.name;
      continue;
    }
    if (m["type"] != "snapshot") continue;
    ++snapshots;
    ASSERT_EQ(m["robots"].size(), 3u);
    EXPECT_EQ(m["fleet"]["plans"], 1u);
    for (std::size_t i = 0; i < 3; ++i) {
      const json& r = m["robots"][i];
      EXPECT_EQ(r["name"], cases[i].spec.name);
      for (const json& e : r["robot"]["deq_e"]) deq_e_ids[i].insert(e["id"].get<std::uint32_t>());
      presents[i].insert(r["robot"]["planner"]["present"].dump());
      at_goal[i] = at_goal[i] || r["fleet"]["at_goal"].get<bool>();
      link_up[i] = link_up[i] || r["robot"]["link"]["state"] == "up";
      for (const json& w : r["fleet"]["waits_for"])
        waits.insert(cases[i].spec.name + " waits for " + w["robot"].get<std::string>() + "#" + std::to_string(w["step"].get<int>()));
    }
  }
  EXPECT_GT(snapshots, 10u);
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE("robot " + cases[i].spec.name);
    EXPECT_GE(deq_e_ids[i].size(), 2u);  // its DEQ_E changed
    EXPECT_GE(presents[i].size(), 2u);   // its present state moved
    EXPECT_TRUE(at_goal[i]);
    EXPECT_TRUE(link_up[i]);
    EXPECT_TRUE(events[i]);
  }
  EXPECT_FALSE(waits.empty());
  for (const std::string& w : waits) EXPECT_NE(w.substr(0, 1), w.substr(12, 1)) << w;  // nobody waits for itself
  EXPECT_EQ(out.stats.waits_for_others > 0, !waits.empty());
}

// The truth the robot process offers for one robot is drawn for that robot only.
TEST(FleetConsole, ARobotsTruthIsItsOwn) {
  using nlohmann::json;
  FleetServer fleet(etl1975(), HistoryMap{}, specs_of(crossing()), PlannerConfig{}, nullptr, [] { return std::string("t"); });
  ASSERT_FALSE(fleet.begin());
  FleetConsoleView view(fleet, 0);
  view.set_truth(1, TruthOffer{.pose = TruthPose{.t_s = 1.0, .x_m = 7.5, .y_m = -1.5, .theta_rad = 3.14}, .world = {}});
  const json s = json::parse(view.snapshot(fleet, nullptr, HubStats{}, 0));
  EXPECT_TRUE(s["robots"][0]["robot"]["truth"].is_null());
  EXPECT_DOUBLE_EQ(s["robots"][1]["robot"]["truth"]["x"].get<double>(), 15.0);  // 7.5 m / 0.5 m per cell
  EXPECT_DOUBLE_EQ(s["robots"][1]["robot"]["truth"]["y"].get<double>(), 3.0);
  EXPECT_TRUE(s["robots"][2]["robot"]["truth"].is_null());
  EXPECT_EQ(s["robots"][1]["robot"]["link"]["state"], "none");
  EXPECT_EQ(s["fleet"]["plans"], 1u);
  EXPECT_EQ(s["robots"][1]["fleet"]["goal"], "(3,15)");
}

// The fleet's snapshot holds its shared history (a file's when= and source=) and every
// robot's name (fleet-serve's --robot): bytes that are not UTF-8 in them made dump()
// throw on the loop's thread. They are replaced by U+FFFD; the messages stay JSON.
TEST(FleetConsole, HistoryAndNamesThatAreNotUtf8DoNotThrow) {
  using nlohmann::json;
  auto history = HistoryMap::parse("blocked 0 0 from=0,1,N along=0..0 reason=obstacle distance_m=0.5 when=\xff\xfe "
                                   "source=exec\n", "bad.map");
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(history)) << std::get<route::MapError>(history).to_string();
  auto specs = specs_of(crossing());
  specs[0].name = "a\xc3";  // cut mid-character
  FleetServer fleet(etl1975(), std::get<HistoryMap>(std::move(history)), specs, PlannerConfig{}, nullptr,
                    [] { return std::string("t"); });
  ASSERT_FALSE(fleet.begin());
  FleetConsoleView view(fleet, 0);
  std::string map, snap;
  ASSERT_NO_THROW(map = fleet_map_message(etl1975(), fleet));
  ASSERT_NO_THROW(snap = view.snapshot(fleet, nullptr, HubStats{}, 0));
  EXPECT_EQ(json::parse(map)["robots"][0]["name"], "a\xef\xbf\xbd");
  const json s = json::parse(snap);
  EXPECT_EQ(s["robots"][0]["name"], "a\xef\xbf\xbd");
  ASSERT_EQ(s["fleet"]["history"].size(), 1u);
  EXPECT_EQ(s["fleet"]["history"][0]["when"], "\xef\xbf\xbd\xef\xbf\xbd");
}

// fleet-serve --report without links (every robot's session absent, node 2 claimed twice).
struct NoSessions final : link::FleetSessions {
  const link::Session* session(std::uint8_t) const override { return nullptr; }
  bool in_conflict(std::uint8_t node) const override { return node == 2; }
};

// What the report was before it was built with nlohmann, for the crossing fleet at its
// start, byte for byte (the layout, not the content, has changed since: nlohmann's indentation).
const char* const kFleetReport = R"json({
  "outcome": "goal",
  "elapsed_s": 3.14159,
  "authenticated": true,
  "fleet_plans": 1,
  "steps_started": 0,
  "waits_for_others": 0,
  "findings_shared": 0,
  "leaves": 0,
  "rejoins": 0,
  "robots": [
    {"name": "a", "node": 1, "goal": "(15,15)", "at_goal": false, "present": "S(3,3,E)", "reports": 0, "left": false, "failures": 0, "peer_restarts": 0, "frames_retransmitted": 0, "auth_sent": 0, "auth_verified": 0, "bad_mac": 0, "in_conflict": false},
    {"name": "b", "node": 2, "goal": "(3,15)", "at_goal": false, "present": "S(15,3,W)", "reports": 0, "left": false, "failures": 0, "peer_restarts": 0, "frames_retransmitted": 0, "auth_sent": 0, "auth_verified": 0, "bad_mac": 0, "in_conflict": true},
    {"name": "c", "node": 3, "goal": "(9,3)", "at_goal": false, "present": "S(9,15,N)", "reports": 0, "left": false, "failures": 0, "peer_restarts": 0, "frames_retransmitted": 0, "auth_sent": 0, "auth_verified": 0, "bad_mac": 0, "in_conflict": false}
  ]
}
)json";

TEST(FleetReport, FieldsOrderAndNumbersAsTheCommandWroteThem) {
  FleetServer fleet(etl1975(), HistoryMap{}, specs_of(crossing()), PlannerConfig{}, nullptr, [] { return std::string("t"); });
  ASSERT_FALSE(fleet.begin());
  const std::string text = fleet_report_json("goal", fleet, NoSessions{}, true, 3.14159265);
  const nlohmann::ordered_json got = nlohmann::ordered_json::parse(text, nullptr, false);
  ASSERT_FALSE(got.is_discarded()) << text;
  EXPECT_EQ(got, nlohmann::ordered_json::parse(kFleetReport)) << text;  // the order of the fields too
}

// A robot's name comes from the command line (--robot NAME:...): it was written into the
// report unescaped, so a quote or a backslash in it made the report invalid JSON, and bytes
// that are not UTF-8 made it unreadable to check_fleet.py.
TEST(FleetReport, ARobotsNameIsEscaped) {
  auto specs = specs_of(crossing());
  specs[0].name = "a \"quoted\" \\ name";
  specs[1].name = "b\xc3";  // cut mid-character
  FleetServer fleet(etl1975(), HistoryMap{}, specs, PlannerConfig{}, nullptr, [] { return std::string("t"); });
  ASSERT_FALSE(fleet.begin());
  const std::string text = fleet_report_json("goal", fleet, NoSessions{}, false, 1.0);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << text;
  EXPECT_EQ(j["robots"][0]["name"], "a \"quoted\" \\ name");
  EXPECT_EQ(j["robots"][1]["name"], "b\xef\xbf\xbd");
  EXPECT_EQ(j["robots"][2]["name"], specs[2].name);
}
}  // namespace
}  // namespace rig::planning::fleet
