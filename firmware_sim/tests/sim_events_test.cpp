#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "firmware_sim/sim.hpp"
#include "firmware_sim/sim_events.hpp"

namespace rig::sim {
namespace {

route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(r);
}

SimEvent parsed(const std::string& text) {
  auto r = parse_sim_event(text);
  if (auto* e = std::get_if<std::string>(&r)) ADD_FAILURE() << *e;
  return std::get_if<SimEvent>(&r) ? std::get<SimEvent>(r) : SimEvent{};
}

std::string parse_error(const std::string& text) {
  auto r = parse_sim_event(text);
  return std::get_if<std::string>(&r) ? std::get<std::string>(r) : "";
}

TEST(SimEvents, ParsesEveryMomentAndEdit) {
  const SimEvent a = parsed("enter=4,9:block:8,9");
  EXPECT_EQ(a.when, SimEvent::When::EnterCell);
  EXPECT_EQ(a.cell, (route::Cell{4, 9}));
  EXPECT_EQ(a.count, 1);
  EXPECT_EQ(a.what, SimEvent::What::Block);
  EXPECT_EQ(a.target, (route::Cell{8, 9}));
  const SimEvent b = parsed("enter=5,9*2:hold:kill-control");
  EXPECT_EQ(b.count, 2);
  EXPECT_EQ(b.what, SimEvent::What::Hold);
  EXPECT_EQ(b.hold_name, "kill-control");
  const SimEvent c = parsed("sim=12.5:hold:partition:3");
  EXPECT_EQ(c.when, SimEvent::When::SimTime);
  EXPECT_DOUBLE_EQ(c.at_s, 12.5);
  EXPECT_EQ(c.hold_name, "partition:3");  // the rest of the text, colons and all
  const SimEvent d = parsed("action=5:unblock:7,9");
  EXPECT_EQ(d.when, SimEvent::When::ActionStart);
  EXPECT_EQ(d.count, 5);
  EXPECT_EQ(d.what, SimEvent::What::Unblock);
}

TEST(SimEvents, BadEventsNameTheWrongPart) {
  EXPECT_NE(parse_error("enter=4,9").find("expected WHEN:WHAT"), std::string::npos);
  EXPECT_NE(parse_error("soon:block:1,1").find("'soon': the moment must be"), std::string::npos);
  EXPECT_NE(parse_error("enter=4:block:1,1").find("'enter=4': enter= needs a cell"), std::string::npos);
  EXPECT_NE(parse_error("enter=4,9*0:block:1,1").find("count N >= 1"), std::string::npos);
  EXPECT_NE(parse_error("sim=-1:block:1,1").find("T >= 0"), std::string::npos);
  EXPECT_NE(parse_error("sim=1:paint:1,1").find("'paint:1,1': the edit must be"), std::string::npos);
  EXPECT_NE(parse_error("action=2:block:x").find("needs a cell"), std::string::npos);
  EXPECT_NE(parse_error("action=2:hold:").find("hold:NAME needs a name"), std::string::npos);
}

TEST(SimEvents, CellIsTheNearestCentre) {
  EXPECT_EQ(cell_at({1.5, -4.5, 0.0}), (route::Cell{3, 9}));
  EXPECT_EQ(cell_at({1.74, -4.26, 0.0}), (route::Cell{3, 9}));
  EXPECT_EQ(cell_at({1.76, -4.5, 0.0}), (route::Cell{4, 9}));
}

// Drives south from the centre of (3,3) at 0.2 m/s (after a 0.2 s ramp at 1 m/s^2 that
// covers 0.02 m): the border of (3,4) lies 0.25 m south, reached at 0.2 + 0.23 / 0.2 =
// 1.35 s. Returns when the block of (3,6) appeared, ticking the port every tick_us.
double block_time_with_ticks(std::uint64_t tick_us) {
  SimConfig cfg;
  cfg.drive.noise = false;
  Sim sim(World(etl_map()), cfg);
  sim.place_robot(route::State{3, 3, route::Dir::S});
  sim.events().add(parsed("enter=3,4:block:3,6"));
  SimHardwarePort port(sim);
  port.set_wheel_command({0.2f, 0.2f});
  for (std::uint64_t t = tick_us; t <= 3'000'000; t += tick_us) port.wait_until_us(t);
  EXPECT_TRUE(sim.world().has_obstacle_in({3, 6}));
  EXPECT_TRUE(sim.events().all_fired());
  const auto& log = sim.events().fired_log();
  EXPECT_EQ(log.size(), 1u);
  return log.empty() ? -1.0 : std::stod(log[0].substr(2));  // "t=1.350 s ..."
}

TEST(SimEvents, EnterFiresInThePhysicsStepNotTheTick) {
  // The same moment whether the control host ticks at 20 Hz, 4 Hz or once for 3 s: the
  // edit does not depend on how fast (or slowly) the hosts drive the clock. (Ticks are
  // whole physics steps, 5 ms, as the executive's 50 ms tick is.)
  const double t_20hz = block_time_with_ticks(50'000);
  EXPECT_NEAR(t_20hz, 1.35, 0.006);
  EXPECT_DOUBLE_EQ(block_time_with_ticks(250'000), t_20hz);
  EXPECT_DOUBLE_EQ(block_time_with_ticks(3'000'000), t_20hz);
}

TEST(SimEvents, NthEntryCountsReturnsToTheCell) {
  SimConfig cfg;
  cfg.drive.noise = false;
  Sim sim(World(etl_map()), cfg);
  sim.place_robot(route::State{3, 3, route::Dir::S});  // first entry of (3,3)
  sim.events().add(parsed("enter=3,3*2:block:3,6"));
  SimHardwarePort port(sim);
  port.set_wheel_command({0.3f, 0.3f});
  port.wait_until_us(2'000'000);  // south into (3,4) and beyond
  EXPECT_FALSE(sim.world().has_obstacle_in({3, 6}));
  port.set_wheel_command({-0.3f, -0.3f});
  port.wait_until_us(6'000'000);  // backs into (3,3) again: its second entry
  EXPECT_TRUE(sim.world().has_obstacle_in({3, 6}));
}

TEST(SimEvents, HoldsReachThePortsHandlerAtTheEndOfTheirTick) {
  SimConfig cfg;
  cfg.drive.noise = false;
  Sim sim(World(etl_map()), cfg);
  sim.place_robot(route::State{3, 3, route::Dir::S});
  sim.events().add(parsed("sim=0.12:hold:first"));
  sim.events().add(parsed("action=2:hold:second"));
  SimHardwarePort port(sim);
  std::vector<std::pair<std::string, double>> holds;
  port.set_hold_handler([&](const std::string& name) { holds.push_back({name, sim.time_s()}); });
  port.wait_until_us(100'000);
  EXPECT_TRUE(holds.empty());
  port.wait_until_us(150'000);  // the hold fired inside this tick: handled at its end
  ASSERT_EQ(holds.size(), 1u);
  EXPECT_EQ(holds[0].first, "first");
  EXPECT_DOUBLE_EQ(holds[0].second, 0.15);
  port.probe(control::ProbeEvent::ActionStarted, 1, route::Action::GoAhead, true);
  port.probe(control::ProbeEvent::ActionEnded, 1, route::Action::GoAhead, true);
  port.wait_until_us(200'000);
  EXPECT_EQ(holds.size(), 1u);
  port.probe(control::ProbeEvent::ActionStarted, 2, route::Action::TurnLeft, true);
  port.wait_until_us(250'000);
  ASSERT_EQ(holds.size(), 2u);
  EXPECT_EQ(holds[1].first, "second");
}

}  // namespace
}  // namespace rig::sim
