#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <cmath>
#include <thread>
#include <vector>

#include "firmware_sim/sim.hpp"

namespace rig::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(r);
}

DriveParams noiseless() {
  DriveParams p;
  p.noise = false;
  return p;
}

TEST(DiffDrive, StraightRunCoversSpeedTimesTimeAfterTheRamp) {
  DiffDrive d(noiseless(), 1);
  d.set_command(0.4, 0.4);
  // Ramp 0 -> 0.4 m/s at 1 m/s^2 takes 0.4 s and covers 0.08 m; then 1.6 s at 0.4 m/s.
  for (int i = 0; i < 400; ++i) d.step(0.005);
  EXPECT_NEAR(d.pose().x(), 0.08 + 0.4 * 1.6, 1e-9);
  EXPECT_NEAR(d.pose().y(), 0.0, 1e-12);
  EXPECT_NEAR(d.wheel_speeds().x(), 0.4, 1e-12);
  // Encoders: 0.72 m at 2048 / (2 pi 0.04) ticks/m = 5867 ticks (floor).
  EXPECT_EQ(d.encoder_left(), static_cast<std::int32_t>(std::floor(0.72 * d.params().ticks_per_m() + 1e-9)));
  EXPECT_EQ(d.encoder_left(), d.encoder_right());
}

TEST(DiffDrive, SpeedIsClampedAndSpinInPlaceTurnsByTravelOverHalfBase) {
  DiffDrive d(noiseless(), 1);
  d.set_command(-2.0, 2.0);  // clamped to +-0.5 m/s
  for (int i = 0; i < 200; ++i) d.step(0.005);
  EXPECT_NEAR(d.wheel_speeds().y(), 0.5, 1e-12);
  // Rim travel 0.125 (ramp 0.5 s) + 0.25 (0.5 s at 0.5) = 0.375 m per wheel; omega
  // integrates to 2 * 0.375 / 0.30 = 2.5 rad; the centre stays put.
  EXPECT_NEAR(d.pose().z(), 2.5, 1e-9);
  EXPECT_NEAR(d.pose().x(), 0.0, 1e-12);
  EXPECT_NEAR(d.pose().y(), 0.0, 1e-12);
}

TEST(DiffDrive, ArcHasRadiusVOverOmega) {
  DiffDrive d(noiseless(), 1);
  d.set_command(0.2, 0.3);
  for (int i = 0; i < 100; ++i) d.step(0.005);  // both wheels at speed after 0.3 s
  // v = 0.25 m/s, omega = 0.1 / 0.30 rad/s: radius R = v / omega = 0.75 m, centre to the left.
  const double r = 0.75;
  const Eigen::Vector3d p0 = d.pose();
  const Eigen::Vector2d centre(p0.x() - r * std::sin(p0.z()), p0.y() + r * std::cos(p0.z()));
  for (int k = 0; k < 5; ++k) {
    for (int i = 0; i < 200; ++i) d.step(0.005);
    EXPECT_NEAR((d.pose().head<2>() - centre).norm(), r, 1e-6);
  }
}

TEST(DiffDrive, ThrunNoiseIsSeededAndSpreadsTheTruePoseNotTheEncoders) {
  DriveParams p;  // noise on
  auto run = [&](std::uint64_t seed) {
    DiffDrive d(p, seed);
    d.set_command(0.3, 0.3);
    for (int i = 0; i < 1000; ++i) d.step(0.005);
    return d;
  };
  const DiffDrive a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a.pose(), b.pose());
  EXPECT_NE(a.pose(), c.pose());
  EXPECT_EQ(a.encoder_left(), c.encoder_left());  // encoders count the wheels, not the slip
  // Spread over many seeds: 1000 steps of 1.5 mm with alpha3 = 0.1 give
  // sd(trans) = sqrt(1000 * 0.1) * 1.5 mm = 15 mm; the mean stays on the noiseless 1.455 m.
  double sum = 0, sq = 0;
  const int n = 200;
  for (int s = 0; s < n; ++s) {
    const double x = run(100 + s).pose().x();
    sum += x;
    sq += x * x;
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  DriveParams q = p;
  q.noise = false;
  DiffDrive ideal(q, 1);
  ideal.set_command(0.3, 0.3);
  for (int i = 0; i < 1000; ++i) ideal.step(0.005);
  EXPECT_NEAR(mean, ideal.pose().x(), 0.005);
  EXPECT_GT(sd, 0.010);
  EXPECT_LT(sd, 0.020);
}

TEST(World, CommandsEditTheTruthAndRejectBadInput) {
  World w(etl_map());
  EXPECT_TRUE(w.apply("block 7 9").ok);
  EXPECT_TRUE(w.has_obstacle_in({7, 9}));
  EXPECT_TRUE(w.apply("unblock 7 9").ok);
  EXPECT_FALSE(w.has_obstacle_in({7, 9}));
  EXPECT_TRUE(w.apply("vanish 12 9   # a comment").ok);
  EXPECT_FALSE(w.true_routes().is_route({12, 9}));
  EXPECT_TRUE(w.model_map().is_route({12, 9}));  // the planner's map is untouched
  EXPECT_EQ(w.status(), "vanish 12 9\n");
  EXPECT_TRUE(w.apply("restore 12 9").ok);
  EXPECT_TRUE(w.true_routes().is_route({12, 9}));
  EXPECT_TRUE(w.apply("obstacle 4.5 3 0.2").ok);
  EXPECT_TRUE(w.has_obstacle_in({5, 3}));  // 4.5 rounds away from zero
  EXPECT_TRUE(w.apply("clear").ok);
  EXPECT_TRUE(w.obstacles().empty());
  const CommandResult bad = w.apply("block 99 9");
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.message.find("outside the 19x17 map"), std::string::npos) << bad.message;
  EXPECT_FALSE(w.apply("fly 1 2").ok);
  EXPECT_FALSE(w.apply("block 7").ok);
  EXPECT_FALSE(w.apply("obstacle 1 2 -1").ok);
}

TEST(World, OverlayErrorsNameFileAndLine) {
  World w(etl_map());
  const CommandResult r = w.apply_overlay("; truth\nblock 7 9\n\nvanish x 9\n", "t.overlay");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message.rfind("t.overlay:4: vanish:", 0), 0u) << r.message;
  EXPECT_TRUE(w.has_obstacle_in({7, 9}));  // lines before the bad one were applied
  EXPECT_FALSE(w.load_overlay("/nonexistent.overlay").ok);
}

TEST(World, PaintsLinesObstaclesAndVanishedPieces) {
  World w(etl_map());
  const WorldLook look = w.look();
  // On the line between (3,9) and (4,9), off it half a cell north.
  EXPECT_EQ(w.floor().grey_at(world_x(3.5), world_y(9)), look.line_grey);
  EXPECT_EQ(w.floor().grey_at(world_x(3.5), world_y(8.5)), look.floor_grey);
  ASSERT_TRUE(w.apply("vanish 12 9").ok);
  ASSERT_TRUE(w.apply("block 7 9").ok);
  EXPECT_EQ(w.floor().grey_at(world_x(12), world_y(9)), look.floor_grey);
  EXPECT_EQ(w.floor().grey_at(world_x(11.5), world_y(9)), look.floor_grey);
  EXPECT_EQ(w.floor().grey_at(world_x(11), world_y(9)), look.line_grey);
  EXPECT_EQ(w.floor().grey_at(world_x(7), world_y(9)), look.obstacle_grey);
  EXPECT_EQ(w.floor().grey_at(world_x(7.2), world_y(9)), look.obstacle_grey);  // 0.1 m off centre
}

TEST(WorldControl, SocketEditsTheWorldAndAnswers) {
  World w(etl_map());
  const std::string name = "rig-fwsim-test-" + std::to_string(::getpid());
  std::string err;
  auto server = WorldControlServer::open(name, &err);
  ASSERT_TRUE(server) << err;
  EXPECT_FALSE(WorldControlServer::open(name, &err)) << "a second bind must fail";
  // The request is served by polling between physics steps; the client waits on its reply.
  std::optional<std::string> reply;
  std::thread client([&] { reply = world_request(name, "block 7 9", 2000, &err); });
  for (int i = 0; i < 2000 && !w.has_obstacle_in({7, 9}); ++i) {
    server->poll(w);
    ::usleep(1000);
  }
  client.join();
  ASSERT_TRUE(reply) << err;
  EXPECT_EQ(*reply, "ok");
  EXPECT_TRUE(w.has_obstacle_in({7, 9}));
  std::thread bad([&] { reply = world_request(name, "block 99 99", 2000, &err); });
  for (int i = 0; i < 200 && server->poll(w) == 0; ++i) ::usleep(1000);
  bad.join();
  ASSERT_TRUE(reply) << err;
  EXPECT_EQ(reply->rfind("error: block: cell (99,99) outside", 0), 0u) << *reply;
  EXPECT_FALSE(world_request(name + "-nobody", "status", 100, &err));
  EXPECT_NE(err.find("nobody"), std::string::npos) << err;
}

TEST(Sim, LockstepPortAdvancesTimeAndHidesNothingButTruth) {
  SimConfig cfg;
  cfg.drive.noise = false;
  Sim sim(World(etl_map()), cfg);
  sim.place_robot(route::State{3, 3, route::Dir::S});
  SimHardwarePort port(sim);
  EXPECT_EQ(port.now_us(), 0u);
  port.set_wheel_command({0.2f, 0.2f});
  port.wait_until_us(1'000'000);
  EXPECT_EQ(port.now_us(), 1'000'000u);
  // 0.2 m/s after a 0.2 s ramp (0.02 m) for 0.8 s: 0.18 m south of (3,3).
  EXPECT_NEAR(sim.true_pose().y_m, world_y(3) - 0.18, 1e-6);  // 0.2f is not 0.2
  const control::EncoderCounts e = port.read_encoders();
  EXPECT_NEAR(e.left / port.describe().ticks_per_m, 0.18, 2e-4);
  std::vector<std::uint8_t> buf(64 * 48);
  control::FrameInfo info;
  ASSERT_TRUE(port.read_camera_frame(buf, info));
  EXPECT_EQ(info.width_px, 64);
  EXPECT_EQ(info.time_us, 1'000'000u);
  std::vector<std::uint8_t> small(10);
  EXPECT_FALSE(port.read_camera_frame(small, info));
  // Facing S along x = 3 the line runs up the middle of the frame.
  EXPECT_GT(buf[24 * 64 + 32], 150);
  EXPECT_LT(buf[24 * 64 + 4], 110);
}

TEST(Sim, RealTimePortSleepsToTheScaledClock) {
  SimConfig cfg;
  Sim sim(World(etl_map()), cfg);
  SimHardwarePort port(sim, 10.0);  // sim time runs 10x the wall clock
  const auto t0 = std::chrono::steady_clock::now();
  port.wait_until_us(500'000);  // 0.5 s sim = 50 ms wall
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(wall, 0.045);
  EXPECT_NEAR(sim.time_s(), 0.5, 1e-9);
  EXPECT_GE(port.now_us(), 450'000u);
}

TEST(TruthLog, WrittenFileReadsBack) {
  SimConfig cfg;
  Sim sim(World(etl_map()), cfg);
  SimHardwarePort port(sim);
  port.wait_until_us(50'000);
  port.probe(control::ProbeEvent::ActionStarted, 7, route::Action::TurnLeft, true);
  port.wait_until_us(100'000);
  port.probe(control::ProbeEvent::ActionEnded, 7, route::Action::TurnLeft, false);
  const std::string path = "/tmp/firmware_sim_test_truth_" + std::to_string(::getpid()) + ".txt";
  std::string err;
  ASSERT_TRUE(sim.write_truth_log(path, &err)) << err;
  const auto log = read_truth_log(path, &err);
  ASSERT_TRUE(log) << err;
  ASSERT_EQ(log->size(), sim.truth_log().size());
  EXPECT_EQ((*log)[1].kind, TruthEntry::Kind::ActionStarted);
  EXPECT_EQ((*log)[1].action_id, 7);
  EXPECT_EQ((*log)[3].kind, TruthEntry::Kind::ActionEnded);
  EXPECT_FALSE((*log)[3].ok);
  EXPECT_NEAR((*log)[2].t_s, 0.1, 1e-9);
  const std::vector<std::uint16_t> ids = {7};
  EXPECT_EQ(check_action_sequence(*log, ids), "");
  {
    std::ofstream bad(path, std::ios::app);
    bad << "0.2 1 2 3 jump\n";
  }
  EXPECT_FALSE(read_truth_log(path, &err));
  EXPECT_NE(err.find(":" + std::to_string(log->size() + 3) + ": not a truth log line"), std::string::npos) << err;
  std::remove(path.c_str());
}

TEST(TruthLog, ActionSequenceCheckCatchesRepeatsAndSkips) {
  using K = TruthEntry::Kind;
  auto ev = [](K k, std::uint16_t id) { return TruthEntry{k, 0.0, {}, id, route::Action::GoAhead, true}; };
  const std::vector<std::uint16_t> ids = {1, 2, 3};
  std::vector<TruthEntry> good = {ev(K::ActionStarted, 1), ev(K::Tick, 0), ev(K::ActionEnded, 1),
                                  ev(K::ActionStarted, 2), ev(K::ActionEnded, 2),
                                  ev(K::ActionStarted, 3), ev(K::ActionEnded, 3)};
  EXPECT_EQ(check_action_sequence(good, ids), "");
  auto twice = good;
  twice.insert(twice.begin() + 3, {ev(K::ActionStarted, 1), ev(K::ActionEnded, 1)});
  EXPECT_NE(check_action_sequence(twice, ids).find("executed twice"), std::string::npos);
  std::vector<TruthEntry> skip = {ev(K::ActionStarted, 1), ev(K::ActionEnded, 1),
                                  ev(K::ActionStarted, 3), ev(K::ActionEnded, 3)};
  EXPECT_NE(check_action_sequence(skip, ids).find("skipped"), std::string::npos);
  std::vector<TruthEntry> overlap = {ev(K::ActionStarted, 1), ev(K::ActionStarted, 2)};
  EXPECT_NE(check_action_sequence(overlap, ids), "");
  good.pop_back();
  EXPECT_NE(check_action_sequence(good, ids).find("never ended"), std::string::npos);
}

}  // namespace
}  // namespace rig::sim
