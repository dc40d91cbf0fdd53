// robot: the simulated robot body and its real world as a process of its own, serving the
// control host's hardware port (control_host/port_wire.hpp) and the world control socket
// (world_control.hpp). It runs in real time, optionally scaled; the truth log is written
// when it stops (SIGTERM/SIGINT).
#include <csignal>
#include <cstdio>
#include <cstdlib>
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
      "  --frames DIR       dump every camera frame as PNG\n",
      to);
}

bool parse_cell(const std::string& t, int& x, int& y) {
  char c;
  return std::sscanf(t.c_str(), "%d,%d%c", &x, &y, &c) == 2 && x >= 0 && y >= 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_path, name = "rig", world_name = "rig-world", overlay, truth_log, frames;
  std::string start_text;
  std::vector<std::string> blocks;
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
  rig::sim::SimHardwarePort port(sim, time_scale);
  auto server = rig::sim::PortServer::open(name, port, &error);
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
  if (!truth_log.empty() && !sim.write_truth_log(truth_log, &error)) {
    std::fprintf(stderr, "robot: truth log: %s\n", error.c_str());
    return 1;
  }
  return 0;
}
