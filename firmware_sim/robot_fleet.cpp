#include "firmware_sim/robot_fleet.hpp"

#include <csignal>
#include <cstdio>
#include <optional>
#include <thread>

#include "firmware_sim/port_server.hpp"
#include "firmware_sim/truth_file.hpp"
#include "firmware_sim/world_control.hpp"

namespace rig::sim {
namespace {

// Every robot's truth file (robot --pose-file with --robot: FILE.NAME each).
struct FleetTruthFiles {
  std::vector<TruthFilePublisher> files;
  FleetTruthFiles(const FleetSim& fleet, const std::string& pose_file) {
    for (std::size_t i = 0; i < fleet.size(); ++i) files.emplace_back(pose_file.empty() ? "" : pose_file + "." + fleet.name(i));
  }
  void write(FleetSim& fleet, bool now) {
    for (std::size_t i = 0; i < files.size(); ++i) now ? files[i].write(fleet.sim(i)) : files[i].maybe_write(fleet.sim(i));
  }
};

// The world socket, polled on a thread of its own: every edit goes to all robots' worlds
// under the fleet's lock, between ticks; so are the truth files written.
// `release NAME` lets a hold go (FleetLockstep::release); anything else is a world edit.
void serve_world(WorldControlServer& control, FleetLockstep& clock, FleetTruthFiles& truth,
                 const volatile std::sig_atomic_t& stop) {
  control.set_intercept([&clock](std::string_view command) {
    if (command.starts_with("release ")) return std::optional(clock.release(command.substr(8)));
    return std::optional(clock.locked([&](FleetSim& fleet) { return fleet.apply(command); }));
  });
  World unused(route::RouteMap(1, 1));  // every command is intercepted
  while (stop == 0) {
    control.wait_and_poll(unused, 100);
    clock.locked([&truth](FleetSim& fleet) { truth.write(fleet, false); });
  }
}

// Logs text on stderr (after "robot: ") and appends it to the event log at `path`.
void append_to(const std::string& path, const std::string& text) {
  std::fprintf(stderr, "robot: %s", text.c_str());
  if (path.empty()) return;
  if (std::FILE* f = std::fopen(path.c_str(), "a")) {
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
}

// Each robot's events into its own schedule; each hold logged as it freezes the clock, the
// truth files written where the clock stands still.
void schedule_events(FleetSim& fleet, FleetLockstep& clock, FleetTruthFiles& truth, const FleetRunOptions& o) {
  for (const FleetEvent& e : o.events) fleet.sim(e.robot).events().add(e.event);
  clock.set_hold_handler([&fleet, &truth, path = o.event_log](std::size_t robot, const std::string& hold, double t_s) {
    truth.write(fleet, true);  // (under the clock's lock)
    char line[160];
    std::snprintf(line, sizeof line, "hold %s t=%.3f robot=%s\n", hold.c_str(), t_s, fleet.name(robot).c_str());
    append_to(path, line);
  });
}

// At exit: what fired per robot, and what never did (a scenario whose moment never came).
void log_schedules(FleetSim& fleet, const std::string& path) {
  std::string text;
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    for (const auto& f : fleet.sim(i).events().fired_log()) text += "fired " + fleet.name(i) + ": " + f + "\n";
    if (!fleet.sim(i).events().all_fired()) text += "unfired events remain (" + fleet.name(i) + ")\n";
  }
  append_to(path, text);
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
  FleetTruthFiles truth(fleet, o.pose_file);
  schedule_events(fleet, clock, truth, o);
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
  serve_world(*control, clock, truth, stop);
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < fleet.size(); ++i)
    std::fprintf(stderr, "robot %s: stopped at sim time %.2f s; %llu connections, %llu requests\n",
                 fleet.name(i).c_str(), fleet.sim(i).time_s(),
                 static_cast<unsigned long long>(servers[i].stats().connections),
                 static_cast<unsigned long long>(servers[i].stats().requests));
  log_schedules(fleet, o.event_log);
  if (!o.truth_log.empty() && !write_fleet_truth_logs(fleet, o.truth_log, &error)) {
    std::fprintf(stderr, "robot: truth log: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace rig::sim
