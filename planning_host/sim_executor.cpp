#include "planning_host/sim_executor.hpp"

#include <algorithm>
#include <deque>

namespace rig::planning {

using route::Action;
using route::Cell;
using route::Dir;
using route::ExecReport;
using route::FailReason;

SimExecutor::SimExecutor(route::RouteMap lines, const std::vector<Cell>& obstacles, route::State robot,
                         double odometry_noise_m, std::uint64_t seed)
    : lines_(std::move(lines)),
      obstacle_(static_cast<std::size_t>(lines_.width()) * static_cast<std::size_t>(lines_.height()), 0),
      robot_(robot),
      last_dp_(robot.cell()),
      noise_m_(odometry_noise_m),
      rng_(seed) {
  for (Cell c : obstacles)
    if (lines_.in_bounds(c)) obstacle_[static_cast<std::size_t>(c.y) * lines_.width() + c.x] = 1;
}

bool SimExecutor::obstacle(Cell c) const {
  return lines_.in_bounds(c) && obstacle_[static_cast<std::size_t>(c.y) * lines_.width() + c.x] != 0;
}

ExecReport SimExecutor::execute(const Command& cmd, int max_cells) {
  const SimFault fault = faults_ ? faults_(cmd, robot_) : SimFault{};
  const bool go_ahead = cmd.action == Action::GoAhead;
  const bool refused = go_ahead && fault.kind == SimFault::Kind::RefuseGoAhead;
  const bool interrupted = go_ahead && fault.kind == SimFault::Kind::Interrupt;
  ExecReport r = refused ? report(false, FailReason::TargetNotAhead)
                         : run(cmd, interrupted ? std::min(max_cells, fault.cells) : max_cells);
  if (refused || fault.kind == SimFault::Kind::Untrusted) r.position_trusted = false;
  return r;
}

ExecReport SimExecutor::report(bool ok, FailReason why) {
  ExecReport r;
  r.ok = ok;
  r.reason = why;
  r.last_decision_point = last_dp_;
  r.heading = robot_.dir;
  double d = along_ * route::kCellPitch_m;  // signed, as a real executor's odometry
  if (noise_m_ > 0.0 && along_ != 0) d += (2.0 * rng_.uniform01() - 1.0) * noise_m_;
  r.distance_since_dp_m = d;
  return r;
}

ExecReport SimExecutor::run(const Command& cmd, int max_cells) {
  switch (cmd.action) {
    case Action::GoAhead: {
      Cell c = robot_.cell();
      for (int moved = 0;; ++moved) {
        if (moved == max_cells) return report(false, FailReason::Interrupted);
        const Cell n = route::step(c, robot_.dir);
        if (!lines_.is_route(n)) return report(false, FailReason::LineEnded);
        if (obstacle(n)) return report(false, FailReason::Obstacle);
        c = n;
        robot_ = {c.x, c.y, robot_.dir};
        ++along_;
        ++cells_travelled_;
        if (lines_.is_decision_point(c)) {
          last_dp_ = c;
          along_ = 0;
          return report(true, FailReason::None);
        }
      }
    }
    case Action::TurnLeft:
    case Action::TurnRight:
    case Action::TurnAround: {
      const Dir d = cmd.action == Action::TurnLeft    ? route::turn_left(robot_.dir)
                    : cmd.action == Action::TurnRight ? route::turn_right(robot_.dir)
                                                      : route::turn_around(robot_.dir);
      if (!lines_.is_route(route::step(robot_.cell(), d))) return report(false, FailReason::LineLost);
      robot_.dir = d;
      if (lines_.is_decision_point(robot_.cell())) {
        last_dp_ = robot_.cell();
        along_ = 0;
      } else if (cmd.action == Action::TurnAround) {
        along_ = -along_;  // mid-edge: the decision point passed is now behind the robot
      }
      return report(true, FailReason::None);
    }
    case Action::Stop: return report(true, FailReason::None);
  }
  return report(false, FailReason::Timeout);
}

SimRun drive(Planner& planner, SimExecutor& world, std::size_t window, const std::function<void(std::size_t)>& after_round,
             std::size_t max_rounds) {
  SimRun run;
  std::deque<Command> queue;
  for (std::size_t round = 0; planner.status() == PlannerStatus::Planning; ++round) {
    if (round >= max_rounds) {
      run.error = "the run did not end within " + std::to_string(max_rounds) + " rounds";
      break;
    }
    if (after_round) after_round(run.executed.size());
    // Asking lets the planner plan, which may retract what is queued: cancellations are
    // answered until none is open, so nothing retracted is ever executed.
    for (bool answered = true; answered;) {
      answered = false;
      for (auto id : planner.pending_cancellations()) {
        std::erase_if(queue, [&](const Command& c) { return c.id == id; });
        planner.on_cancel_confirmed(id);
        answered = true;
      }
      while (queue.size() < window) {
        auto cmds = planner.request_actions(window - queue.size());
        if (cmds.empty()) break;
        queue.insert(queue.end(), cmds.begin(), cmds.end());
      }
      answered = answered || !planner.pending_cancellations().empty();
    }
    if (queue.empty()) {
      if (planner.status() != PlannerStatus::Planning) break;
      if (!planner.pending_cancellations().empty()) continue;
      run.error = "the planner handed out nothing";
      break;
    }
    const Command cmd = queue.front();
    queue.pop_front();
    run.executed.push_back(cmd);
    planner.on_exec_report(cmd.id, world.execute(cmd));
  }
  if (after_round) after_round(run.executed.size());
  run.status = planner.status();
  return run;
}

}  // namespace rig::planning
