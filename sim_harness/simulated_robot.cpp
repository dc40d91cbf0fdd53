#include "sim_harness/simulated_robot.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>

#include "control_host/line_vision.hpp"
#include "route/route_cli.hpp"

namespace rig::control {

namespace {

struct CameraSize {
  int width = 0, height = 0;
};

// WxH, between 16x12 and the frame buffer's kMaxFrameWidth x kMaxFrameHeight.
cli::ValueForm<CameraSize> camera_form() {
  return {"WxH", "WxH between 16x12 and 160x120", [](const std::string& v) -> std::optional<CameraSize> {
            const auto x = v.find('x');
            CameraSize c;
            if (x == std::string::npos || std::from_chars(v.data(), v.data() + x, c.width).ptr != v.data() + x ||
                std::from_chars(v.data() + x + 1, v.data() + v.size(), c.height).ptr != v.data() + v.size() ||
                c.width < 16 || c.height < 12 || c.width > kMaxFrameWidth || c.height > kMaxFrameHeight)
              return std::nullopt;
            return c;
          }};
}

cli::ValueForm<double> finite_form(const std::string& placeholder, const std::string& expected,
                                   std::function<bool(double)> ok) {
  return cli::number_form<double>(placeholder, expected, [ok](double d) { return std::isfinite(d) && ok(d); });
}

}  // namespace

void add_robot_options(CLI::App& app, RobotOptions& o) {
  app.add_option("--map", o.map_path, "the route map (maps/*.map); required")->type_name("FILE")->required();
  auto state = route::state_form();
  state.convert = [convert = state.convert, &o](const std::string& t) {
    auto s = convert(t);
    o.have_start = s.has_value();
    return s;
  };
  cli::add_converted(app, "--start", o.start, state, "the robot's present state, D one of N,E,S,W; required")
      ->required();
  cli::add_repeated(app, "--block", o.blocks, route::cell_form(), "an obstacle stands on route cell (X,Y) (repeatable)");
  cli::add_repeated(app, "--vanish", o.vanished, route::cell_form(), "the line of cell (X,Y) has vanished (repeatable)");
  app.add_option("--overlay", o.overlay_path, "truth overlay (commands as in firmware_sim/world.hpp)")
      ->type_name("FILE");
  cli::add_converted(app, "--seed", o.seed, cli::number_form<std::uint64_t>("N", "an unsigned integer"),
                     "noise seed (default 1)");
  app.add_option("--frames", o.frames_dir, "write every camera frame as DIR/frame_NNNNNN.png")->type_name("DIR");
  app.add_option("--trace", o.trace_path, "write the simulator's truth log (true pose per tick, actions)")
      ->type_name("FILE");
  app.add_option("--world-socket", o.world_socket, "accept live world edits on @NAME (tool: world --name NAME)")
      ->type_name("NAME");
  cli::add_converted(app, "--realtime", o.time_scale,
                     finite_form("SCALE", "a positive number", [](double d) { return d > 0; }),
                     "run against the clock, sim time SCALE x wall time (default: lockstep)");
  app.add_option("--camera", [&o](const CLI::results_t& words) {
    const auto size = cli::convert_or_throw(camera_form(), "--camera", words.back());
    o.camera_width = size.width;
    o.camera_height = size.height;
    return true;
  }, "camera resolution (default 64x48, at most 160x120)")->type_name("WxH")->type_size(1)->expected(1);
  app.add_flag_callback("--no-noise", [&o] { o.noise = false; }, "no odometry or camera noise");
  cli::add_converted(app, "--line-width", o.line_width_m,
                     finite_form("M", "a width in (0, 0.2] m", [](double d) { return d > 0 && d <= 0.2; }),
                     "painted line width [m] (default 0.05; the executive is told too)");
  cli::add_converted(app, "--contrast", o.contrast_grey,
                     cli::number_form<int>("G", "an integer 1..185", [](int g) { return g >= 1 && g <= 185; }),
                     "line minus floor grey level, 1..185 (default 130)");
  cli::add_converted(app, "--blur", o.exposure_s,
                     finite_form("S", "an exposure in [0, 0.2] s", [](double d) { return d >= 0 && d <= 0.2; }),
                     "camera motion blur over an S-second exposure (default 0: none)");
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
