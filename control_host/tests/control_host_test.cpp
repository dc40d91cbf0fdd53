#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <filesystem>
#include <fstream>
#include <thread>

#include "sim_harness/run_command.hpp"
#include "control_host/tests/rig_fixture.hpp"

namespace rig::control {
namespace {

using route::Action;
using route::Cell;
using route::Dir;
using route::FailReason;
using route::State;
using testing::Rig;
using testing::RigOptions;

constexpr double kStopTolerance_cells = 0.12;  // 6 cm at 0.5 m pitch

// §4: from each of the four headings, go-ahead stops at the map's next decision point.
// Covers a crossing (9,9), dead ends at the map edge ((9,0), (0,3)), a corner (18,9) and a
// dead-end spur (18,12).
TEST(GoAhead, StopsAtTheNextDecisionPointFromEachHeading) {
  const route::RouteMap map = testing::etl_map();
  const State starts[] = {{9, 9, Dir::N}, {9, 9, Dir::E}, {9, 9, Dir::S}, {9, 9, Dir::W},
                          {3, 3, Dir::W}, {15, 9, Dir::E}, {18, 9, Dir::S}, {9, 3, Dir::N}};
  for (const State& s : starts) {
    SCOPED_TRACE(route::to_string(s));
    const auto leg = map.next_decision_point(s);
    ASSERT_TRUE(leg);
    Rig rig(s, {Action::GoAhead});
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 1u);
    const route::ExecReport& r = rig.outcomes()[0].report;
    EXPECT_TRUE(r.ok) << route::fail_reason_name(r.reason);
    EXPECT_EQ(r.last_decision_point, leg->end);
    EXPECT_EQ(r.heading, s.dir);
    EXPECT_NEAR(rig.true_x_cells(), leg->end.x, kStopTolerance_cells);
    EXPECT_NEAR(rig.true_y_cells(), leg->end.y, kStopTolerance_cells);
    EXPECT_LT(testing::heading_error_deg(rig.true_heading_deg(), testing::dir_deg(s.dir)), 6.0);
    EXPECT_EQ(rig.exec->stats().decision_points, 1u);
  }
}

// §4: each turn acquires the right line — checked on the true heading after each turn and
// by a go-ahead along the acquired line reaching the decision point that line leads to.
TEST(Turns, EachTurnAcquiresTheRightLine) {
  struct Case {
    State start;
    Action turn;
    Dir expect;
    Cell reached;  // after a go-ahead on the new line
  };
  const Case cases[] = {
      {{9, 9, Dir::N}, Action::TurnLeft, Dir::W, {3, 9}},
      {{9, 9, Dir::N}, Action::TurnRight, Dir::E, {15, 9}},
      {{9, 9, Dir::N}, Action::TurnAround, Dir::S, {9, 15}},
      {{3, 9, Dir::S}, Action::TurnLeft, Dir::E, {9, 9}},
      {{18, 9, Dir::E}, Action::TurnRight, Dir::S, {18, 12}},   // corner
      {{0, 3, Dir::W}, Action::TurnAround, Dir::E, {3, 3}},     // dead end
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(route::to_string(c.start) + " " + std::string(route::action_name(c.turn)));
    Rig rig(c.start, {c.turn, Action::GoAhead});
    // Stop after the turn to look at the true heading.
    while (rig.outcomes().empty() && rig.exec->stats().ticks < 400) {
      rig.port->wait_until_us(rig.exec->stats().ticks * 50'000);
      rig.exec->tick();
    }
    ASSERT_EQ(rig.outcomes().size(), 1u);
    EXPECT_TRUE(rig.outcomes()[0].report.ok);
    EXPECT_EQ(rig.outcomes()[0].report.heading, c.expect);
    EXPECT_LT(testing::heading_error_deg(rig.true_heading_deg(), testing::dir_deg(c.expect)), 6.0);
    EXPECT_NEAR(rig.true_x_cells(), c.start.x, 0.1);  // turned in place
    EXPECT_NEAR(rig.true_y_cells(), c.start.y, 0.1);
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 2u);
    EXPECT_TRUE(rig.outcomes()[1].report.ok);
    EXPECT_EQ(rig.outcomes()[1].report.last_decision_point, c.reached);
    EXPECT_NEAR(rig.true_x_cells(), c.reached.x, kStopTolerance_cells);
    EXPECT_NEAR(rig.true_y_cells(), c.reached.y, kStopTolerance_cells);
  }
}

const std::vector<Action> kSection31 = {Action::GoAhead, Action::TurnLeft, Action::GoAhead,
                                        Action::GoAhead};

// §4: the §3.1 command sequence from S(3,3,S) reaches S(15,9,E) with noise on.
TEST(Section31, CommandSequenceReachesTheGoalWithNoise) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RigOptions o;
    o.seed = seed;
    Rig rig({3, 3, Dir::S}, kSection31, o);
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 4u);
    for (const ActionOutcome& a : rig.outcomes()) EXPECT_TRUE(a.report.ok) << "action " << a.id;
    EXPECT_EQ(rig.exec->estimated_state(), (State{15, 9, Dir::E}));
    EXPECT_NEAR(rig.true_x_cells(), 15.0, kStopTolerance_cells);
    EXPECT_NEAR(rig.true_y_cells(), 9.0, kStopTolerance_cells);
    EXPECT_LT(testing::heading_error_deg(rig.true_heading_deg(), 0.0), 6.0);
    const std::vector<std::uint16_t> ids = {1, 2, 3, 4};
    EXPECT_EQ(sim::check_action_sequence(rig.sim->truth_log(), ids), "");
    EXPECT_EQ(rig.exec->stats().decision_points, 3u);
    // No assertion on overruns: a tick's work is timed on the wall clock, so a loaded
    // machine could make one; the budget is measured by control_host_bench.
  }
}

// §4: with (7,9) blocked the 3rd command fails; the report's position estimate brackets
// the true stop position.
TEST(Section31, BlockedCellFailsTheThirdCommandAndTheReportBracketsTheTruth) {
  for (std::uint64_t seed : {1u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RigOptions o;
    o.seed = seed;
    o.world_edits = {"block 7 9"};
    Rig rig({3, 3, Dir::S}, kSection31, o);
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 3u);
    EXPECT_TRUE(rig.outcomes()[0].report.ok);
    EXPECT_TRUE(rig.outcomes()[1].report.ok);
    const route::ExecReport& r = rig.outcomes()[2].report;
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.reason, FailReason::Obstacle);
    EXPECT_EQ(r.last_decision_point, (Cell{3, 9}));
    EXPECT_EQ(r.heading, Dir::E);
    EXPECT_EQ(rig.source->discarded(), 1u);  // the 4th go-ahead was dropped, never run
    const std::vector<std::uint16_t> ids = {1, 2, 3};
    EXPECT_EQ(sim::check_action_sequence(rig.sim->truth_log(), ids), "");
    // The planner reads S(?, 9, E) as (3 + d / pitch, 9). Odometry error is bounded by
    // 0.05 m + 3% of d (the Thrun noise gives ~1.2 cm/sqrt(m)); the truth must lie inside.
    const double d = r.distance_since_dp_m;
    const double tol_m = 0.05 + 0.03 * d;
    const double true_along_m = (rig.true_x_cells() - 3.0) * route::kCellPitch_m;
    EXPECT_GE(true_along_m, d - tol_m);
    EXPECT_LE(true_along_m, d + tol_m);
    EXPECT_NEAR(rig.true_y_cells(), 9.0, 0.1);
    // And it stopped short of the obstacle's near edge (7 cells - 0.15 m).
    EXPECT_LT(true_along_m, 4 * route::kCellPitch_m - 0.15);
    EXPECT_GT(true_along_m, 2 * route::kCellPitch_m);
  }
}

// §4: a vanished piece of line is a failure, not followed into the floor.
TEST(VanishedLine, IsDetectedAsAFailureNotFollowedIntoTheFloor) {
  struct Case {
    State start;
    Cell vanished;
    double limit_along_cells;  // the last painted cell centre before the gap, along the heading
  };
  const Case cases[] = {{{9, 9, Dir::E}, {12, 9}, 2.0}, {{3, 3, Dir::S}, {3, 6}, 2.0},
                        {{3, 9, Dir::E}, {5, 9}, 1.0}};
  for (const Case& c : cases) {
    SCOPED_TRACE("vanish " + std::to_string(c.vanished.x) + "," + std::to_string(c.vanished.y));
    RigOptions o;
    o.world_edits = {"vanish " + std::to_string(c.vanished.x) + " " + std::to_string(c.vanished.y)};
    Rig rig(c.start, {Action::GoAhead}, o);
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 1u);
    const route::ExecReport& r = rig.outcomes()[0].report;
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.reason, FailReason::LineEnded);
    // Along the heading, the robot never went more than 0.1 m past the line's last cell.
    double max_along = -1e9;
    for (const sim::TruthEntry& e : rig.sim->truth_log()) {
      const double x = e.pose.x_m / route::kCellPitch_m, y = -e.pose.y_m / route::kCellPitch_m;
      max_along = std::max(max_along, (x - c.start.x) * route::dx(c.start.dir) +
                                          (y - c.start.y) * route::dy(c.start.dir));
    }
    EXPECT_LE(max_along, c.limit_along_cells + 0.2);
    EXPECT_GE(max_along, c.limit_along_cells - 0.3);  // and it did drive up to the end
    EXPECT_NEAR(r.distance_since_dp_m, c.limit_along_cells * route::kCellPitch_m, 0.12);
  }
}

// The floor's look is configurable; a thinner, dimmer line seen through motion blur,
// more sensor noise and the larger camera still carries the §3.1 sequence.
TEST(Section31, HoldsForOtherLinesBlurAndResolution) {
  struct Case {
    const char* name;
    double width_m;
    std::uint8_t floor, line;
    double exposure_s, sigma;
    int w, h;
  };
  const Case cases[] = {{"thin dim line, blur", 0.03, 90, 160, 0.03, 6.0, 64, 48},
                        {"wide line, noisy", 0.08, 60, 200, 0.0, 12.0, 64, 48},
                        {"160x120 with blur", 0.05, 70, 200, 0.03, 5.0, 160, 120},
                        {"80x60", 0.05, 70, 200, 0.0, 5.0, 80, 60}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    RigOptions o;
    o.look.line_width_m = c.width_m;
    o.look.floor_grey = c.floor;
    o.look.line_grey = c.line;
    o.exec.vision.line_width_m = static_cast<float>(c.width_m);
    o.exposure_s = c.exposure_s;
    o.noise_sigma_grey = c.sigma;
    o.camera_width = c.w;
    o.camera_height = c.h;
    Rig rig({3, 3, Dir::S}, kSection31, o);
    rig.run();
    ASSERT_EQ(rig.outcomes().size(), 4u);
    for (const ActionOutcome& a : rig.outcomes())
      EXPECT_TRUE(a.report.ok) << "action " << a.id << " " << route::fail_reason_name(a.report.reason);
    EXPECT_NEAR(rig.true_x_cells(), 15.0, kStopTolerance_cells);
    EXPECT_NEAR(rig.true_y_cells(), 9.0, kStopTolerance_cells);
  }
}

// A turn with no line to acquire fails line-lost; the report's heading is where the robot
// really ended up facing, to the nearest grid direction.
TEST(Failures, TurnWithoutALineIsLineLost) {
  Rig rig({3, 3, Dir::E}, {Action::TurnLeft});  // no route N of (3,3)
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  const route::ExecReport& r = rig.outcomes()[0].report;
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, FailReason::LineLost);
  const double true_deg = rig.true_heading_deg();
  Dir nearest = Dir::E;
  for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W})
    if (testing::heading_error_deg(true_deg, testing::dir_deg(d)) < 45.0) nearest = d;
  EXPECT_EQ(r.heading, nearest) << "true heading " << true_deg << " deg";
  EXPECT_NEAR(rig.true_x_cells(), 3.0, 0.1);  // it turned in place
}

// The line vanishing under the robot's eyes while it follows: line-lost, and it stops.
TEST(Failures, LineVanishingWhileFollowingIsLineLost) {
  Rig rig({3, 9, Dir::E}, {Action::GoAhead});
  for (int i = 0; i < 40; ++i) {  // 2 s: at about x = 4
    rig.port->wait_until_us(static_cast<std::uint64_t>(i) * 50'000);
    rig.exec->tick();
  }
  for (int x = 4; x <= 8; ++x) ASSERT_TRUE(rig.sim->world().apply("vanish " + std::to_string(x) + " 9").ok);
  const double x_at_edit = rig.true_x_cells();
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  EXPECT_EQ(rig.outcomes()[0].report.reason, FailReason::LineLost);
  // Five frames of no line at 0.25 m/s, plus braking: well under half a metre.
  EXPECT_LT(rig.true_x_cells() - x_at_edit, 1.0);
}

// A decision point the map promises but the world lacks (the crossing at (15,9) is a
// straight line in reality): the go-ahead gives up half a pitch past it, as a timeout.
TEST(Failures, MissingDecisionPointIsATimeoutJustPastIt) {
  RigOptions o;
  o.world_edits = {"vanish 15 8", "vanish 15 10"};
  Rig rig({9, 9, Dir::E}, {Action::GoAhead}, o);
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  const route::ExecReport& r = rig.outcomes()[0].report;
  EXPECT_EQ(r.reason, FailReason::Timeout);
  EXPECT_EQ(r.last_decision_point, (Cell{9, 9}));
  EXPECT_GT(rig.true_x_cells(), 15.4);
  EXPECT_LT(rig.true_x_cells(), 15.8);
}

// Issue 9: a go-ahead whose decision point lies behind the robot (its pose and the plan
// disagree) cannot be executed as planned. It fails at once, without driving, with its
// own reason — it used to be reported as a timeout.
TEST(Failures, GoAheadWhoseDecisionPointIsNotAheadIsTargetNotAhead) {
  Rig rig({3, 3, Dir::S}, {Action::GoAhead});    // planned from (3,3) to (3,9)
  rig.exec->set_present_state({3, 12, Dir::S});  // but the executive stands past (3,9)
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  const route::ExecReport& r = rig.outcomes()[0].report;
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, FailReason::TargetNotAhead) << route::fail_reason_name(r.reason);
  EXPECT_NEAR(rig.true_y_cells(), 3.0, 0.1);  // it did not drive
}

// Issue 16, campaign seed 102: the control host came back 2.84 m into the go-ahead from
// (3,9) to the junction (3,15), 0.16 m short of it; the planner asked for a go-ahead from
// (3,14) to (3,15). The crossing is below the camera's view by then: the executive drives
// the rest by odometry and stops on the junction, instead of refusing for ever.
TEST(GoAhead, AJunctionBelowTheCamerasViewIsReachedByOdometry) {
  Rig rig({3, 14, Dir::S}, {Action::GoAhead, Action::TurnLeft});  // to (3,15), then east
  constexpr double kSouth = -1.5707963267948966;
  const double y_cells = 9.0 + 2.84 / route::kCellPitch_m;       // 14.68
  rig.sim->place_robot(camera::Pose2{3 * route::kCellPitch_m, -y_cells * route::kCellPitch_m, kSouth});
  route::ExecReport present;
  present.last_decision_point = {3, 9};
  present.heading = Dir::S;
  present.distance_since_dp_m = 2.84;
  rig.exec->restore_present(present, 3.0, y_cells, OdometryEstimate{3.0, y_cells, kSouth});
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 2u);
  EXPECT_TRUE(rig.outcomes()[0].report.ok) << route::fail_reason_name(rig.outcomes()[0].report.reason);
  EXPECT_TRUE(rig.outcomes()[1].report.ok) << "the turn at the junction finds the line east";
  EXPECT_NEAR(rig.true_y_cells(), 15.0, 0.1);
  EXPECT_LT(testing::heading_error_deg(rig.true_heading_deg(), testing::dir_deg(Dir::E)), 5.0);
}

// Stop holds the robot where it is and succeeds.
TEST(Stop, HoldsThePositionAndSucceeds) {
  Rig rig({3, 3, Dir::S}, {Action::Stop, Action::Stop});
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 2u);
  EXPECT_TRUE(rig.outcomes()[0].report.ok);
  EXPECT_TRUE(rig.outcomes()[1].report.ok);
  EXPECT_NEAR(rig.true_x_cells(), 3.0, 1e-3);
  EXPECT_NEAR(rig.true_y_cells(), 3.0, 1e-3);
}

// After the §3.1 failure the planner re-plans from S(?, 9, E) (PAPER.md §3.1): a source
// that hands out the detour once the 3rd command fails. The executive must start the new
// plan from mid-edge (its own odometry gives the distance back to (3,9)) and reach the goal
// by (3,3) -> (9,3) -> (9,9) -> (15,9).
class ReplanningSource final : public ActionSource {
 public:
  ReplanningSource(const route::RouteMap& map, std::vector<ActionItem> first) : map_(map), items_(std::move(first)) {
    items_.reserve(64);
  }
  std::size_t request_actions(std::span<ActionItem> out) override {
    std::size_t n = 0;
    while (next_ < items_.size() && n < out.size()) out[n++] = items_[next_++];
    return n;
  }
  void on_action_finished(std::uint16_t id, const route::ExecReport& r) override {
    reports.emplace_back(id, r);
    if (r.ok || replanned_) return;
    replanned_ = true;
    next_ = items_.size();  // the rest of the old plan is void (the executive discards it too)
    // S(?, 9, E) estimated from the report; the re-plan starts with turning around there.
    const int x = r.last_decision_point.x + static_cast<int>(std::lround(r.distance_since_dp_m / route::kCellPitch_m));
    State s{x, r.last_decision_point.y, r.heading};
    std::uint16_t id_next = 100;
    auto add = [&](Action a) {
      ActionItem it{id_next++, a, s, s};
      if (a == Action::GoAhead) {
        // From mid-edge the next decision point is the one behind the estimate's cell.
        route::Cell c = s.cell();
        do c = route::step(c, s.dir); while (!map_.is_decision_point(c));
        it.to = {c.x, c.y, s.dir};
      } else if (a == Action::TurnAround) it.to.dir = route::turn_around(s.dir);
      else if (a == Action::TurnRight) it.to.dir = route::turn_right(s.dir);
      else if (a == Action::TurnLeft) it.to.dir = route::turn_left(s.dir);
      s = it.to;
      items_.push_back(it);
    };
    for (Action a : {Action::TurnAround, Action::GoAhead, Action::TurnRight, Action::GoAhead,
                     Action::TurnRight, Action::GoAhead, Action::TurnRight, Action::GoAhead,
                     Action::TurnLeft, Action::GoAhead})
      add(a);
  }
  bool exhausted() const override { return next_ >= items_.size(); }
  std::vector<std::pair<std::uint16_t, route::ExecReport>> reports;

 private:
  const route::RouteMap& map_;
  std::vector<ActionItem> items_;
  std::size_t next_ = 0;
  bool replanned_ = false;
};

TEST(Section31, ReplanFromTheFailurePointReachesTheGoal) {
  RigOptions o;
  o.world_edits = {"block 7 9"};
  Rig rig({3, 3, Dir::S}, kSection31, o);
  ReplanningSource src(rig.map, rig.source->items());
  Executive exec(*rig.port, src, std::span(rig.frame.get(), kMaxFrameBytes));
  exec.set_present_state({3, 3, Dir::S});
  exec.run(20 * 600);
  ASSERT_EQ(src.reports.size(), 3u + 10u);
  EXPECT_EQ(src.reports[2].second.reason, FailReason::Obstacle);
  for (std::size_t i = 3; i < src.reports.size(); ++i)
    EXPECT_TRUE(src.reports[i].second.ok) << "re-plan action " << src.reports[i].first;
  EXPECT_EQ(exec.estimated_state(), (State{15, 9, Dir::E}));
  EXPECT_NEAR(rig.true_x_cells(), 15.0, kStopTolerance_cells);
  EXPECT_NEAR(rig.true_y_cells(), 9.0, kStopTolerance_cells);
  std::vector<std::uint16_t> ids = {1, 2, 3};
  for (std::uint16_t id = 100; id < 110; ++id) ids.push_back(id);
  EXPECT_EQ(sim::check_action_sequence(rig.sim->truth_log(), ids), "");
}

// §4: same seed, same run; another seed, another run.
TEST(Determinism, SameSeedSameRun) {
  auto run = [](std::uint64_t seed) {
    RigOptions o;
    o.seed = seed;
    Rig rig({3, 3, Dir::S}, kSection31, o);
    rig.run();
    return rig.sim->truth_log();
  };
  const auto a = run(11), b = run(11), c = run(12);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].pose.x_m, b[i].pose.x_m) << "entry " << i;
    ASSERT_EQ(a[i].pose.y_m, b[i].pose.y_m) << "entry " << i;
    ASSERT_EQ(a[i].pose.theta_rad, b[i].pose.theta_rad) << "entry " << i;
    ASSERT_EQ(a[i].kind, b[i].kind) << "entry " << i;
  }
  bool differs = a.size() != c.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].pose.x_m != c[i].pose.x_m;
  EXPECT_TRUE(differs);
}

// The world edited through its control socket while the robot runs: blocking (7,9)
// mid-leg makes the go-ahead fail for the obstacle.
TEST(WorldControl, BlockingACellWhileRunningStopsTheRobot) {
  Rig rig({3, 9, Dir::E}, {Action::GoAhead});
  const std::string name = "rig-control-test-" + std::to_string(::getpid());
  std::string err;
  auto server = sim::WorldControlServer::open(name, &err);
  ASSERT_TRUE(server) << err;
  rig.sim->attach_control(&*server);
  for (int i = 0; i < 40; ++i) {  // 2 s: under way, (7,9) not yet in view
    rig.port->wait_until_us(static_cast<std::uint64_t>(i) * 50'000);
    rig.exec->tick();
  }
  EXPECT_TRUE(rig.outcomes().empty());
  std::optional<std::string> reply;
  std::thread client([&] { reply = sim::world_request(name, "block 7 9", 5000, &err); });
  // The simulator serves the request between physics steps; keep ticking until it has.
  for (int i = 40; i < 200 && !rig.sim->world().has_obstacle_in({7, 9}); ++i) {
    rig.port->wait_until_us(static_cast<std::uint64_t>(i) * 50'000);
    rig.exec->tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  client.join();
  ASSERT_TRUE(reply) << err;
  EXPECT_EQ(*reply, "ok");
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  EXPECT_EQ(rig.outcomes()[0].report.reason, FailReason::Obstacle);
  EXPECT_LT(rig.true_x_cells(), 7.0 - 0.3);
}

// The `world` CLI against a running simulator: exit 0 on ok, 2 when the world refuses the
// command, 1 with no simulator.
TEST(WorldControl, CliEditsARunningWorld) {
  Rig rig({3, 9, Dir::E}, {Action::GoAhead});
  const std::string name = "rig-cli-test-" + std::to_string(::getpid());
  std::string err;
  auto server = sim::WorldControlServer::open(name, &err);
  ASSERT_TRUE(server) << err;
  rig.sim->attach_control(&*server);
  auto cli = [&](const std::string& args) {
    int rc = -1;
    std::thread t([&] {
      rc = std::system((std::string(RIG_WORLD_CLI) + " --name " + args + " > /dev/null 2>&1").c_str());
    });
    // Serve while the CLI waits for its reply.
    for (int i = 0; i < 3000 && rc == -1; ++i) {
      server->poll(rig.sim->world());
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    t.join();
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(cli(name + " vanish 5 9"), 0);
  EXPECT_FALSE(rig.sim->world().true_routes().is_route({5, 9}));
  EXPECT_EQ(cli(name + " block 1 2 3"), 2);
  EXPECT_EQ(cli(name + "-absent status"), 1);
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  EXPECT_EQ(rig.outcomes()[0].report.reason, FailReason::LineEnded);
}

// A port that is slow on some ticks: the deadline monitor must count exactly those.
class SlowPort final : public HardwarePort {
 public:
  SlowPort(HardwarePort& inner, int every, std::chrono::microseconds delay)
      : inner_(inner), every_(every), delay_(delay) {}
  BodyDescription describe() const override { return inner_.describe(); }
  bool read_camera_frame(std::span<std::uint8_t> b, FrameInfo& i) override { return inner_.read_camera_frame(b, i); }
  EncoderCounts read_encoders() override {
    if (++calls_ % every_ == 0) std::this_thread::sleep_for(delay_);
    return inner_.read_encoders();
  }
  void set_wheel_command(const WheelCommand& c) override { inner_.set_wheel_command(c); }
  std::uint64_t now_us() override { return inner_.now_us(); }
  void wait_until_us(std::uint64_t t) override { inner_.wait_until_us(t); }

 private:
  HardwarePort& inner_;
  int every_;
  std::chrono::microseconds delay_;
  int calls_ = 0;
};

TEST(DeadlineMonitor, CountsTicksThatOverrunTheirPeriod) {
  Rig rig({9, 9, Dir::E}, {Action::GoAhead});
  SlowPort slow(*rig.port, 10, std::chrono::microseconds(120'000));
  ExecutiveConfig cfg;
  cfg.tick_hz = 10.0;  // 100 ms budget; every 10th tick sleeps 120 ms, the rest take < 1 ms
  Executive exec(slow, *rig.source, std::span(rig.frame.get(), kMaxFrameBytes), cfg);
  exec.set_present_state({9, 9, Dir::E});
  exec.run(30);
  EXPECT_EQ(exec.stats().ticks, 30u);
  EXPECT_EQ(exec.stats().overruns, 3u);
  EXPECT_GE(exec.stats().max_work_us, 120'000u);
}

// A scripted source: hands out at most `per_request` actions, retracts some.
class ScriptedSource final : public ActionSource {
 public:
  std::vector<ActionItem> items;
  std::size_t next = 0, per_request = 1;
  std::vector<std::uint16_t> to_cancel;  // asked once, on the first poll after `cancel_after_starts`
  std::size_t cancel_after_starts = 1;
  std::vector<std::pair<std::uint16_t, bool>> cancel_results;
  std::vector<std::uint16_t> started, finished;
  std::size_t max_outstanding = 0;  // handed out but not yet finished/cancelled

  std::size_t request_actions(std::span<ActionItem> out) override {
    std::size_t n = 0;
    while (next < items.size() && n < out.size() && n < per_request) out[n++] = items[next++];
    max_outstanding = std::max(max_outstanding, next - finished.size() - cancelled());
    return n;
  }
  std::size_t poll_cancellations(std::span<std::uint16_t> out) override {
    if (started.size() < cancel_after_starts || to_cancel.empty()) return 0;
    std::size_t n = std::min(out.size(), to_cancel.size());
    std::copy_n(to_cancel.begin(), n, out.begin());
    to_cancel.clear();
    return n;
  }
  void on_cancel_result(std::uint16_t id, bool c) override { cancel_results.emplace_back(id, c); }
  void on_action_started(std::uint16_t id) override { started.push_back(id); }
  void on_action_finished(std::uint16_t id, const route::ExecReport&) override { finished.push_back(id); }
  bool exhausted() const override { return next >= items.size(); }
  std::size_t cancelled() const {
    return static_cast<std::size_t>(std::count_if(cancel_results.begin(), cancel_results.end(),
                                                  [](auto& p) { return p.second; }));
  }
};

TEST(ActionSource, CancelledActionsNeverRunAndTheExecutiveConfirms) {
  Rig rig({9, 9, Dir::N}, {});
  ScriptedSource src;
  src.per_request = 8;
  // turn-left, turn-right, turn-left, turn-right from S(9,9,N).
  const State n{9, 9, Dir::N}, w{9, 9, Dir::W};
  src.items = {{1, Action::TurnLeft, n, w}, {2, Action::TurnRight, w, n},
               {3, Action::TurnLeft, n, w}, {4, Action::TurnRight, w, n}};
  src.to_cancel = {3, 1, 99};  // 3 queued -> cancelled; 1 running -> refused; 99 unknown -> refused
  Executive exec(*rig.port, src, std::span(rig.frame.get(), kMaxFrameBytes));
  exec.set_present_state(n);
  exec.run(2000);
  EXPECT_TRUE(exec.finished());
  const std::vector<std::pair<std::uint16_t, bool>> expect_results = {{3, true}, {1, false}, {99, false}};
  EXPECT_EQ(src.cancel_results, expect_results);
  EXPECT_EQ(src.started, (std::vector<std::uint16_t>{1, 2, 4}));
  EXPECT_EQ(src.finished, (std::vector<std::uint16_t>{1, 2, 4}));
  EXPECT_EQ(exec.stats().actions_cancelled, 1u);
  const std::vector<std::uint16_t> ids = {1, 2, 4};
  EXPECT_EQ(sim::check_action_sequence(rig.sim->truth_log(), ids), "");
}

TEST(ActionSource, QueueStaysBoundedAndIsRefilledWhenLow) {
  Rig rig({9, 9, Dir::N}, {});
  ScriptedSource src;
  src.per_request = 100;
  State s{9, 9, Dir::N};
  for (std::uint16_t id = 1; id <= 20; ++id) {
    const State next{9, 9, route::turn_left(s.dir)};
    src.items.push_back({id, Action::TurnLeft, s, next});
    s = next;
  }
  Executive exec(*rig.port, src, std::span(rig.frame.get(), kMaxFrameBytes));
  exec.set_present_state({9, 9, Dir::N});
  exec.run(20000);
  ASSERT_EQ(src.finished.size(), 20u);
  for (std::uint16_t i = 0; i < 20; ++i) EXPECT_EQ(src.finished[i], i + 1);
  // At most the queue plus the running action are ever outstanding.
  EXPECT_LE(src.max_outstanding, Executive::kQueueCapacity + 1);
  EXPECT_GE(src.max_outstanding, Executive::kQueueCapacity);
  EXPECT_LT(testing::heading_error_deg(rig.true_heading_deg(), 90.0), 8.0);  // 20 quarter turns
}

// The executive's state fits the PDP-12 budget: a static_assert in executive.cpp (a compile-
// time fact); control_host_bench prints the size.

TEST(RealTime, ScaledClockRunGivesTheSameOutcome) {
  Rig rig({15, 9, Dir::E}, {Action::GoAhead});
  // Sim time at 5x the wall clock: 10 ms of wall time per 50 ms tick. A tick that is late
  // anyway (a loaded machine) lets the robot coast; that is real-time behaviour, so the
  // stop tolerance here is wider than in lockstep.
  sim::SimHardwarePort rt(*rig.sim, 5.0);
  Executive exec(rt, *rig.source, std::span(rig.frame.get(), kMaxFrameBytes));
  exec.set_present_state({15, 9, Dir::E});
  const auto t0 = std::chrono::steady_clock::now();
  exec.run(1000);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(rig.outcomes().size(), 1u);
  EXPECT_TRUE(rig.outcomes()[0].report.ok);
  EXPECT_EQ(rig.outcomes()[0].report.last_decision_point, (Cell{18, 9}));
  EXPECT_NEAR(rig.true_x_cells(), 18.0, 0.3) << exec.stats().overruns << " overruns";
  // It was paced by the clock (slept rather than raced); not a speed assertion.
  EXPECT_GT(wall, 0.5 * rig.sim->time_s() / 5.0);
}

TEST(RunCommand, ParsesArgumentsAndRejectsBadOnes) {
  auto ok = parse_run_args({"--map", "m.map", "--start", "3,3,S", "--actions", "go-ahead,turn-left",
                            "--block", "7,9", "--block", "8,9", "--seed", "5", "--trace", "t.txt"});
  ASSERT_TRUE(std::holds_alternative<RunOptions>(ok));
  const RunOptions& o = std::get<RunOptions>(ok);
  EXPECT_EQ(o.robot.start, (State{3, 3, Dir::S}));
  EXPECT_EQ(o.actions, (std::vector<Action>{Action::GoAhead, Action::TurnLeft}));
  EXPECT_EQ(o.robot.blocks.size(), 2u);
  EXPECT_EQ(o.robot.seed, 5u);
  auto err = [](std::vector<std::string> a) {
    auto r = parse_run_args(a);
    return std::holds_alternative<std::string>(r) ? std::get<std::string>(r) : std::string();
  };
  EXPECT_NE(err({"--map", "m", "--start", "3,3", "--actions", "stop"}).find("--start"), std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "go-ahead,fly"}).find("'fly'"), std::string::npos);
  EXPECT_NE(err({"--start", "3,3,S", "--actions", "stop"}).find("--map"), std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "stop", "--block", "7"}).find("--block"), std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "stop", "--bogus"}).find("--bogus"), std::string::npos);
  EXPECT_NE(err({"--map"}).find("needs a value"), std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "stop", "--line-width", "0"}).find("--line-width"),
            std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "stop", "--contrast", "300"}).find("--contrast"),
            std::string::npos);
  EXPECT_NE(err({"--map", "m", "--start", "3,3,S", "--actions", "stop", "--camera", "320x240"}).find("--camera"),
            std::string::npos);
}

int run_cli(std::vector<std::string> args, std::string* out_text = nullptr, std::string* err_text = nullptr) {
  auto parsed = parse_run_args(args);
  if (!std::holds_alternative<RunOptions>(parsed)) return -1;
  std::ostringstream out, err;
  const int rc = run_offline(std::get<RunOptions>(parsed), out, err);
  if (out_text) *out_text = out.str();
  if (err_text) *err_text = err.str();
  return rc;
}

TEST(RunCommand, ExitStatusIsZeroThreeOrOne) {
  const std::string map = std::string(RIG_MAPS_DIR) + "/etl1975.map";
  std::string out, err;
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "go-ahead,turn-left,go-ahead,go-ahead"}, &out), 0);
  EXPECT_NE(out.find("action 4 go-ahead S(9,9,E) -> S(15,9,E): ok"), std::string::npos) << out;
  EXPECT_NE(out.find("final pose estimate: S(15,9,E)"), std::string::npos) << out;
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "go-ahead,turn-left,go-ahead,go-ahead",
                     "--block", "7,9"}, &out), 3);
  EXPECT_NE(out.find("action 3 go-ahead S(3,9,E) -> S(9,9,E): FAILED obstacle; last decision point (3,9), heading E"),
            std::string::npos) << out;
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "go-ahead,turn-left,go-ahead,go-ahead",
                     "--overlay", std::string(RIG_EXAMPLES_DIR) + "/etl1975_section31.overlay"}, &out), 3);
  EXPECT_NE(out.find("action 3 go-ahead S(3,9,E) -> S(9,9,E): FAILED obstacle"), std::string::npos) << out;
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "stop", "--overlay", "/nonexistent.overlay"},
                    &out, &err), 1);
  EXPECT_NE(err.find("/nonexistent.overlay"), std::string::npos) << err;
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "go-ahead,turn-left,go-ahead,go-ahead",
                     "--line-width", "0.03", "--contrast", "60", "--blur", "0.03", "--camera", "80x60"}, &out), 0)
      << out;
  EXPECT_EQ(run_cli({"--map", "/nonexistent.map", "--start", "3,3,S", "--actions", "stop"}, &out, &err), 1);
  EXPECT_NE(err.find("/nonexistent.map"), std::string::npos);
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,N", "--actions", "go-ahead"}, &out, &err), 1);
  EXPECT_NE(err.find("no route ahead"), std::string::npos) << err;
  EXPECT_EQ(run_cli({"--map", map, "--start", "0,0,N", "--actions", "stop"}, &out, &err), 1);
  EXPECT_EQ(run_cli({"--map", map, "--start", "3,3,S", "--actions", "stop", "--block", "99,1"}, &out, &err), 1);
  EXPECT_NE(err.find("outside"), std::string::npos) << err;
}

TEST(RunCommand, WritesTraceAndFrames) {
  const std::string map = std::string(RIG_MAPS_DIR) + "/etl1975.map";
  const auto dir = std::filesystem::temp_directory_path() / ("rig_ch_test_" + std::to_string(::getpid()));
  const std::string trace = (dir / "trace.txt").string();
  const std::string frames = (dir / "frames").string();
  std::filesystem::create_directories(dir);
  ASSERT_EQ(run_cli({"--map", map, "--start", "15,9,E", "--actions", "go-ahead", "--trace", trace,
                     "--frames", frames}), 0);
  std::ifstream in(trace);
  std::string line;
  int starts = 0, ends = 0, ticks = 0;
  while (std::getline(in, line)) {
    if (line.find(" start 1 go-ahead") != std::string::npos) ++starts;
    if (line.find(" end 1 go-ahead ok") != std::string::npos) ++ends;
    if (line.find(" tick") != std::string::npos) ++ticks;
  }
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(ends, 1);
  EXPECT_GT(ticks, 50);
  const auto n = std::distance(std::filesystem::directory_iterator(frames), std::filesystem::directory_iterator());
  EXPECT_GE(n, ticks);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rig::control

namespace rig::control {
namespace {

// A control host restarted mid-turn (core_memory.hpp) resumes with the robot rotated part
// of the way. The next turn is to a heading: it sweeps only the rest and faces the right
// line, instead of sweeping a full quarter past it.
TEST(Turns, ATurnStartedOffGridSweepsOnlyTheRest) {
  const State start{3, 9, Dir::W};
  Rig rig(start, {Action::TurnLeft, Action::GoAhead});
  camera::Pose2 pose = sim::world_pose(start);
  pose.theta_rad += 70.0 * 3.14159265358979 / 180.0;  // 70 deg of the turn-left W -> S done
  rig.sim->place_robot(pose);
  route::ExecReport where;
  where.last_decision_point = start.cell();
  where.heading = Dir::W;
  rig.exec->restore_present(where, start.x, start.y,
                            {static_cast<double>(start.x), static_cast<double>(start.y), pose.theta_rad});
  rig.run();
  ASSERT_EQ(rig.outcomes().size(), 2u);
  EXPECT_TRUE(rig.outcomes()[0].report.ok);
  EXPECT_EQ(rig.outcomes()[0].report.heading, Dir::S);
  EXPECT_TRUE(rig.outcomes()[1].report.ok);
  EXPECT_EQ(rig.outcomes()[1].report.last_decision_point, (Cell{3, 15}));
  EXPECT_NEAR(rig.true_y_cells(), 15, kStopTolerance_cells);
}

}  // namespace
}  // namespace rig::control
