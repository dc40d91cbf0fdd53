// robot: the simulated robot body and its real world as a process of its own, serving the
// control host's hardware port (control_host/port_wire.hpp) and the world control socket
// (world_control.hpp). It runs in real time, optionally scaled; the truth log is written
// when it stops (SIGTERM/SIGINT).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string_view>
#include <string>
#include <vector>

#include "firmware_sim/port_server.hpp"
#include "firmware_sim/sim.hpp"
#include "firmware_sim/world_control.hpp"
#include "route/route_map.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(std::FILE* to) {
  std::fputs(
      "usage: robot --map FILE --start X,Y,D [options]\n"
      "  The simulated robot (differential drive, camera) on the real world painted from\n"
      "  the map, served to a control host process (control_host serve --robot NAME).\n"
      "  Runs until SIGTERM/SIGINT, then writes the truth log.\n"
      "options:\n"
      "  --name NAME        hardware port name (default rig): socket @rig-port-NAME\n"
      "  --world NAME       world control socket name (default rig-world), for tools/world\n"
      "  --overlay FILE     truth overlay (firmware_sim/world.hpp grammar)\n"
      "  --block X,Y        an obstacle on cell (X,Y) (repeatable)\n"
      "  --seed N           noise seed (default 1)\n"
      "  --time-scale S     sim seconds per wall second (default 1; >1 is faster); 0 =\n"
      "                     lockstep: the sim clock moves only when the control host\n"
      "                     waits for its next tick (as fast as the hosts go, no overruns)\n"
      "  --truth-log FILE   write the truth log here on exit\n"
      "  --frames DIR       dump every camera frame as PNG\n"
      "  --event WHEN:WHAT  a world edit or a hold keyed to the simulation (repeatable):\n"
      "                     WHEN sim=T | enter=X,Y[*N] | action=N; WHAT block:X,Y |\n"
      "                     unblock:X,Y | hold:NAME (the tick waits for `release NAME`\n"
      "                     on the world socket; see firmware_sim/sim_events.hpp)\n"
      "  --event-log FILE   append a line per hold as it happens ('hold NAME t=T') and\n"
      "                     every fired or unfired event at exit\n",
      to);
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
    while (held_ && g_stop == 0) control_.wait_and_poll(sim_.world(), 100);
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

bool parse_cell(const std::string& t, int& x, int& y) {
  char c;
  return std::sscanf(t.c_str(), "%d,%d%c", &x, &y, &c) == 2 && x >= 0 && y >= 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_path, name = "rig", world_name = "rig-world", overlay, truth_log, frames;
  std::string start_text;
  std::vector<std::string> blocks;
  std::vector<rig::sim::SimEvent> events;
  std::string event_log;
  std::uint64_t seed = 1;
  double time_scale = 1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "robot: %s needs a value (see --help)\n", what);
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") { usage(stdout); return 0; }
    else if (a == "--map") map_path = value("--map");
    else if (a == "--start") start_text = value("--start");
    else if (a == "--name") name = value("--name");
    else if (a == "--world") world_name = value("--world");
    else if (a == "--overlay") overlay = value("--overlay");
    else if (a == "--block") blocks.push_back(value("--block"));
    else if (a == "--seed") seed = std::strtoull(value("--seed").c_str(), nullptr, 10);
    else if (a == "--time-scale") {
      time_scale = std::atof(value("--time-scale").c_str());
      if (!(time_scale >= 0.0)) { std::fputs("robot: --time-scale must be >= 0\n", stderr); return 1; }
    }
    else if (a == "--truth-log") truth_log = value("--truth-log");
    else if (a == "--frames") frames = value("--frames");
    else if (a == "--event") {
      auto parsed = rig::sim::parse_sim_event(value("--event"));
      if (auto* err = std::get_if<std::string>(&parsed)) {
        std::fprintf(stderr, "robot: --event %s\n", err->c_str());
        return 1;
      }
      events.push_back(std::get<rig::sim::SimEvent>(std::move(parsed)));
    }
    else if (a == "--event-log") event_log = value("--event-log");
    else { std::fprintf(stderr, "robot: unknown option '%s' (see --help)\n", a.c_str()); return 1; }
  }
  if (map_path.empty() || start_text.empty()) {
    std::fputs("robot: --map and --start are required (see --help)\n", stderr);
    return 1;
  }
  auto start = rig::route::parse_state(start_text);
  if (!start) {
    std::fprintf(stderr, "robot: --start '%s' is not X,Y,D (e.g. 3,3,S)\n", start_text.c_str());
    return 1;
  }
  auto loaded = rig::route::RouteMap::load(map_path);
  if (auto* e = std::get_if<rig::route::MapError>(&loaded)) {
    std::fprintf(stderr, "robot: %s\n", e->to_string().c_str());
    return 1;
  }
  rig::sim::World world(std::get<rig::route::RouteMap>(std::move(loaded)));
  if (!overlay.empty()) {
    auto r = world.load_overlay(overlay);
    if (!r.ok) { std::fprintf(stderr, "robot: %s\n", r.message.c_str()); return 1; }
  }
  for (const auto& b : blocks) {
    int x, y;
    if (!parse_cell(b, x, y)) {
      std::fprintf(stderr, "robot: --block '%s' is not X,Y\n", b.c_str());
      return 1;
    }
    auto r = world.apply("block " + std::to_string(x) + " " + std::to_string(y));
    if (!r.ok) { std::fprintf(stderr, "robot: --block %s: %s\n", b.c_str(), r.message.c_str()); return 1; }
  }
  if (!world.model_map().is_route(start->cell())) {
    std::fprintf(stderr, "robot: --start %s is not on a route of %s\n", start_text.c_str(), map_path.c_str());
    return 1;
  }

  rig::sim::SimConfig config;
  config.seed = seed;
  rig::sim::Sim sim(std::move(world), config);
  sim.place_robot(*start);
  if (!frames.empty()) sim.set_frame_dump_dir(frames);
  std::string error;
  auto control = rig::sim::WorldControlServer::open(world_name, &error);
  if (!control) { std::fprintf(stderr, "robot: world socket: %s\n", error.c_str()); return 1; }
  sim.attach_control(&*control);
  for (auto& e : events) sim.events().add(std::move(e));
  rig::sim::SimHardwarePort port(sim, time_scale);
  HoldGate gate{sim, *control, event_log};
  port.set_hold_handler([&gate](const std::string& hold) { gate.hold(hold); });
  auto server = rig::sim::PortServer::open(name, port, time_scale <= 0.0, &error);
  if (!server) { std::fprintf(stderr, "robot: %s\n", error.c_str()); return 1; }

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::fprintf(stderr, "robot: %s at %s, port @rig-port-%s, world @%s, time x%.2f (0 = lockstep)\n",
               map_path.c_str(), rig::route::to_string(*start).c_str(), name.c_str(),
               world_name.c_str(), time_scale);
  server->serve([] { return g_stop != 0; });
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
    return 1;
  }
  return 0;
}
