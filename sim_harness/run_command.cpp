#include "sim_harness/run_command.hpp"

#include <charconv>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <ostream>

#include "control_host/executive.hpp"
#include "control_host/offline_action_source.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"

namespace rig::control {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string cell_name(route::Cell c) {
  return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")";
}

const char* const kRunDescription =
    "usage: control_host run --map FILE --start X,Y,D --actions A[,A...] [options]\n"
    "  Executes the actions on the simulated robot and prints each outcome and the final\n"
    "  pose estimate. Actions: go-ahead, turn-left, turn-right, turn-around, stop.\n";
const std::string kRunFooter = exit_status_footer({{ExitStatus::Ok, "all actions succeeded"},
                                                   {ExitStatus::NotDone, "an action failed (report printed)"},
                                                   {ExitStatus::BadInput, "bad input"}});
constexpr int kBadInput = code(ExitStatus::BadInput);


// A[,A...]: the actions in order.
cli::ValueForm<std::vector<route::Action>> action_list_form() {
  return {"A[,A...]", "", [](const std::string& v) {
            std::vector<route::Action> actions;
            for (std::size_t pos = 0; pos <= v.size();) {
              const std::size_t end = std::min(v.find(',', pos), v.size());
              const std::string name = v.substr(pos, end - pos);
              const auto act = route::parse_action(name);
              if (!act)
                throw CLI::ValidationError("--actions: unknown action '" + name +
                                           "' (go-ahead, turn-left, turn-right, turn-around, stop)");
              actions.push_back(*act);
              pos = end + 1;
            }
            return std::optional(actions);
          }};
}

void add_run_options(CLI::App& app, RunOptions& o) {
  cli::configure(app, kRunDescription, kRunFooter);
  add_robot_options(app, o.robot);
  cli::add_converted(app, "--actions", o.actions, action_list_form(), "the actions to execute, in order; required")
      ->required();
  cli::add_converted(app, "--max-seconds", o.max_seconds,
                     cli::number_form<double>("S", "a positive number", [](double d) { return d > 0 && std::isfinite(d); }),
                     "give up after S simulated seconds (default 600)");
}

}  // namespace

std::variant<RunOptions, std::string> parse_run_args(const std::vector<std::string>& args) {
  RunOptions o;
  CLI::App app{"", "control_host run"};
  add_run_options(app, o);
  if (auto why = cli::parse_or_reason(app, args)) return *why;
  return o;
}

int run_command(const std::vector<std::string>& args) {
  RunOptions o;
  CLI::App app{"", "control_host run"};
  add_run_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  return run_offline(o, std::cout, std::cerr);
}

int run_offline(const RunOptions& o, std::ostream& out, std::ostream& err) {
  std::string error;
  auto robot = make_simulated_robot(o.robot, &error);
  if (!robot) {
    err << "control_host run: " << error << "\n";
    return kBadInput;
  }
  auto source = OfflineActionSource::build(robot->map, o.robot.start, o.actions, &error);
  if (!source) {
    err << "control_host run: " << error << "\n";
    return kBadInput;
  }
  auto frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  ExecutiveConfig config;
  config.vision.line_width_m = static_cast<float>(o.robot.line_width_m);
  Executive exec(*robot->port, *source, std::span(frame.get(), kMaxFrameBytes), config);
  if (!exec.ready()) {
    err << "control_host run: " << exec.config_error() << "\n";
    return kBadInput;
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
    return kBadInput;
  }
  if (!robot->sim->frame_dump_error().empty()) {
    err << "control_host run: --frames: " << robot->sim->frame_dump_error() << "\n";
    return kBadInput;
  }
  if (failed) return code(ExitStatus::NotDone);
  if (ran < o.actions.size()) {
    err << "control_host run: time limit of " << o.max_seconds << " s reached\n";
    return code(ExitStatus::NotDone);
  }
  return code(ExitStatus::Ok);
}

}  // namespace rig::control
