#include "control_host/simulated_robot.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>

#include "control_host/line_vision.hpp"

namespace rig::control {

const char* const kRobotOptionsUsage =
    "  --map FILE         the route map (maps/*.map); required\n"
    "  --start X,Y,D      the robot's present state, D one of N,E,S,W; required\n"
    "  --block X,Y        an obstacle stands on route cell (X,Y) (repeatable)\n"
    "  --vanish X,Y       the line of cell (X,Y) has vanished (repeatable)\n"
    "  --overlay FILE     truth overlay (commands as in firmware_sim/world.hpp)\n"
    "  --seed N           noise seed (default 1)\n"
    "  --frames DIR       write every camera frame as DIR/frame_NNNNNN.png\n"
    "  --trace FILE       write the simulator's truth log (true pose per tick, actions)\n"
    "  --world-socket NAME  accept live world edits on @NAME (tool: world --name NAME)\n"
    "  --realtime SCALE   run against the clock, sim time SCALE x wall time (default: lockstep)\n"
    "  --camera WxH       camera resolution (default 64x48, at most 160x120)\n"
    "  --no-noise         no odometry or camera noise\n"
    "  --line-width M     painted line width [m] (default 0.05; the executive is told too)\n"
    "  --contrast G       line minus floor grey level, 1..185 (default 130)\n"
    "  --blur S           camera motion blur over an S-second exposure (default 0: none)\n";

namespace {

bool parse_cell(const std::string& text, route::Cell& c) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) return false;
  const char* b = text.data();
  auto r1 = std::from_chars(b, b + comma, c.x);
  auto r2 = std::from_chars(b + comma + 1, b + text.size(), c.y);
  return r1.ec == std::errc() && r1.ptr == b + comma && r2.ec == std::errc() &&
         r2.ptr == b + text.size();
}

}  // namespace

OptionParse parse_robot_option(const std::vector<std::string>& args, std::size_t& i, RobotOptions& o,
                               std::string* error) {
  const std::string& a = args[i];
  auto fail = [&](std::string m) {
    if (error) *error = std::move(m);
    return OptionParse::Error;
  };
  if (a == "--no-noise") {
    o.noise = false;
    return OptionParse::Consumed;
  }
  const bool mine = a == "--map" || a == "--start" || a == "--block" || a == "--vanish" ||
                    a == "--overlay" || a == "--seed" || a == "--frames" || a == "--trace" ||
                    a == "--world-socket" || a == "--realtime" || a == "--camera" ||
                    a == "--line-width" || a == "--contrast" || a == "--blur";
  if (!mine) return OptionParse::NotMine;
  if (i + 1 >= args.size()) return fail("option " + a + " needs a value");
  const std::string& v = args[++i];
  if (a == "--map") {
    o.map_path = v;
  } else if (a == "--start") {
    const auto s = route::parse_state(v);
    if (!s) return fail("--start '" + v + "': expected X,Y,D with D one of N,E,S,W");
    o.start = *s;
    o.have_start = true;
  } else if (a == "--block" || a == "--vanish") {
    route::Cell c;
    if (!parse_cell(v, c)) return fail(a + " '" + v + "': expected X,Y");
    (a == "--block" ? o.blocks : o.vanished).push_back(c);
  } else if (a == "--overlay") {
    o.overlay_path = v;
  } else if (a == "--seed") {
    auto r = std::from_chars(v.data(), v.data() + v.size(), o.seed);
    if (r.ec != std::errc() || r.ptr != v.data() + v.size())
      return fail("--seed '" + v + "': expected an unsigned integer");
  } else if (a == "--frames") {
    o.frames_dir = v;
  } else if (a == "--trace") {
    o.trace_path = v;
  } else if (a == "--world-socket") {
    o.world_socket = v;
  } else if (a == "--realtime") {
    double d = 0;
    auto r = std::from_chars(v.data(), v.data() + v.size(), d);
    if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !(d > 0) || !std::isfinite(d))
      return fail("--realtime '" + v + "': expected a positive number");
    o.time_scale = d;
  } else if (a == "--line-width" || a == "--blur") {
    double d = 0;
    auto r = std::from_chars(v.data(), v.data() + v.size(), d);
    const bool width = a == "--line-width";
    if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(d) || d > 0.2 ||
        (width ? d <= 0 : d < 0))
      return fail(a + " '" + v + "': " +
                  (width ? "expected a width in (0, 0.2] m" : "expected an exposure in [0, 0.2] s"));
    (a == "--line-width" ? o.line_width_m : o.exposure_s) = d;
  } else if (a == "--contrast") {
    int g = 0;
    auto r = std::from_chars(v.data(), v.data() + v.size(), g);
    if (r.ec != std::errc() || r.ptr != v.data() + v.size() || g < 1 || g > 185)
      return fail("--contrast '" + v + "': expected an integer 1..185");
    o.contrast_grey = g;
  } else if (a == "--camera") {
    const auto x = v.find('x');
    int w = 0, h = 0;
    if (x == std::string::npos || std::from_chars(v.data(), v.data() + x, w).ptr != v.data() + x ||
        std::from_chars(v.data() + x + 1, v.data() + v.size(), h).ptr != v.data() + v.size() ||
        w < 16 || h < 12 || w > kMaxFrameWidth || h > kMaxFrameHeight)
      return fail("--camera '" + v + "': expected WxH between 16x12 and 160x120");
    o.camera_width = w;
    o.camera_height = h;
  }
  return OptionParse::Consumed;
}

std::unique_ptr<SimulatedRobot> make_simulated_robot(const RobotOptions& o, std::string* error) {
  auto fail = [&](std::string m) {
    if (error) *error = std::move(m);
    return nullptr;
  };
  if (o.map_path.empty()) return fail("missing --map FILE");
  if (!o.have_start) return fail("missing --start X,Y,D");
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return fail(e->to_string());
  auto robot = std::make_unique<SimulatedRobot>();
  robot->map = std::move(std::get<route::RouteMap>(loaded));
  if (!robot->map.is_route(o.start.cell()))
    return fail("--start " + route::to_string(o.start) + " is not on a route of " + o.map_path);
  sim::WorldLook look;
  look.line_width_m = o.line_width_m;
  look.line_grey = static_cast<std::uint8_t>(look.floor_grey + o.contrast_grey);
  sim::World world(robot->map, look);
  if (!o.overlay_path.empty()) {
    const auto r = world.load_overlay(o.overlay_path);
    if (!r.ok) return fail(r.message);
  }
  for (const route::Cell c : o.blocks) {
    const auto r = world.apply("block " + std::to_string(c.x) + " " + std::to_string(c.y));
    if (!r.ok) return fail("--block: " + r.message);
  }
  for (const route::Cell c : o.vanished) {
    const auto r = world.apply("vanish " + std::to_string(c.x) + " " + std::to_string(c.y));
    if (!r.ok) return fail("--vanish: " + r.message);
  }
  if (!o.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.frames_dir, ec);
    if (ec) return fail("--frames " + o.frames_dir + ": " + ec.message());
  }
  sim::SimConfig cfg;
  cfg.seed = o.seed;
  cfg.drive.noise = o.noise;
  if (!o.noise) cfg.camera.noise_sigma_grey = 0.0;
  cfg.camera.geometry.width_px = o.camera_width;
  cfg.camera.geometry.height_px = o.camera_height;
  cfg.camera.exposure_s = o.exposure_s;
  robot->sim = std::make_unique<sim::Sim>(std::move(world), cfg);
  robot->sim->place_robot(o.start);
  robot->sim->set_frame_dump_dir(o.frames_dir);
  if (!o.world_socket.empty()) {
    std::string e;
    auto server = sim::WorldControlServer::open(o.world_socket, &e);
    if (!server) return fail(e);
    robot->control = std::make_unique<sim::WorldControlServer>(std::move(*server));
    robot->sim->attach_control(robot->control.get());
  }
  robot->port = std::make_unique<sim::SimHardwarePort>(*robot->sim, o.time_scale);
  return robot;
}

}  // namespace rig::control
