#include "control_host/run_command.hpp"

#include <charconv>
#include <cmath>
#include <iomanip>
#include <memory>
#include <ostream>

#include "control_host/executive.hpp"
#include "control_host/offline_action_source.hpp"

namespace rig::control {

std::string run_usage() {
  return std::string(
             "usage: control_host run --map FILE --start X,Y,D --actions A[,A...] [options]\n"
             "  Executes the actions on the simulated robot and prints each outcome and the final\n"
             "  pose estimate. Actions: go-ahead, turn-left, turn-right, turn-around, stop.\n") +
         kRobotOptionsUsage +
         "  --max-seconds S    give up after S simulated seconds (default 600)\n"
         "  exit status: 0 all actions succeeded, 3 an action failed (report printed), 1 bad input\n";
}

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string cell_name(route::Cell c) {
  return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")";
}

}  // namespace

std::variant<RunOptions, std::string> parse_run_args(const std::vector<std::string>& args) {
  RunOptions o;
  bool have_actions = false;
  std::string error;
  for (std::size_t i = 0; i < args.size(); ++i) {
    switch (parse_robot_option(args, i, o.robot, &error)) {
      case OptionParse::Consumed: continue;
      case OptionParse::Error: return error;
      case OptionParse::NotMine: break;
    }
    const std::string& a = args[i];
    if (a != "--actions" && a != "--max-seconds") return "unknown option '" + a + "' (see control_host run --help)";
    if (i + 1 >= args.size()) return "option " + a + " needs a value";
    const std::string& v = args[++i];
    if (a == "--actions") {
      std::size_t pos = 0;
      while (pos <= v.size()) {
        std::size_t end = v.find(',', pos);
        if (end == std::string::npos) end = v.size();
        const std::string name = v.substr(pos, end - pos);
        const auto act = route::parse_action(name);
        if (!act)
          return "--actions: unknown action '" + name +
                 "' (go-ahead, turn-left, turn-right, turn-around, stop)";
        o.actions.push_back(*act);
        pos = end + 1;
      }
      have_actions = true;
    } else {
      double d = 0;
      auto r = std::from_chars(v.data(), v.data() + v.size(), d);
      if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !(d > 0) || !std::isfinite(d))
        return "--max-seconds '" + v + "': expected a positive number";
      o.max_seconds = d;
    }
  }
  if (o.robot.map_path.empty()) return "missing --map FILE";
  if (!o.robot.have_start) return "missing --start X,Y,D";
  if (!have_actions) return "missing --actions A[,A...]";
  return o;
}

int run_offline(const RunOptions& o, std::ostream& out, std::ostream& err) {
  std::string error;
  auto robot = make_simulated_robot(o.robot, &error);
  if (!robot) {
    err << "control_host run: " << error << "\n";
    return 1;
  }
  auto source = OfflineActionSource::build(robot->map, o.robot.start, o.actions, &error);
  if (!source) {
    err << "control_host run: " << error << "\n";
    return 1;
  }
  auto frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  ExecutiveConfig config;
  config.vision.line_width_m = static_cast<float>(o.robot.line_width_m);
  Executive exec(*robot->port, *source, std::span(frame.get(), kMaxFrameBytes), config);
  if (!exec.ready()) {
    err << "control_host run: " << exec.config_error() << "\n";
    return 1;
  }
  exec.set_present_state(o.robot.start);
  exec.run(static_cast<std::uint64_t>(o.max_seconds * exec.config().tick_hz));

  out << std::fixed << std::setprecision(2);
  bool failed = false;
  for (const ActionOutcome& a : source->outcomes()) {
    out << "action " << a.id << " " << route::action_name(a.action) << " " << route::to_string(a.from)
        << " -> " << route::to_string(a.to) << ": ";
    if (a.report.ok) {
      out << "ok\n";
      continue;
    }
    failed = true;
    out << "FAILED " << route::fail_reason_name(a.report.reason) << "; last decision point "
        << cell_name(a.report.last_decision_point) << ", heading " << route::dir_letter(a.report.heading)
        << ", " << a.report.distance_since_dp_m << " m since it\n";
  }
  const std::size_t ran = source->outcomes().size();
  if (ran < o.actions.size())
    out << (o.actions.size() - ran) << " action(s) not executed"
        << (failed ? " (dropped after the failure)" : " (time limit)") << "\n";
  const OdometryEstimate odo = exec.odometry();
  const ExecutiveStats& st = exec.stats();
  out << "final pose estimate: " << route::to_string(exec.estimated_state()) << "; odometry x "
      << odo.x_cells << " y " << odo.y_cells << " cells, theta " << odo.theta_rad * kRadToDeg
      << " deg; decision points reached " << st.decision_points << "\n";
  const camera::Pose2 truth = robot->sim->true_pose();
  out << "true pose (simulator, for reference): x " << truth.x_m / route::kCellPitch_m << " y "
      << -truth.y_m / route::kCellPitch_m << " cells, theta " << truth.theta_rad * kRadToDeg << " deg\n";
  out << "ticks " << st.ticks << " (" << robot->sim->time_s() << " s simulated), overruns " << st.overruns
      << ", max tick " << st.max_work_us << " us of " << 1e6 / exec.config().tick_hz << " us\n";
  if (!o.robot.trace_path.empty() && !robot->sim->write_truth_log(o.robot.trace_path, &error)) {
    err << "control_host run: " << error << "\n";
    return 1;
  }
  if (!robot->sim->frame_dump_error().empty()) {
    err << "control_host run: --frames: " << robot->sim->frame_dump_error() << "\n";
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
