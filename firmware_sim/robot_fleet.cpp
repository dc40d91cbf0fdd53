#include "firmware_sim/robot_fleet.hpp"

#include <csignal>
#include <cstdio>
#include <optional>
#include <thread>

#include "firmware_sim/port_server.hpp"
#include "firmware_sim/world_control.hpp"

namespace rig::sim {
namespace {

// The world socket, polled on a thread of its own: every edit goes to all robots' worlds
// under the fleet's lock, between ticks.
void serve_world(WorldControlServer& control, FleetLockstep& clock, const volatile std::sig_atomic_t& stop) {
  control.set_intercept([&clock](std::string_view command) {
    return std::optional(clock.locked([&](FleetSim& fleet) { return fleet.apply(command); }));
  });
  World unused(route::RouteMap(1, 1));  // every command is intercepted
  while (stop == 0) control.wait_and_poll(unused, 100);
}

}  // namespace

std::optional<std::vector<PortServer>> open_fleet_ports(FleetSim& fleet, FleetLockstep& clock, std::string* error) {
  std::vector<PortServer> servers;
  servers.reserve(fleet.size());
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    std::string why;
    auto server = PortServer::open(fleet.name(i), clock.port(i), true, &why);
    if (!server) {
      if (error) *error = fleet.name(i) + ": " + why;
      return std::nullopt;
    }
    server->set_shared_clock(true);  // an idle robot must not hold the others (fleet.hpp)
    server->set_client_hook([&clock, i](bool connected) { clock.set_attached(i, connected); });
    servers.push_back(std::move(*server));
  }
  return servers;
}

int run_fleet(World world, const FleetRunOptions& o, const volatile std::sig_atomic_t& stop) {
  SimConfig config;
  config.seed = o.seed;
  FleetSim fleet(world, o.robots, config);
  FleetLockstep clock(fleet);
  std::string error;
  auto control = WorldControlServer::open(o.world_name, &error);
  if (!control) {
    std::fprintf(stderr, "robot: world socket: %s\n", error.c_str());
    return 1;
  }
  auto opened = open_fleet_ports(fleet, clock, &error);
  if (!opened) {
    std::fprintf(stderr, "robot %s\n", error.c_str());
    return 1;
  }
  std::vector<PortServer>& servers = *opened;
  for (std::size_t i = 0; i < fleet.size(); ++i)
    std::fprintf(stderr, "robot %s: at %s, port @rig-port-%s\n", fleet.name(i).c_str(),
                 route::to_string(o.robots[i].start).c_str(), fleet.name(i).c_str());
  std::fprintf(stderr, "robot: %zu robots in one world, world @%s, lockstep\n", fleet.size(),
               o.world_name.c_str());
  std::vector<std::thread> threads;
  for (auto& s : servers) threads.emplace_back([&s, &stop] { s.serve([&stop] { return stop != 0; }); });
  serve_world(*control, clock, stop);
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < fleet.size(); ++i)
    std::fprintf(stderr, "robot %s: stopped at sim time %.2f s; %llu connections, %llu requests\n",
                 fleet.name(i).c_str(), fleet.sim(i).time_s(),
                 static_cast<unsigned long long>(servers[i].stats().connections),
                 static_cast<unsigned long long>(servers[i].stats().requests));
  if (!o.truth_log.empty() && !write_fleet_truth_logs(fleet, o.truth_log, &error)) {
    std::fprintf(stderr, "robot: truth log: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace rig::sim
