// robot: the simulated robot body and its real world as a process of its own, serving the
// control host's hardware port (hal/port_wire.hpp) and the world control socket
// (world_control.hpp). It runs in real time, optionally scaled; the truth log is written
// when it stops (SIGTERM/SIGINT).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string_view>
#include <string>
#include <vector>

#include "firmware_sim/port_server.hpp"
#include "firmware_sim/robot_fleet.hpp"
#include "firmware_sim/sim.hpp"
#include "firmware_sim/truth_file.hpp"
#include "firmware_sim/world_control.hpp"
#include "route/route_cli.hpp"
#include "route/route_map.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace {

const char* const kDescription =
    "usage: robot --map FILE --start X,Y,D [options]\n"
    "       robot --map FILE --robot NAME:X,Y,D --robot NAME:X,Y,D ... [options]\n"
    "  The simulated robot (differential drive, camera) on the real world painted from\n"
    "  the map, served to a control host process (control_host serve --robot NAME).\n"
    "  Runs until SIGTERM/SIGINT, then writes the truth log.\n"
    "  With --robot (repeated): several bodies in one world, each on its own port\n"
    "  @rig-port-NAME, lockstep, one truth log per robot (--truth-log out/truth.log\n"
    "  writes out/truth.NAME.log); see firmware_sim/fleet.hpp.\n";
constexpr int kBadUsage = rig::code(rig::ExitStatus::BadInput);

struct RobotOptions {
  std::string map_path, name = "rig", world_name = "rig-world", overlay, truth_log, frames, event_log, pose_file;
  std::optional<rig::route::State> start;
  std::vector<rig::route::Cell> blocks;
  std::vector<rig::sim::SimEvent> events;
  std::vector<rig::sim::FleetRobot> fleet;
  std::vector<std::pair<std::string, rig::sim::SimEvent>> fleet_events;  // robot name, its event
  std::uint64_t seed = 1;
  double time_scale = 1.0;
};

rig::cli::ValueForm<rig::sim::SimEvent> event_form() {
  return {"WHEN:WHAT", "WHEN:WHAT", [](const std::string& text) {
            auto parsed = rig::sim::parse_sim_event(text);
            if (auto* err = std::get_if<std::string>(&parsed)) throw CLI::ValidationError("--event " + *err);
            return std::optional(std::get<rig::sim::SimEvent>(std::move(parsed)));
          }};
}

rig::cli::ValueForm<rig::sim::FleetRobot> fleet_robot_form() {
  return {"NAME:X,Y,D", "NAME:X,Y,D", [](const std::string& text) {
            const auto colon = text.find(':');
            const std::string name = text.substr(0, colon);
            const bool name_ok = colon != std::string::npos && !name.empty() &&
                                 name.find_first_of(" /\t") == std::string::npos;
            auto state = name_ok ? rig::route::parse_state(text.substr(colon + 1)) : std::nullopt;
            if (!state) throw CLI::ValidationError("--robot '" + text + "': expected NAME:X,Y,D, e.g. a:3,3,S");
            return std::optional(rig::sim::FleetRobot{name, *state});
          }};
}

rig::cli::ValueForm<std::pair<std::string, rig::sim::SimEvent>> fleet_event_form() {
  return {"NAME:WHEN:WHAT", "NAME:WHEN:WHAT", [](const std::string& text) {
            const auto colon = text.find(':');
            if (colon == std::string::npos || colon == 0)
              throw CLI::ValidationError("--robot-event '" + text + "': expected NAME:WHEN:WHAT, e.g. b:enter=9,9:hold:x");
            auto parsed = rig::sim::parse_sim_event(text.substr(colon + 1));
            if (auto* err = std::get_if<std::string>(&parsed)) throw CLI::ValidationError("--robot-event " + *err);
            return std::optional(std::pair{text.substr(0, colon), std::get<rig::sim::SimEvent>(std::move(parsed))});
          }};
}

void add_options(CLI::App& app, RobotOptions& o) {
  rig::cli::configure(app, kDescription,
                      rig::exit_status_footer({{rig::ExitStatus::Ok, "stopped by SIGTERM/SIGINT"},
                                               {rig::ExitStatus::BadInput,
                                                "bad input, a socket taken or the truth log not written"}}));
  app.add_option("--map", o.map_path, "the route map (maps/*.map)")->type_name("FILE")->required();
  rig::cli::add_converted(app, "--start", o.start, rig::route::state_form(), "the robot's state at the start, e.g. 3,3,S");
  rig::cli::add_repeated(app, "--robot", o.fleet, fleet_robot_form(),
                         "one robot of several in one world, e.g. a:3,3,S (repeatable;\n"
                         "instead of --start and --name; lockstep only)");
  app.add_option("--name", o.name, "hardware port name (default rig): socket @rig-port-NAME")->type_name("NAME");
  app.add_option("--world", o.world_name, "world control socket name (default rig-world), for tools/world")
      ->type_name("NAME");
  app.add_option("--overlay", o.overlay, "truth overlay (firmware_sim/world.hpp grammar)")->type_name("FILE");
  rig::cli::add_repeated(app, "--block", o.blocks, rig::route::cell_form(), "an obstacle on cell (X,Y) (repeatable)");
  rig::cli::add_converted(app, "--seed", o.seed, rig::cli::number_form<std::uint64_t>("N", "an unsigned integer"),
                          "noise seed (default 1)");
  rig::cli::add_converted(app, "--time-scale", o.time_scale,
                          rig::cli::number_form<double>("S", "sim seconds per wall second >= 0",
                                                        [](double s) { return s >= 0 && std::isfinite(s); }),
                          "sim seconds per wall second (default 1; >1 is faster); 0 =\n"
                          "lockstep: the sim clock moves only when the control host\n"
                          "waits for its next tick (as fast as the hosts go, no overruns)");
  app.add_option("--truth-log", o.truth_log, "write the truth log here on exit")->type_name("FILE");
  app.add_option("--pose-file", o.pose_file,
                 "offer the truth live: rewrite FILE every 100 ms of wall time, by rename (never\n"
                 "torn): line 1 the true pose ('t_s x_m y_m theta_rad pose', the truth log's form),\n"
                 "then the real world's edits ('world REVISION', 'world obstacle X Y SIDE', ...);\n"
                 "with --robot one file a robot, FILE.NAME")
      ->type_name("FILE");
  app.add_option("--frames", o.frames, "dump every camera frame as PNG")->type_name("DIR");
  rig::cli::add_repeated(app, "--event", o.events, event_form(),
                         "a world edit or a hold keyed to the simulation (repeatable):\n"
                         "WHEN sim=T | enter=X,Y[*N] | action=N; WHAT block:X,Y |\n"
                         "unblock:X,Y | hold:NAME (the tick waits for `release NAME`\n"
                         "on the world socket; see firmware_sim/sim_events.hpp)");
  rig::cli::add_repeated(app, "--robot-event", o.fleet_events, fleet_event_form(),
                         "with --robot: an --event of robot NAME, keyed to its body and\n"
                         "actions (repeatable); a hold freezes every body's clock");
  app.add_option("--event-log", o.event_log,
                 "append a line per hold as it happens ('hold NAME t=T') and\n"
                 "every fired or unfired event at exit")
      ->type_name("FILE");
}

// Holds the simulation at a hold event until `release NAME` arrives on the world socket
// (or the robot is told to stop). The harness (tools/demo) reads the event log, does what
// the hold stands for, then releases it.
class HoldGate {
 public:
  HoldGate(rig::sim::Sim& sim, rig::sim::WorldControlServer& control, std::string log_path)
      : sim_(sim), control_(control), log_path_(std::move(log_path)) {
    control_.set_intercept([this](std::string_view command) { return intercept(command); });
  }

  void hold(const std::string& name) {
    held_ = name;
    char line[128];
    std::snprintf(line, sizeof line, "hold %s t=%.3f\n", name.c_str(), sim_.time_s());
    std::fprintf(stderr, "robot: %s", line);
    append(line);
    while (held_ && !rig::util::stop_requested()) control_.wait_and_poll(sim_.world(), 100);
  }

  // At exit: what fired, and what never did (a scenario whose moment never came).
  void log_schedule() {
    std::string text;
    for (const auto& f : sim_.events().fired_log()) text += "fired " + f + "\n";
    if (!sim_.events().all_fired()) text += "unfired events remain\n";
    std::fputs(text.c_str(), stderr);
    append(text);
  }

 private:
  std::optional<rig::sim::CommandResult> intercept(std::string_view command) {
    if (!command.starts_with("release")) return std::nullopt;
    const std::string_view name = command.substr(std::min<std::size_t>(command.size(), 8));
    if (!held_) return rig::sim::CommandResult{false, "nothing is held"};
    if (name != *held_) return rig::sim::CommandResult{false, "the hold is '" + *held_ + "'"};
    held_.reset();
    return rig::sim::CommandResult{true, ""};
  }
  void append(const std::string& text) {
    if (log_path_.empty()) return;
    if (std::FILE* f = std::fopen(log_path_.c_str(), "a")) {
      std::fputs(text.c_str(), f);
      std::fclose(f);
    }
  }
  rig::sim::Sim& sim_;
  rig::sim::WorldControlServer& control_;
  std::string log_path_;
  std::optional<std::string> held_;
};

std::size_t fleet_index(const RobotOptions& o, const std::string& robot) {
  std::size_t i = 0;
  while (i < o.fleet.size() && o.fleet[i].name != robot) ++i;
  return i;
}

// Why a fleet command line cannot run, naming the option; nullopt when it can.
std::optional<std::string> fleet_usage_error(const CLI::App& app, const RobotOptions& o, const rig::sim::World& world) {
  for (const char* single : {"--start", "--name", "--event", "--frames"})
    if (app.count(single) > 0) return std::string(single) + " is for one robot; not with --robot";
  if (o.time_scale != 0.0 && app.count("--time-scale") > 0)
    return std::string("--time-scale: several robots run in lockstep only (0)");
  for (std::size_t i = 0; i < o.fleet.size(); ++i) {
    const auto& r = o.fleet[i];
    if (!world.model_map().is_route(r.start.cell()))
      return "--robot " + r.name + ": start " + rig::route::to_string(r.start) + " is not on a route of " + o.map_path;
    for (std::size_t j = 0; j < i; ++j) {
      if (o.fleet[j].name == r.name) return "--robot " + r.name + ": the name is given twice";
      if (o.fleet[j].start.cell() == r.start.cell())
        return "--robot " + r.name + ": starts on the cell of robot " + o.fleet[j].name;
    }
  }
  for (const auto& [robot, event] : o.fleet_events)
    if (fleet_index(o, robot) == o.fleet.size()) return "--robot-event " + robot + ": no --robot of that name";
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  RobotOptions o;
  CLI::App app{"", "robot"};
  add_options(app, o);
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  auto& [map_path, name, world_name, overlay, truth_log, frames, event_log, pose_file, start, blocks, events, fleet,
               fleet_events, seed, time_scale] = o;
  auto loaded = rig::route::RouteMap::load(map_path);
  if (auto* e = std::get_if<rig::route::MapError>(&loaded)) {
    std::fprintf(stderr, "robot: %s\n", e->to_string().c_str());
    return kBadUsage;
  }
  rig::sim::World world(std::get<rig::route::RouteMap>(std::move(loaded)));
  if (!overlay.empty()) {
    auto r = world.load_overlay(overlay);
    if (!r.ok) { std::fprintf(stderr, "robot: %s\n", r.message.c_str()); return kBadUsage; }
  }
  for (const auto& b : blocks) {
    auto r = world.apply("block " + std::to_string(b.x) + " " + std::to_string(b.y));
    if (!r.ok) {
      std::fprintf(stderr, "robot: --block %d,%d: %s\n", b.x, b.y, r.message.c_str());
      return kBadUsage;
    }
  }
  if (!fleet.empty()) {
    if (const auto bad = fleet_usage_error(app, o, world)) {
      std::fprintf(stderr, "robot: %s\n", bad->c_str());
      return kBadUsage;
    }
    rig::util::catch_stop_signals();
    std::vector<rig::sim::FleetEvent> robot_events;
    for (auto& [robot, event] : o.fleet_events) robot_events.push_back({fleet_index(o, robot), std::move(event)});
    return rig::sim::run_fleet(std::move(world),
                               {fleet, std::move(robot_events), event_log, world_name, truth_log, seed, pose_file}, rig::util::stop_flag());
  }
  if (!fleet_events.empty()) {
    std::fprintf(stderr, "robot: --robot-event is for several robots (--robot); one robot takes --event\n");
    return kBadUsage;
  }
  if (!start) {
    std::fprintf(stderr, "robot: --start is required (or --robot NAME:X,Y,D for several robots)\n");
    return kBadUsage;
  }
  if (!world.model_map().is_route(start->cell())) {
    std::fprintf(stderr, "robot: --start %s is not on a route of %s\n", rig::route::to_string(*start).c_str(),
                 map_path.c_str());
    return kBadUsage;
  }

  rig::sim::SimConfig config;
  config.seed = seed;
  rig::sim::Sim sim(std::move(world), config);
  sim.place_robot(*start);
  if (!frames.empty()) sim.set_frame_dump_dir(frames);
  std::string error;
  auto control = rig::sim::WorldControlServer::open(world_name, &error);
  if (!control) { std::fprintf(stderr, "robot: world socket: %s\n", error.c_str()); return kBadUsage; }
  sim.attach_control(&*control);
  for (auto& e : events) sim.events().add(std::move(e));
  rig::sim::SimHardwarePort port(sim, time_scale);
  HoldGate gate{sim, *control, event_log};
  rig::sim::TruthFilePublisher pose(pose_file);
  port.set_hold_handler([&gate, &pose, &sim](const std::string& hold) {
    pose.write(sim);
    gate.hold(hold);
  });
  auto server = rig::sim::PortServer::open(name, port, time_scale <= 0.0, &error);
  if (!server) { std::fprintf(stderr, "robot: %s\n", error.c_str()); return kBadUsage; }

  rig::util::catch_stop_signals();
  std::fprintf(stderr, "robot: %s at %s, port @rig-port-%s, world @%s, time x%.2f (0 = lockstep)\n",
               map_path.c_str(), rig::route::to_string(*start).c_str(), name.c_str(),
               world_name.c_str(), time_scale);
  server->serve([&] {
    pose.maybe_write(sim);
    return rig::util::stop_requested();
  });
  const auto& st = server->stats();
  std::fprintf(stderr, "robot: stopped at sim time %.2f s; %llu connections, %llu requests, %llu bad\n",
               sim.time_s(), static_cast<unsigned long long>(st.connections),
               static_cast<unsigned long long>(st.requests),
               static_cast<unsigned long long>(st.bad_requests));
  // Where the robot's wall time went (tools/demo puts this line in its report).
  const rig::sim::SimTiming& tm = sim.timing();
  std::fprintf(stderr,
               "robot: timing: %.2f requests per tick (%llu ticks as Step); answering %.2f s (physics "
               "%.2f s, render %.2f s over %llu ticks), waiting for the control host %.2f s\n",
               st.waits + st.steps ? static_cast<double>(st.requests) / static_cast<double>(st.waits + st.steps) : 0.0,
               static_cast<unsigned long long>(st.steps),
               st.answer_us * 1e-6, tm.physics_us * 1e-6, tm.render_us * 1e-6,
               static_cast<unsigned long long>(tm.advances), st.wait_us * 1e-6);
  gate.log_schedule();
  if (!truth_log.empty() && !sim.write_truth_log(truth_log, &error)) {
    std::fprintf(stderr, "robot: truth log: %s\n", error.c_str());
    return kBadUsage;
  }
  return rig::code(rig::ExitStatus::Ok);
}
