// FleetSim: several bodies in one world. The oracles are outside the code under test:
// projective geometry (hal/camera_geometry.hpp's project_ground) says where robot B's
// square must appear in robot A's view, and kinematics written out by hand says at which
// tick two bodies driven at each other come closer than a body length.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>
#include <vector>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <optional>
#include <string>

#include "control_host/remote_port.hpp"
#include "firmware_sim/fleet.hpp"
#include "firmware_sim/robot_fleet.hpp"

namespace rig::sim {
namespace {

// Two parallel east-west routes, rows 1 and 3, cells 0..11.
World two_lane_world() {
  route::RouteMap m(12, 5);
  for (int x = 0; x < 12; ++x) {
    m.set_route({x, 1}, true);
    m.set_route({x, 3}, true);
  }
  return World(std::move(m));
}

SimConfig noiseless_config() {
  SimConfig c;
  c.drive.noise = false;
  c.camera.noise_sigma_grey = 0.0;
  return c;
}

// The simulated times [ms] of robot i's ticks on its truth log.
std::vector<long long> tick_times_ms(const FleetSim& fleet, std::size_t i) {
  std::vector<long long> ticks_ms;
  for (const TruthEntry& e : fleet.sim(i).truth_log())
    if (e.kind == TruthEntry::Kind::Tick) ticks_ms.push_back(std::llround(e.t_s * 1000));
  return ticks_ms;
}

// Every multiple of step_ms from step_ms to last_ms.
std::vector<long long> every_ms(long long step_ms, long long last_ms) {
  std::vector<long long> out;
  for (long long ms = step_ms; ms <= last_ms; ms += step_ms) out.push_back(ms);
  return out;
}

// The robot process's own ports for the fleet (open_fleet_ports, real sockets), each served
// on a thread of its own until stop().
class ServedPorts {
 public:
  ServedPorts(FleetSim& fleet, FleetLockstep& clock) : servers_(open_fleet_ports(fleet, clock, &error_)) {
    if (servers_)
      for (auto& s : *servers_) threads_.emplace_back([&s, this] { s.serve([this] { return stop_.load(); }, 1'000); });
  }
  ~ServedPorts() { stop(); }
  bool ok() const { return servers_.has_value(); }
  const std::string& error() const { return error_; }
  void stop() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
  }

 private:
  std::string error_;
  std::optional<std::vector<PortServer>> servers_;
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

// The grey robot `viewer` sees where the floor point (x, y) [m] projects; -1 off the image.
int grey_seen(const Sim& viewer, double x_m, double y_m) {
  const auto& g = viewer.camera_geometry();
  const auto px = camera::project_ground(g, viewer.true_pose(), x_m, y_m);
  if (!px) {
    ADD_FAILURE() << "(" << x_m << ", " << y_m << ") is behind the camera";
    return -1;
  }
  const int u = static_cast<int>(std::lround(px->u)), v = static_cast<int>(std::lround(px->v));
  if (u < 0 || v < 0 || u >= g.width_px || v >= g.height_px) {
    ADD_FAILURE() << "(" << x_m << ", " << y_m << ") is off the image at (" << u << ", " << v << ")";
    return -1;
  }
  return viewer.frame()[static_cast<std::size_t>(v * g.width_px + u)];
}

TEST(FleetSim, EachCameraSeesTheOtherBodyWhereProjectiveGeometrySaysAndNotItsOwn) {
  const std::vector<FleetRobot> robots{{"a", {2, 1, route::Dir::E}}, {"b", {3, 1, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  fleet.advance_to(0.05);
  const camera::Pose2 b = fleet.sim(1).true_pose();  // 0.5 m ahead of a, on its line
  const WorldLook look = fleet.sim(0).world().look();
  // The centre of b's square, and a point 0.1 m inside its near edge, are obstacle-dark.
  EXPECT_LT(grey_seen(fleet.sim(0), b.x_m, b.y_m), look.obstacle_grey + 10);
  EXPECT_LT(grey_seen(fleet.sim(0), b.x_m - 0.05, b.y_m + 0.1), look.obstacle_grey + 10);
  // 0.06 m beyond its side (off the route): plain floor grey.
  const int beside = grey_seen(fleet.sim(0), b.x_m - 0.05, b.y_m + kBodySide_m / 2 + 0.06);
  EXPECT_NEAR(beside, look.floor_grey, 10);
  // b looks ahead along an empty line: its own body is not painted into its view.
  EXPECT_NEAR(grey_seen(fleet.sim(1), b.x_m + 0.45, b.y_m), look.line_grey, 10);
  EXPECT_TRUE(fleet.sim(1).world().bodies().size() == 1);

  // The same pixel without b in the world: the route line, so the darkness was b's body.
  Sim alone(two_lane_world(), noiseless_config());
  alone.place_robot(route::State{2, 1, route::Dir::E});
  alone.advance_to(0.05);
  EXPECT_NEAR(grey_seen(alone, b.x_m, b.y_m), look.line_grey, 10);

  // b leaves (beyond the view range): the line under where it stood is painted back.
  fleet.sim(1).place_robot(world_pose({11, 3, route::Dir::E}));
  fleet.advance_to(0.10);
  EXPECT_TRUE(fleet.sim(0).world().bodies().empty());
  EXPECT_NEAR(grey_seen(fleet.sim(0), b.x_m, b.y_m), look.line_grey, 10);
}

TEST(FleetSim, ABodyMovingInViewIsRepaintedWhereItNowIsWithoutATrail) {
  const std::vector<FleetRobot> robots{{"a", {2, 1, route::Dir::E}}, {"b", {3, 1, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  fleet.sim(1).set_wheel_command(0.4, 0.4);  // b drives east, away from a (which stands)
  double t = 0.0;
  for (int i = 0; i < 10; ++i) fleet.advance_to(t += 0.05);
  const camera::Pose2 b = fleet.sim(1).true_pose();
  const double start_x = world_pose({3, 1, route::Dir::E}).x_m;
  // 0.4 s of ramp (0.08 m) and 0.1 s at 0.4 m/s: 0.12 m.
  ASSERT_NEAR(b.x_m - start_x, 0.12, 1e-6);
  const WorldLook look = fleet.sim(0).world().look();
  EXPECT_LT(grey_seen(fleet.sim(0), b.x_m - 0.1, b.y_m), look.obstacle_grey + 10);
  // Inside where b's trailing edge was at the start, now behind it: the line shows again.
  EXPECT_NEAR(grey_seen(fleet.sim(0), start_x - 0.12, b.y_m), look.line_grey, 10);
}

TEST(FleetSim, WorldEditsReachEveryRobotsWorld) {
  const std::vector<FleetRobot> robots{{"a", {0, 1, route::Dir::E}}, {"b", {0, 3, route::Dir::E}},
                                       {"c", {11, 3, route::Dir::W}}};
  World w = two_lane_world();
  ASSERT_TRUE(w.apply("block 5 1").ok);  // an edit made before the fleet is copied too
  FleetSim fleet(w, robots, noiseless_config());
  EXPECT_TRUE(fleet.apply("block 7 3").ok);
  EXPECT_FALSE(fleet.apply("block 99 3").ok);
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    EXPECT_TRUE(fleet.sim(i).world().has_obstacle_in({5, 1})) << fleet.name(i);
    EXPECT_TRUE(fleet.sim(i).world().has_obstacle_in({7, 3})) << fleet.name(i);
  }
}

// a at cell 1 and b at cell 5 of one row face each other, 2.0 m apart, and both drive at
// 0.3 m/s. The ramp at 1 m/s^2 takes 0.3 s and covers 0.045 m; then each covers 0.3 m/s.
// They are closer than one body (0.30 m) once each has covered 0.85 m: at
// t = 0.3 + (0.85 - 0.045) / 0.3 = 2.983 s, so at the tick of 3.00 s (ticks every 50 ms).
TEST(FleetSim, BodiesDrivenAtEachOtherAreCloserThanABodyAtThePredictedTick) {
  const std::vector<FleetRobot> robots{{"a", {1, 1, route::Dir::E}}, {"b", {5, 1, route::Dir::W}},
                                       {"c", {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  fleet.sim(0).set_wheel_command(0.3, 0.3);
  fleet.sim(1).set_wheel_command(0.3, 0.3);
  fleet.sim(2).set_wheel_command(0.3, 0.3);  // c runs beside a, one lane (1 m) away
  double t = 0.0;
  for (int i = 0; i < 80; ++i) fleet.advance_to(t += 0.05);
  const auto& a = fleet.sim(0).truth_log();
  const auto& b = fleet.sim(1).truth_log();
  const auto& c = fleet.sim(2).truth_log();
  const auto when = first_closer_than(a, b, kBodySide_m);
  ASSERT_TRUE(when.has_value());
  EXPECT_NEAR(*when, 3.00, 1e-6);
  EXPECT_FALSE(first_closer_than(a, c, kBodySide_m).has_value());
  const std::vector<std::vector<TruthEntry>> logs{a, b, c};
  const Approach near = closest_approach(logs);
  EXPECT_EQ(near.a, 0u);
  EXPECT_EQ(near.b, 1u);
  EXPECT_LT(near.distance_m, 0.05);  // they pass through each other: no physics between bodies
  EXPECT_EQ(near.common_ticks, 3u * 80u);  // 3 pairs, 80 ticks each
  // c and b run opposite ways on lanes 1 m apart: never closer than the lane spacing.
  const std::vector<std::vector<TruthEntry>> bc{b, c};
  EXPECT_NEAR(closest_approach(bc).distance_m, 1.0, 0.03);
}

TEST(FleetSim, TruthLogsOnePerRobotNamedAndReadBack) {
  const std::vector<FleetRobot> robots{{"north", {1, 1, route::Dir::E}}, {"south", {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  fleet.advance_to(0.05);
  const std::string path = ::testing::TempDir() + "fleet_truth.log";
  std::string error;
  ASSERT_TRUE(write_fleet_truth_logs(fleet, path, &error)) << error;
  EXPECT_EQ(fleet_truth_log_path(path, "south"), ::testing::TempDir() + "fleet_truth.south.log");
  EXPECT_EQ(fleet_truth_log_path("x/run", "a"), "x/run.a.log");
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    const std::string p = fleet_truth_log_path(path, fleet.name(i));
    std::ifstream in(p);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("# robot " + fleet.name(i) + "\n"), std::string::npos) << p;
    const auto back = read_truth_log(p, &error);
    ASSERT_TRUE(back) << error;
    ASSERT_EQ(back->size(), fleet.sim(i).truth_log().size());
    EXPECT_NEAR(back->back().pose.y_m, fleet.sim(i).true_pose().y_m, 1e-4);
  }
}

// robot --robot ... --pose-file FILE: every robot's truth offered live as FILE.NAME (for
// the fleet's console), its line 1 the robot's true pose, before any control host attached.
TEST(FleetRun, EveryRobotsTruthFileIsWrittenBesideTheOthers) {
  const std::string pose = ::testing::TempDir() + "fleet_pose." + std::to_string(::getpid());
  const std::vector<FleetRobot> robots{{"pa" + std::to_string(::getpid()), {1, 1, route::Dir::E}},
                                       {"pb" + std::to_string(::getpid()), {4, 3, route::Dir::W}}};
  for (const auto& r : robots) std::remove((pose + "." + r.name).c_str());
  volatile std::sig_atomic_t stop = 0;
  int status = -1;
  std::thread run([&] {
    status = run_fleet(two_lane_world(), {robots, {}, "", "rig-world-test" + std::to_string(::getpid()), "", 1, pose}, stop);
  });
  const auto exists = [](const std::string& p) { return std::ifstream(p).good(); };
  for (int i = 0; i < 2000 && !(exists(pose + "." + robots[0].name) && exists(pose + "." + robots[1].name)); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // a deadline for failure only (20 s)
  stop = 1;
  run.join();
  EXPECT_EQ(status, 0);
  for (const auto& r : robots) {
    std::ifstream in(pose + "." + r.name);
    double t_s = -1, x_m = -1, y_m = -1, theta = -1;
    std::string kind;
    ASSERT_TRUE(in >> t_s >> x_m >> y_m >> theta >> kind) << r.name;
    EXPECT_EQ(kind, "pose");
    EXPECT_NEAR(x_m, 0.5 * r.start.x, 1e-3) << r.name;   // cell (x, y) centre at (0.5 x, -0.5 y) m
    EXPECT_NEAR(y_m, -0.5 * r.start.y, 1e-3) << r.name;
    std::remove((pose + "." + r.name).c_str());
  }
}

// The fleet_truth command on logs written by a fleet: a and b driven at each other
// (closer than a body: exit 1), a and c on lanes 1 m apart (never: exit 0), a bad log
// (exit 2, named by file and line).
TEST(FleetTruthCommand, ReportsTheClosestApproachAndExitsByTheVerdict) {
  const std::vector<FleetRobot> robots{{"a", {1, 1, route::Dir::E}}, {"b", {5, 1, route::Dir::W}},
                                       {"c", {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  for (std::size_t i = 0; i < 3; ++i) fleet.sim(i).set_wheel_command(0.3, 0.3);
  double t = 0.0;
  for (int i = 0; i < 80; ++i) fleet.advance_to(t += 0.05);
  const std::string base = ::testing::TempDir() + "fleet_cmd.log";
  std::string error;
  ASSERT_TRUE(write_fleet_truth_logs(fleet, base, &error)) << error;
  auto run = [](const std::string& args, std::string* out) {
    std::string text;
    FILE* p = ::popen((std::string(RIG_FLEET_TRUTH) + " " + args + " 2>&1").c_str(), "r");
    char buf[512];
    while (p && std::fgets(buf, sizeof buf, p)) text += buf;
    const int st = p ? ::pclose(p) : -1;
    *out = text;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  const std::string a = fleet_truth_log_path(base, "a"), b = fleet_truth_log_path(base, "b"),
                    c = fleet_truth_log_path(base, "c");
  std::string out;
  EXPECT_EQ(run(a + " " + b + " " + c, &out), 1) << out;
  EXPECT_NE(out.find("CLOSER than 0.30 m"), std::string::npos) << out;
  EXPECT_NE(out.find(a), std::string::npos) << out;
  EXPECT_EQ(run(a + " " + c, &out), 0) << out;
  EXPECT_NE(out.find("closest approach 1.000 m"), std::string::npos) << out;
  const std::string bad = ::testing::TempDir() + "fleet_cmd_bad.log";
  std::ofstream(bad) << "# robot x\n0.05 1 2 3 tick\n0.10 1 2 tick\n";
  EXPECT_EQ(run(a + " " + bad, &out), 2) << out;
  EXPECT_NE(out.find(bad + ":3: not a truth log line"), std::string::npos) << out;
}

// Two control hosts ticking at 50 ms and 30 ms on their own threads: the shared clock
// only ever stops at a time one of them waits for, the earliest first, never beyond, so
// the fleet's ticks are exactly the union of both tick series, whatever the scheduling.
// Then b leaves (detaches) and a goes on alone.
TEST(FleetLockstep, TheClockStopsAtEveryTickEitherHostWaitsForAndADetachedOneHoldsNobody) {
  const std::vector<FleetRobot> robots{{"a", {1, 1, route::Dir::E}}, {"b", {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  FleetLockstep clock(fleet);
  clock.set_attached(0, true);
  clock.set_attached(1, true);
  auto run = [&clock](std::size_t i, std::uint64_t period_us, int ticks, std::vector<std::uint64_t>* seen) {
    for (int k = 1; k <= ticks; ++k) {
      clock.port(i).wait_until_us(period_us * static_cast<std::uint64_t>(k));
      seen->push_back(clock.port(i).now_us());
    }
  };
  std::vector<std::uint64_t> seen_a, seen_b;
  std::thread tb([&] {
    run(1, 30'000, 20, &seen_b);  // to 0.6 s
    clock.set_attached(1, false);
  });
  run(0, 50'000, 20, &seen_a);  // to 1.0 s: the last 0.4 s without b
  tb.join();
  for (std::size_t k = 0; k < seen_a.size(); ++k) EXPECT_EQ(seen_a[k], 50'000 * (k + 1));
  for (std::size_t k = 0; k < seen_b.size(); ++k) EXPECT_EQ(seen_b[k], 30'000 * (k + 1));
  std::vector<long long> expected_ms;
  for (int ms = 10; ms <= 1000; ms += 10)
    if ((ms % 50 == 0) || (ms % 30 == 0 && ms <= 600)) expected_ms.push_back(ms);
  EXPECT_EQ(tick_times_ms(fleet, 0), expected_ms);
}

// The fleet clock with one robot done (the defect a two-robot run in the VM found: the
// clock stopped when the first robot reached its goal). Two control hosts over the
// robot process's own ports (open_fleet_ports, real sockets): host a is idle from the
// start and follows the control host's rule for an idle lockstep host
// (RemoteHardwarePort::may_hold_clock: hold the clock, i.e. no Step, while the planner has
// nothing); host b drives 40 ticks of 50 ms. On a fleet's shared clock a must not hold,
// so b's 40 ticks happen while a is still attached. Were a allowed to hold, b could not
// tick at all until a gave up and left (after kMaxHolds held calls, no wall clock).
TEST(FleetLockstep, AnIdleControlHostDoesNotHoldTheFleetsClock) {
  const std::string tag = std::to_string(::getpid());
  const std::vector<FleetRobot> robots{{"clk-a-" + tag, {1, 1, route::Dir::E}}, {"clk-b-" + tag, {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  FleetLockstep clock(fleet);
  ServedPorts ports(fleet, clock);
  ASSERT_TRUE(ports.ok()) << ports.error();
  std::string error;
  // Both attached before either ticks (connect returns after the Hello, which the server
  // answers after its client hook attached the robot).
  auto a = control::RemoteHardwarePort::connect(robots[0].name, 2000, &error);
  ASSERT_TRUE(a) << error;
  auto b = control::RemoteHardwarePort::connect(robots[1].name, 2000, &error);
  ASSERT_TRUE(b) << error;
  EXPECT_TRUE(a->lockstep());
  EXPECT_FALSE(a->may_hold_clock());
  std::atomic<bool> b_done{false};
  bool a_gave_up = false;
  std::uint64_t a_steps = 0;
  std::thread idle_host([&] {
    constexpr std::uint64_t kMaxHolds = 2'000'000;
    std::uint64_t holds = 0, t_us = 0;
    while (!b_done.load()) {
      if (a->may_hold_clock()) {
        if (++holds > kMaxHolds) {
          a_gave_up = true;
          break;
        }
        std::this_thread::yield();
        continue;
      }
      a->wait_until_us(t_us += 50'000);  // an idle tick: wheels off, standing still
      ++a_steps;
    }
    a.reset();  // leaves: the port server detaches robot a
  });
  for (std::uint64_t k = 1; k <= 40; ++k) b->wait_until_us(50'000 * k);
  const std::uint64_t b_end_us = b->now_us();
  b_done = true;
  b.reset();  // b leaves, so a's tick in flight completes and a sees b_done
  idle_host.join();
  ports.stop();
  EXPECT_FALSE(a_gave_up) << "the idle host held the clock: robot b could not move while it was attached";
  EXPECT_EQ(b_end_us, 2'000'000u);
  EXPECT_GE(a_steps, 39u);  // a ticked along with b's clock
}


// A control host's link while the fleet's clock is held (the defect a 5 s --leave-after found
// in the loaded VM: the demo's kill held every body 8.5 s, no control host sent a heartbeat
// meanwhile, and the planner took them all to have left). RemoteHardwarePort's wait service
// runs while a Step waits: here robot a's own hold at 0.1 s freezes the clock, the hold
// handler makes the wake fd (a pipe, standing in for the CAN socket) readable, and the
// service, woken by it alone (its period is a minute), runs three times before it releases
// the hold; a's Step returns only after that, and every 50 ms tick is in the truth log.
TEST(FleetLockstep, APortWaitingOnAHeldClockServesTheLinkMeanwhile) {
  const std::string tag = std::to_string(::getpid());
  const std::vector<FleetRobot> robots{{"svc-a-" + tag, {1, 1, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  auto parsed = parse_sim_event("sim=0.1:hold:h");
  ASSERT_TRUE(std::holds_alternative<SimEvent>(parsed));
  fleet.sim(0).events().add(std::get<SimEvent>(parsed));
  FleetLockstep clock(fleet);
  int wake[2];
  ASSERT_EQ(::pipe(wake), 0);
  std::atomic<int> holds_seen{0};
  clock.set_hold_handler([&](std::size_t, const std::string&, double) {
    ++holds_seen;
    const char byte = 1;
    EXPECT_EQ(::write(wake[1], &byte, 1), 1);
  });
  ServedPorts ports(fleet, clock);
  ASSERT_TRUE(ports.ok()) << ports.error();
  std::string error;
  auto a = control::RemoteHardwarePort::connect(robots[0].name, 2000, &error);
  ASSERT_TRUE(a) << error;
  std::atomic<int> waits_returned{0};
  std::vector<int> returned_at_service;  // waits_returned at each service call
  a->set_wait_service(wake[0], 60'000, [&] {
    char byte = 0;
    EXPECT_EQ(::read(wake[0], &byte, 1), 1);  // only woken by the fd
    returned_at_service.push_back(waits_returned.load());
    if (returned_at_service.size() < 3) {
      EXPECT_EQ(::write(wake[1], &byte, 1), 1);  // another frame arrives
    } else {
      EXPECT_TRUE(clock.release("h").ok);
    }
  });
  for (std::uint64_t k = 1; k <= 10; ++k) {
    a->wait_until_us(50'000 * k);
    ++waits_returned;
  }
  const std::uint64_t end_us = a->now_us();
  a.reset();
  ports.stop();
  ::close(wake[0]);
  ::close(wake[1]);
  EXPECT_EQ(holds_seen.load(), 1);
  ASSERT_EQ(returned_at_service.size(), 3u);
  EXPECT_EQ(returned_at_service[0], returned_at_service[2]) << "a's wait returned while the clock was held";
  EXPECT_LE(returned_at_service[0], 2);  // held at the end of the 0.1 s tick
  EXPECT_EQ(end_us, 500'000u);
  EXPECT_EQ(tick_times_ms(fleet, 0), every_ms(50, 500));
}

// A hold in one robot's schedule (sim_events.hpp, here robot b's sim=0.2:hold:kill) freezes
// the shared clock for both bodies at the end of that tick: while it is held robot b's
// control host leaves and a new one attaches (a kill and restart, as tools/demo does it),
// robot a's host waits for its next tick and does not get it; a release of another name
// is refused; after `release kill` both go on and every 50 ms tick of both is in the truth.
TEST(FleetLockstep, AHoldOfOneRobotFreezesEveryBodyUntilReleased) {
  const std::vector<FleetRobot> robots{{"a", {1, 1, route::Dir::E}}, {"b", {1, 3, route::Dir::E}}};
  FleetSim fleet(two_lane_world(), robots, noiseless_config());
  FleetLockstep clock(fleet);
  auto parsed = parse_sim_event("sim=0.2:hold:kill");
  ASSERT_TRUE(std::holds_alternative<SimEvent>(parsed));
  fleet.sim(1).events().add(std::get<SimEvent>(parsed));
  std::atomic<int> holds_seen{0};
  std::size_t held_robot = 9;
  double held_at_s = -1.0;
  clock.set_hold_handler([&](std::size_t robot, const std::string& hold, double t_s) {
    EXPECT_EQ(hold, "kill");
    held_robot = robot;
    held_at_s = t_s;
    ++holds_seen;
  });
  EXPECT_FALSE(clock.release("kill").ok);  // nothing is held yet
  clock.set_attached(0, true);
  clock.set_attached(1, true);
  std::atomic<std::uint64_t> a_at_us{0};
  std::thread host_a([&] {
    for (std::uint64_t k = 1; k <= 10; ++k) {
      clock.port(0).wait_until_us(50'000 * k);
      a_at_us = clock.port(0).now_us();
    }
  });
  std::thread host_b([&] {  // b's first incarnation: ticks until the hold, then is "killed"
    for (std::uint64_t k = 1; holds_seen.load() == 0; ++k) clock.port(1).wait_until_us(50'000 * k);
  });
  host_b.join();
  clock.set_attached(1, false);  // SIGKILL: the port server sees the client go
  clock.set_attached(1, true);   // the restarted control host
  for (int i = 0; i < 10'000; ++i) std::this_thread::yield();  // give a every chance to run on
  EXPECT_EQ(held_robot, 1u);
  EXPECT_NEAR(held_at_s, 0.2, 1e-9);
  EXPECT_NEAR(clock.locked([](FleetSim& f) { return f.time_s(); }), 0.2, 1e-9) << "the clock moved while held";
  EXPECT_LE(a_at_us.load(), 200'000u);
  EXPECT_FALSE(clock.release("other").ok);
  std::thread host_b2([&] {
    for (std::uint64_t k = 5; k <= 10; ++k) clock.port(1).wait_until_us(50'000 * k);
  });
  EXPECT_TRUE(clock.release("kill").ok);
  host_a.join();
  host_b2.join();
  EXPECT_EQ(a_at_us.load(), 500'000u);
  EXPECT_EQ(holds_seen.load(), 1);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(tick_times_ms(fleet, i), every_ms(50, 500)) << "robot " << i;
}

}  // namespace
}  // namespace rig::sim
