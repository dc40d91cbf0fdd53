#include "control_host/executive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace rig::control {
namespace {

constexpr double kPi = 3.14159265358979323846;


route::Dir rotate_quarters(route::Dir d, int quarters) {
  const int q = ((quarters % 4) + 4) % 4;  // CCW quarter turns
  for (int i = 0; i < q; ++i) d = route::turn_left(d);
  return d;
}

}  // namespace

Executive::Executive(HardwarePort& port, ActionSource& source, std::span<std::uint8_t> frame_buffer,
                     const ExecutiveConfig& config)
    : port_(port), source_(source), frame_(frame_buffer), config_(config), body_(port.describe()) {
  if (config_.tick_hz <= 0.0 || config_.tick_hz > 1000.0) {
    config_error_ = "tick rate must be in (0, 1000] Hz";
    return;
  }
  period_us_ = static_cast<std::uint64_t>(std::llround(1e6 / config_.tick_hz));
  if (!vision_.configure(body_.camera, config_.vision)) {
    config_error_ = "camera larger than 160x120 or sees too little floor";
    return;
  }
  if (frame_.size() < static_cast<std::size_t>(vision_.width()) * vision_.height())
    config_error_ = "frame buffer smaller than the camera frame";
  config_.low_water = std::clamp<std::size_t>(config_.low_water, 1, kQueueCapacity);
}

void Executive::set_present_state(route::State s) {
  last_dp_ = s.cell();
  heading_ = s.dir;
  position_trusted_ = true;
  pos_x_cells_ = s.x;
  pos_y_cells_ = s.y;
  odo_x_m_ = s.x * route::kCellPitch_m;
  odo_y_m_ = -s.y * route::kCellPitch_m;
  odo_theta_rad_ = route::heading_rad(s.dir);
}

void Executive::restore_present(const route::ExecReport& present, double pos_x_cells,
                                double pos_y_cells, const OdometryEstimate& odometry) {
  // The displacement is not taken from `present`: it follows from the position.
  last_dp_ = present.last_decision_point;
  heading_ = present.heading;
  position_trusted_ = present.position_trusted;
  pos_x_cells_ = pos_x_cells;
  pos_y_cells_ = pos_y_cells;
  odo_x_m_ = odometry.x_cells * route::kCellPitch_m;
  odo_y_m_ = -odometry.y_cells * route::kCellPitch_m;
  odo_theta_rad_ = odometry.theta_rad;
}

void Executive::update_odometry() {
  const EncoderCounts e = port_.read_encoders();
  tick_motion_m_ = 0.0;
  tick_rotation_rad_ = 0.0;
  if (have_encoders_) {
    // Unsigned difference: correct across the 2^32 wrap.
    const auto dl_ticks = static_cast<std::int32_t>(static_cast<std::uint32_t>(e.left) -
                                                    static_cast<std::uint32_t>(last_enc_.left));
    const auto dr_ticks = static_cast<std::int32_t>(static_cast<std::uint32_t>(e.right) -
                                                    static_cast<std::uint32_t>(last_enc_.right));
    const double dl = dl_ticks / body_.ticks_per_m, dr = dr_ticks / body_.ticks_per_m;
    const double ds = 0.5 * (dl + dr);
    const double dth = (dr - dl) / body_.wheel_base_m;
    const double mid = odo_theta_rad_ + 0.5 * dth;
    odo_x_m_ += ds * std::cos(mid);
    odo_y_m_ += ds * std::sin(mid);
    odo_theta_rad_ = std::remainder(odo_theta_rad_ + dth, 2.0 * kPi);
    yaw_total_rad_ += dth;
    path_m_ += std::fabs(ds);
    tick_motion_m_ = std::fabs(ds);
    tick_rotation_rad_ = std::fabs(dth);
    // Along the grid: the line keeps the robot on its heading's axis.
    pos_x_cells_ += ds * route::dx(heading_) / route::kCellPitch_m;
    pos_y_cells_ += ds * route::dy(heading_) / route::kCellPitch_m;
  }
  last_enc_ = e;
  have_encoders_ = true;
}

void Executive::service_source() {
  const std::size_t n = source_.poll_cancellations(cancel_ids_);
  for (std::size_t i = 0; i < n && i < cancel_ids_.size(); ++i) {
    const std::uint16_t id = cancel_ids_[i];
    bool removed = false;
    for (std::size_t k = 0; k < queue_.size(); ++k) {
      if (queue_[k].id != id) continue;
      queue_.erase(k);
      removed = true;
      break;
    }
    if (removed) ++stats_.actions_cancelled;
    source_.on_cancel_result(id, removed);
  }
  if (queue_.size() < config_.low_water && !source_.exhausted()) {
    std::array<ActionItem, kQueueCapacity> incoming{};
    const std::size_t room = kQueueCapacity - queue_.size();
    const std::size_t got = std::min(room, source_.request_actions(std::span(incoming.data(), room)));
    for (std::size_t i = 0; i < got; ++i) queue_.push_back(incoming[i]);
  }
}

void Executive::start_next_action() {
  if (queue_.empty()) return;
  action_ = queue_.front();
  queue_.pop_front();
  running_ = true;
  pending_reason_ = route::FailReason::None;
  s_start_m_ = path_m_;
  yaw_start_rad_ = yaw_total_rad_;
  target_sum_m_ = 0.0;
  target_hits_ = end_hits_ = obstacle_hits_ = lost_frames_ = acquire_hits_ = still_ticks_ = 0;
  prev_offset_m_ = obs_.offset_m;
  double nominal_s = 0.0;
  switch (action_.action) {
    case route::Action::GoAhead: {
      phase_ = Phase::Follow;
      const double along = (action_.to.x - pos_x_cells_) * route::dx(heading_) +
                           (action_.to.y - pos_y_cells_) * route::dy(heading_);
      expected_m_ = along * route::kCellPitch_m;
      nominal_s = (expected_m_ + config_.dp_window_m) / config_.follow_speed_mps;
      break;
    }
    case route::Action::TurnLeft: turn_goal_rad_ = 0.5 * kPi; break;
    case route::Action::TurnRight: turn_goal_rad_ = -0.5 * kPi; break;
    case route::Action::TurnAround: turn_goal_rad_ = kPi; break;
    case route::Action::Stop: phase_ = Phase::Settle; break;
  }
  if (action_.action == route::Action::TurnLeft || action_.action == route::Action::TurnRight ||
      action_.action == route::Action::TurnAround) {
    phase_ = Phase::Sweep;
    // A turn is to a heading, not by an angle: a robot left part-way through a turn (its
    // control host restarted, core_memory.hpp) sweeps only the rest. Below the threshold
    // the deviation is odometry drift on a line the robot is aligned with: ignored.
    const double deviation = std::remainder(odo_theta_rad_ - route::heading_rad(heading_), 2.0 * kPi);
    if (std::fabs(deviation) > kOffGridTurnStart_rad) yaw_start_rad_ = yaw_total_rad_ - deviation;
    nominal_s = (std::fabs(turn_goal_rad_) + config_.overshoot_limit_rad) / config_.turn_rate_radps;
  }
  // A go-ahead to a decision point behind has a negative nominal time: it is refused below,
  // but its deadline must still be a time (a negative double cast to unsigned is undefined;
  // found by the sanitizer lane).
  const double allowed_s = std::max(0.0, config_.timeout_factor * nominal_s + config_.timeout_slack_s);
  action_deadline_us_ = port_.now_us() + static_cast<std::uint64_t>(allowed_s * 1e6);
  port_.probe(ProbeEvent::ActionStarted, action_.id, action_.action, true);
  source_.on_action_started(action_.id);
  if (action_.action == route::Action::GoAhead) start_go_ahead_near_or_behind();
}

void Executive::start_go_ahead_near_or_behind() {
  // A go-ahead whose decision point is behind cannot be executed as planned: the plan's
  // idea of where the robot stands and this estimate disagree, so neither can be vouched
  // for until the robot stands on a decision point again.
  if (expected_m_ < -0.5 * config_.dp_window_m) {
    position_trusted_ = false;
    return fail_and_brake(route::FailReason::TargetNotAhead);
  }
  // Closer than half a pitch, the crossing is already below the camera's view (it sees the
  // floor from 0.20 m ahead): drive the rest by odometry, as the approach's last stretch
  // does anyway (issue 16: a control host restarted 0.16 m short of a junction refused
  // every go-ahead to it, and the planner asked again for ever).
  if (expected_m_ < 0.5 * route::kCellPitch_m) {
    target_m_ = std::max(expected_m_, 0.0);
    phase_ = Phase::Approach;
  }
}

double Executive::follow_omega() const {
  if (!obs_.line_seen) return 0.0;
  const double dt = 1.0 / config_.tick_hz;
  const double d_offset = (obs_.offset_m - prev_offset_m_) / dt;
  return config_.k_offset * obs_.offset_m + config_.k_heading * obs_.heading_rad +
         config_.k_d_offset * d_offset;
}

void Executive::fail_and_brake(route::FailReason reason) {
  pending_reason_ = reason;
  phase_ = Phase::Settle;
  still_ticks_ = 0;
}

void Executive::step_go_ahead(double& v, double& w) {
  const double s = path_m_ - s_start_m_;
  if (obs_.obstacle && obs_.obstacle_forward_m <= config_.obstacle_stop_m) ++obstacle_hits_;
  else obstacle_hits_ = 0;
  if (obstacle_hits_ >= config_.confirm_frames) return fail_and_brake(route::FailReason::Obstacle);
  if (port_.now_us() > action_deadline_us_) return fail_and_brake(route::FailReason::Timeout);

  // Decision-point features: a side branch (its centre line is the crossing), or the line
  // ending (its round cap reaches half a line width past the last cell centre).
  const bool branch = obs_.branch_left || obs_.branch_right;
  const bool end = obs_.end_ahead && !obs_.obstacle;
  if (branch || end) {
    const double f = s + (branch ? obs_.branch_forward_m
                                 : obs_.end_forward_m - 0.5 * config_.vision.line_width_m);
    if (std::fabs(f - expected_m_) <= config_.dp_window_m && pending_reason_ == route::FailReason::None) {
      target_sum_m_ += f;
      ++target_hits_;
      if (target_hits_ >= config_.confirm_frames) {
        target_m_ = target_sum_m_ / target_hits_;
        phase_ = Phase::Approach;
      }
    } else if (end && !branch && f < expected_m_ - config_.dp_window_m) {
      // The line stops where the plan promised more route: drive to its end, not beyond.
      if (++end_hits_ >= config_.confirm_frames) {
        pending_reason_ = route::FailReason::LineEnded;
        target_m_ = f;
        phase_ = Phase::Approach;
      }
    }
  }

  if (phase_ == Phase::Follow) {
    if (!obs_.line_seen && !obs_.near_line) {
      if (++lost_frames_ >= config_.line_lost_frames) return fail_and_brake(route::FailReason::LineLost);
    } else {
      lost_frames_ = 0;
    }
    if (s > expected_m_ + config_.dp_window_m) return fail_and_brake(route::FailReason::Timeout);
    v = config_.follow_speed_mps;
    w = follow_omega();
    return;
  }
  // Approach: brake to stop on target; the last stretch is below the camera's view, so
  // steer by the line while it is seen and hold the heading after.
  const double dt = 1.0 / config_.tick_hz;
  const double remaining = target_m_ - s - cmd_v_mps_ * dt;
  if (remaining <= config_.stop_tolerance_m) {
    phase_ = Phase::Settle;
    still_ticks_ = 0;
    v = w = 0.0;
    return;
  }
  v = std::clamp(std::sqrt(2.0 * config_.stop_decel_mps2 * remaining), config_.creep_speed_mps,
                 config_.follow_speed_mps);
  w = obs_.near_line ? follow_omega() : 0.0;
}

void Executive::step_turn(double& v, double& w) {
  v = 0.0;
  const double yaw = yaw_total_rad_ - yaw_start_rad_;
  const double goal = std::fabs(turn_goal_rad_);
  const double sign = turn_goal_rad_ >= 0.0 ? 1.0 : -1.0;
  if (port_.now_us() > action_deadline_us_) return fail_and_brake(route::FailReason::Timeout);
  if (phase_ == Phase::Sweep) {
    w = sign * config_.turn_rate_radps;
    const bool candidate = sign * yaw >= goal - config_.acquire_margin_rad && obs_.line_seen &&
                           std::fabs(obs_.heading_rad) < config_.acquire_heading_rad &&
                           std::fabs(obs_.offset_m) < config_.acquire_offset_m;
    acquire_hits_ = candidate ? acquire_hits_ + 1 : 0;
    if (acquire_hits_ >= config_.confirm_frames) {
      phase_ = Phase::Align;
      still_ticks_ = 0;
    }
    if (sign * yaw > goal + config_.overshoot_limit_rad) return fail_and_brake(route::FailReason::LineLost);
    return;
  }
  // Align on the acquired line.
  if (!obs_.line_seen) {
    w = 0.0;
    if (++lost_frames_ >= config_.line_lost_frames) fail_and_brake(route::FailReason::LineLost);
    return;
  }
  lost_frames_ = 0;
  w = std::clamp(config_.k_align * obs_.heading_rad, -config_.turn_rate_radps, config_.turn_rate_radps);
  if (std::fabs(obs_.heading_rad) < config_.aligned_heading_rad) {
    if (++still_ticks_ >= config_.aligned_ticks) {
      phase_ = Phase::Settle;
      still_ticks_ = 0;
      w = 0.0;
    }
  } else {
    still_ticks_ = 0;
  }
}

void Executive::finish_action(bool ok, route::FailReason reason) {
  const bool turn = action_.action == route::Action::TurnLeft ||
                    action_.action == route::Action::TurnRight ||
                    action_.action == route::Action::TurnAround;
  if (ok && action_.action == route::Action::GoAhead) {
    last_dp_ = action_.to.cell();
    pos_x_cells_ = action_.to.x;
    pos_y_cells_ = action_.to.y;
    position_trusted_ = true;
    ++stats_.decision_points;
  }
  if (turn) {
    const double yaw = yaw_total_rad_ - yaw_start_rad_;
    heading_ = ok ? rotate_quarters(heading_, static_cast<int>(std::lround(turn_goal_rad_ / (0.5 * kPi))))
                  : rotate_quarters(heading_, static_cast<int>(std::lround(yaw / (0.5 * kPi))));
  }
  route::ExecReport report = where_now();
  report.ok = ok;
  report.reason = ok ? route::FailReason::None : reason;
  last_report_ = report;
  last_action_id_ = action_.id;
  running_ = false;
  ok ? ++stats_.actions_ok : ++stats_.actions_failed;
  port_.probe(ProbeEvent::ActionEnded, action_.id, action_.action, ok);
  source_.on_action_finished(action_.id, report);
  if (!ok) {
    // The plan behind a failure is void (PAPER.md §2.3: re-planning from the present state).
    while (!queue_.empty()) {
      const std::uint16_t id = queue_.front().id;
      queue_.pop_front();
      ++stats_.actions_discarded;
      source_.on_action_discarded(id);
    }
  }
}

void Executive::tick() {
  ++stats_.ticks;
  update_odometry();
  FrameInfo info;
  if (ready() && port_.read_camera_frame(frame_, info) && info.width_px == vision_.width() &&
      info.height_px == vision_.height() && (!have_frame_ || info.sequence != last_frame_seq_)) {
    const float hint_offset = obs_.line_seen ? obs_.offset_m : 0.0f;
    const float hint_heading = obs_.line_seen ? obs_.heading_rad : 0.0f;
    prev_offset_m_ = obs_.offset_m;
    obs_ = vision_.analyse(frame_, hint_offset, hint_heading);
    have_frame_ = true;
    last_frame_seq_ = info.sequence;
  } else {
    ++stats_.frames_missing;
  }
  service_source();
  if (!running_) start_next_action();

  double v = 0.0, w = 0.0;
  if (running_) {
    if (phase_ == Phase::Settle) {
      still_ticks_ = tick_motion_m_ < config_.still_motion_m && tick_rotation_rad_ < config_.still_rotation_rad
                         ? still_ticks_ + 1 : 0;
      if (still_ticks_ >= config_.still_ticks) finish_action(pending_reason_ == route::FailReason::None, pending_reason_);
    } else if (action_.action == route::Action::GoAhead) {
      step_go_ahead(v, w);
    } else {
      step_turn(v, w);
    }
    if (running_ && phase_ == Phase::Settle) v = w = 0.0;
  }
  cmd_v_mps_ = v;
  double left = v - 0.5 * w * body_.wheel_base_m;
  double right = v + 0.5 * w * body_.wheel_base_m;
  const double peak = std::max(std::fabs(left), std::fabs(right));
  if (peak > body_.max_wheel_speed_mps) {  // keep the curvature, give up speed
    left *= body_.max_wheel_speed_mps / peak;
    right *= body_.max_wheel_speed_mps / peak;
  }
  port_.set_wheel_command({static_cast<float>(left), static_cast<float>(right)});
}

std::uint64_t Executive::run(std::uint64_t max_ticks, BetweenTicks* between) {
  std::uint64_t n = 0;
  std::uint64_t due_us = port_.now_us();
  while (n < max_ticks && !finished()) {
    if (between && !between->between_ticks()) break;
    if (between && idle() && between->hold_clock()) {
      service_source();  // what tick() would ask the source, without the tick
      continue;
    }
    port_.wait_until_us(due_us);
    const auto t0 = std::chrono::steady_clock::now();
    tick();
    const auto work_us = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
    stats_.total_work_us += work_us;
    stats_.max_work_us = std::max(stats_.max_work_us, work_us);
    last_tick_work_us_ = work_us;
    const std::uint64_t now = port_.now_us();
    due_us += period_us_;
    if (work_us > period_us_ || now > due_us) {
      ++stats_.overruns;
      // Late in real time: resume on the next whole tick rather than bunching up.
      while (now > due_us) due_us += period_us_;
    }
    ++n;
  }
  return n;
}

route::ExecReport Executive::where_now() const {
  route::ExecReport r;
  r.last_decision_point = last_dp_;
  r.heading = heading_;
  const double off_x = pos_x_cells_ - last_dp_.x, off_y = pos_y_cells_ - last_dp_.y;
  const double along_cells = off_x * route::dx(heading_) + off_y * route::dy(heading_);
  // Across the heading: nonzero only after a quarter turn away from the decision point's
  // line (a turn mid-edge); the position is then not on that line at all.
  const double across_cells = off_x * route::dy(heading_) - off_y * route::dx(heading_);
  r.distance_since_dp_m = along_cells * route::kCellPitch_m;
  r.position_trusted = position_trusted_ && std::isfinite(along_cells) &&
                       std::fabs(across_cells) <= kMaxAcross_cells;
  return r;
}

route::ExecReport Executive::present_report() const {
  route::ExecReport r = where_now();
  r.ok = last_report_.ok;
  r.reason = last_report_.reason;
  return r;
}

route::State Executive::estimated_state() const {
  return {static_cast<int>(std::lround(pos_x_cells_)), static_cast<int>(std::lround(pos_y_cells_)), heading_};
}

OdometryEstimate Executive::odometry() const {
  return {odo_x_m_ / route::kCellPitch_m, -odo_y_m_ / route::kCellPitch_m, odo_theta_rad_};
}

static_assert(sizeof(Executive) <= Executive::kStateBudgetBytes,
              "the executive's state must fit 8 K 12-bit words (12 KiB)");

}  // namespace rig::control
