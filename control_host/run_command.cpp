#include "control_host/run_command.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <ostream>
#include <sstream>

#include "control_host/executive.hpp"
#include "control_host/offline_action_source.hpp"
#include "firmware_sim/sim.hpp"
#include "route/route_map.hpp"

namespace rig::control {

const char* const kRunUsage =
    "usage: control_host run --map FILE --start X,Y,D --actions A[,A...] [options]\n"
    "  Executes the actions on the simulated robot and prints each outcome and the final\n"
    "  pose estimate. Actions: go-ahead, turn-left, turn-right, turn-around, stop.\n"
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
    "  --max-seconds S    give up after S simulated seconds (default 600)\n"
    "  exit status: 0 all actions succeeded, 3 an action failed (report printed), 1 bad input\n";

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

std::string dir_name(route::Dir d) { return std::string(1, route::dir_letter(d)); }

std::string cell_name(route::Cell c) {
  return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")";
}

}  // namespace

std::variant<RunOptions, std::string> parse_run_args(const std::vector<std::string>& args) {
  RunOptions o;
  bool have_map = false, have_start = false, have_actions = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::string& out) -> bool {
      if (i + 1 >= args.size()) return false;
      out = args[++i];
      return true;
    };
    std::string v;
    if (a == "--no-noise") { o.noise = false; continue; }
    const bool takes_value = a == "--map" || a == "--start" || a == "--actions" || a == "--block" ||
                             a == "--vanish" || a == "--overlay" || a == "--seed" || a == "--frames" ||
                             a == "--trace" || a == "--world-socket" || a == "--realtime" ||
                             a == "--camera" || a == "--max-seconds";
    if (!takes_value) return "unknown option '" + a + "' (see control_host run --help)";
    if (!value(v)) return "option " + a + " needs a value";
    if (a == "--map") { o.map_path = v; have_map = true; }
    else if (a == "--start") {
      const auto s = route::parse_state(v);
      if (!s) return "--start '" + v + "': expected X,Y,D with D one of N,E,S,W";
      o.start = *s;
      have_start = true;
    } else if (a == "--actions") {
      std::size_t pos = 0;
      while (pos <= v.size()) {
        std::size_t end = v.find(',', pos);
        if (end == std::string::npos) end = v.size();
        const std::string name = v.substr(pos, end - pos);
        const auto act = route::parse_action(name);
        if (!act) return "--actions: unknown action '" + name + "' (go-ahead, turn-left, turn-right, turn-around, stop)";
        o.actions.push_back(*act);
        pos = end + 1;
      }
      have_actions = true;
    } else if (a == "--block" || a == "--vanish") {
      route::Cell c;
      if (!parse_cell(v, c)) return a + " '" + v + "': expected X,Y";
      (a == "--block" ? o.blocks : o.vanished).push_back(c);
    } else if (a == "--overlay") o.overlay_path = v;
    else if (a == "--seed") {
      auto r = std::from_chars(v.data(), v.data() + v.size(), o.seed);
      if (r.ec != std::errc() || r.ptr != v.data() + v.size()) return "--seed '" + v + "': expected an unsigned integer";
    } else if (a == "--frames") o.frames_dir = v;
    else if (a == "--trace") o.trace_path = v;
    else if (a == "--world-socket") o.world_socket = v;
    else if (a == "--realtime" || a == "--max-seconds") {
      double d = 0;
      auto r = std::from_chars(v.data(), v.data() + v.size(), d);
      if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !(d > 0) || !std::isfinite(d))
        return a + " '" + v + "': expected a positive number";
      (a == "--realtime" ? o.time_scale : o.max_seconds) = d;
    } else if (a == "--camera") {
      const auto x = v.find('x');
      int w = 0, h = 0;
      if (x == std::string::npos ||
          std::from_chars(v.data(), v.data() + x, w).ptr != v.data() + x ||
          std::from_chars(v.data() + x + 1, v.data() + v.size(), h).ptr != v.data() + v.size() ||
          w < 16 || h < 12 || w > kMaxFrameWidth || h > kMaxFrameHeight)
        return "--camera '" + v + "': expected WxH between 16x12 and 160x120";
      o.camera_width = w;
      o.camera_height = h;
    }
  }
  if (!have_map) return "missing --map FILE";
  if (!have_start) return "missing --start X,Y,D";
  if (!have_actions) return "missing --actions A[,A...]";
  return o;
}

int run_offline(const RunOptions& o, std::ostream& out, std::ostream& err) {
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) {
    err << "control_host run: " << e->to_string() << "\n";
    return 1;
  }
  const route::RouteMap& map = std::get<route::RouteMap>(loaded);
  std::string error;
  auto source = OfflineActionSource::build(map, o.start, o.actions, &error);
  if (!source) {
    err << "control_host run: " << error << "\n";
    return 1;
  }
  sim::World world(map);
  if (!o.overlay_path.empty()) {
    const auto r = world.load_overlay(o.overlay_path);
    if (!r.ok) {
      err << "control_host run: " << r.message << "\n";
      return 1;
    }
  }
  for (const route::Cell c : o.blocks) {
    const auto r = world.apply("block " + std::to_string(c.x) + " " + std::to_string(c.y));
    if (!r.ok) { err << "control_host run: --block: " << r.message << "\n"; return 1; }
  }
  for (const route::Cell c : o.vanished) {
    const auto r = world.apply("vanish " + std::to_string(c.x) + " " + std::to_string(c.y));
    if (!r.ok) { err << "control_host run: --vanish: " << r.message << "\n"; return 1; }
  }
  if (!o.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.frames_dir, ec);
    if (ec) {
      err << "control_host run: --frames " << o.frames_dir << ": " << ec.message() << "\n";
      return 1;
    }
  }
  sim::SimConfig cfg;
  cfg.seed = o.seed;
  cfg.drive.noise = o.noise;
  if (!o.noise) cfg.camera.noise_sigma_grey = 0.0;
  cfg.camera.geometry.width_px = o.camera_width;
  cfg.camera.geometry.height_px = o.camera_height;
  sim::Sim sim(std::move(world), cfg);
  sim.place_robot(o.start);
  sim.set_frame_dump_dir(o.frames_dir);
  std::optional<sim::WorldControlServer> control;
  if (!o.world_socket.empty()) {
    control = sim::WorldControlServer::open(o.world_socket, &error);
    if (!control) {
      err << "control_host run: " << error << "\n";
      return 1;
    }
    sim.attach_control(&*control);
  }
  sim::SimHardwarePort port(sim, o.time_scale);
  auto frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  Executive exec(port, *source, std::span(frame.get(), kMaxFrameBytes));
  if (!exec.ready()) {
    err << "control_host run: " << exec.config_error() << "\n";
    return 1;
  }
  exec.set_present_state(o.start);
  const auto max_ticks = static_cast<std::uint64_t>(o.max_seconds * exec.config().tick_hz);
  exec.run(max_ticks);

  out << std::fixed << std::setprecision(2);
  bool failed = false;
  for (const ActionOutcome& a : source->outcomes()) {
    out << "action " << a.id << " " << route::action_name(a.action) << " " << route::to_string(a.from)
        << " -> " << route::to_string(a.to) << ": ";
    if (a.report.ok) {
      out << "ok\n";
    } else {
      failed = true;
      out << "FAILED " << route::fail_reason_name(a.report.reason) << "; last decision point "
          << cell_name(a.report.last_decision_point) << ", heading " << dir_name(a.report.heading)
          << ", " << a.report.distance_since_dp_m << " m since it\n";
    }
  }
  const std::size_t ran = source->outcomes().size();
  if (ran < o.actions.size())
    out << (o.actions.size() - ran) << " action(s) not executed"
        << (failed ? " (dropped after the failure)" : " (time limit)") << "\n";
  const OdometryEstimate odo = exec.odometry();
  const ExecutiveStats& st = exec.stats();
  out << "final pose estimate: " << route::to_string(exec.estimated_state()) << "; odometry x "
      << odo.x_cells << " y " << odo.y_cells << " cells, theta " << odo.theta_rad * 180.0 / 3.14159265358979
      << " deg; decision points reached " << st.decision_points << "\n";
  const camera::Pose2 truth = sim.true_pose();
  out << "true pose (simulator, for reference): x " << truth.x_m / route::kCellPitch_m << " y "
      << -truth.y_m / route::kCellPitch_m << " cells, theta " << truth.theta_rad * 180.0 / 3.14159265358979
      << " deg\n";
  out << "ticks " << st.ticks << " (" << sim.time_s() << " s simulated), overruns " << st.overruns
      << ", max tick " << st.max_work_us << " us of " << 1e6 / exec.config().tick_hz << " us\n";
  if (!o.trace_path.empty() && !sim.write_truth_log(o.trace_path, &error)) {
    err << "control_host run: " << error << "\n";
    return 1;
  }
  if (!sim.frame_dump_error().empty()) {
    err << "control_host run: --frames: " << sim.frame_dump_error() << "\n";
    return 1;
  }
  if (failed) return 3;
  if (ran < o.actions.size()) {
    err << "control_host run: time limit of " << o.max_seconds << " s reached\n";
    return 3;
  }
  return 0;
}

}  // namespace rig::control
