// Executive: the control host's constrained real-time executive (the PDP-12 of PAPER.md
// §3.1). Once per fixed tick it reads the encoders and a camera frame through the
// HardwarePort, follows the route line by visual feedback, detects and counts decision
// points, runs the current action (go-ahead, turn-left, turn-right, turn-around, stop)
// and sets the wheel speeds. Actions come from an ActionSource through a bounded local
// queue; each one ends in an ExecReport.
//
// Memory: everything lives in the object (sizeof(Executive), static_assert'ed to fit the
// 12 KiB = 8 K 12-bit words of a PDP-12/30; see kStateBudgetBytes). The camera frame
// buffer (kMaxFrameBytes) is the caller's and is not counted. tick() and run() never
// allocate: the allocation test counts operator new over >= 1000 ticks.
//
// Time: run() paces ticks with port.wait_until_us (lockstep: the port advances the
// simulation; real time: it sleeps). The deadline monitor counts a tick as overrun when
// its own work took longer than the period or it ended after the next tick was due.
//
// Present state: the executive keeps its own estimate of where it stands — the last
// decision point passed, its grid heading, and the odometry distance since that point —
// from the state given by set_present_state and the actions' expected end states. It never
// learns the true pose.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "control_host/action_source.hpp"
#include "hal/hardware_port.hpp"
#include "control_host/line_vision.hpp"
#include "route/route.hpp"
#include "util/fixed_ring.hpp"

namespace rig::control {

struct ExecutiveConfig {
  double tick_hz = 20.0;
  double follow_speed_mps = 0.25;   // [m/s] along the line
  double creep_speed_mps = 0.03;    // [m/s] least speed while closing on a stop point
  double stop_decel_mps2 = 0.5;     // [m/s^2] planned braking (below the body's limit)
  double turn_rate_radps = 0.9;     // [rad/s] sweep rate when turning in place
  // Line-following law, omega = k_offset * offset + k_heading * heading + k_d * d(offset)/dt:
  // with e'' + k_heading e' + v k_offset e = 0 for small errors, k_offset = wn^2 / v and
  // k_heading = 2 zeta wn; wn = 2.5 rad/s, zeta = 0.8 at 0.25 m/s.
  double k_offset = 25.0;           // [rad/s per m]
  double k_heading = 4.0;           // [rad/s per rad]
  double k_d_offset = 0.0;          // [rad/s per m/s]
  double k_align = 3.0;             // [rad/s per rad] aligning on a newly acquired line
  double dp_window_m = 0.25;        // [m] a decision point is accepted this close to the
                                    // expected distance (half a cell pitch)
  double obstacle_stop_m = 0.45;    // [m] ahead of the axle: stop for an obstacle here
  int confirm_frames = 2;           // frames a feature must persist
  int line_lost_frames = 5;         // frames without the line before LineLost
  double acquire_margin_rad = 0.6;  // [rad] start looking for the new line this early
  double overshoot_limit_rad = 0.8; // [rad] give up this far past the nominal turn
  double timeout_factor = 2.0;      // an action times out after this times its nominal
  double timeout_slack_s = 5.0;     // duration plus this [s]
  double stop_tolerance_m = 0.004;  // [m] this close to the stop point, a go-ahead settles
  // A line swept onto counts as the new one when it is seen this straight and this central
  // (float: the line vision's observations are float).
  float acquire_heading_rad = 0.35f;  // [rad]
  float acquire_offset_m = 0.10f;     // [m]
  float aligned_heading_rad = 0.03f;  // [rad] aligning on it is done within this
  int aligned_ticks = 2;              // ticks the alignment must hold
  // Settling: the body counts as still when a tick moves it less than both of these.
  double still_motion_m = 2e-4;       // [m per tick]
  double still_rotation_rad = 2e-3;   // [rad per tick]
  int still_ticks = 2;                // still ticks before the action ends
  std::size_t low_water = 2;        // ask the source for more below this many queued
  VisionParams vision;
};

struct ExecutiveStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;          // ticks past their deadline
  std::uint64_t max_work_us = 0;       // [us] longest tick
  std::uint64_t total_work_us = 0;     // [us]
  std::uint32_t decision_points = 0;   // decision points reached by go-ahead
  std::uint32_t actions_ok = 0;
  std::uint32_t actions_failed = 0;
  std::uint32_t actions_cancelled = 0; // by the source, before they started
  std::uint32_t actions_discarded = 0; // dropped unstarted after a failure
  std::uint32_t frames_missing = 0;    // ticks without a new camera frame
};

// Dead-reckoned pose in map cell units (x east, y south as in the map), from odometry
// started at the present state.
struct OdometryEstimate {
  double x_cells = 0.0;
  double y_cells = 0.0;
  double theta_rad = 0.0;  // [rad] CCW from east
};

class Executive {
 public:
  static constexpr std::size_t kQueueCapacity = 8;
  static constexpr std::size_t kStateBudgetBytes = 12 * 1024;
  // A turn starting further than this from its grid heading counts the difference as
  // already turned (the robot was left mid-turn).
  static constexpr double kOffGridTurnStart_rad = 0.35;  // [rad] 20 deg
  // Further than this across the heading from the last decision point's line, the
  // reported position is marked untrusted (route::ExecReport::position_trusted).
  static constexpr double kMaxAcross_cells = 0.25;  // [cells]

  // frame_buffer must hold the camera frame (<= kMaxFrameBytes); it stays the caller's.
  Executive(HardwarePort& port, ActionSource& source, std::span<std::uint8_t> frame_buffer,
            const ExecutiveConfig& config = {});

  // False if the camera does not fit the fixed buffers (the reason in config_error()).
  bool ready() const { return config_error_ == nullptr; }
  const char* config_error() const { return config_error_; }

  // The robot stands on decision point s.cell(), facing s.dir. Call before the first tick.
  void set_present_state(route::State s);

  void tick();
  // The owner's work between two ticks (the control host services its CAN link here).
  // Must return promptly and not allocate; returning false ends run().
  class BetweenTicks {
   public:
    virtual ~BetweenTicks() = default;
    virtual bool between_ticks() = 0;
    // Asked after between_ticks() while the executive is idle (nothing running or queued):
    // true holds the clock — run() asks the source again instead of waiting for and
    // running a tick, then calls between_ticks() again, so no port time passes while the
    // executive waits on its source. For a lockstep port, where time passing idle would
    // depend on how fast the source answers; between_ticks() should then have waited a
    // little for it. A real-time owner leaves it false: its clock runs on regardless.
    virtual bool hold_clock() { return false; }
  };
  // Runs ticks until the source is exhausted and nothing is queued or running, until
  // max_ticks, or until `between` returns false. Returns the number of ticks run.
  std::uint64_t run(std::uint64_t max_ticks, BetweenTicks* between = nullptr);

  bool idle() const { return !running_ && queue_.empty(); }
  bool finished() const { return idle() && source_.exhausted(); }
  const ExecutiveStats& stats() const { return stats_; }
  // [us] the work of the last tick run() timed (0 before the first): for a caller's own
  // distribution of tick costs (the firmware bench's median), beside stats()' max and total.
  std::uint64_t last_tick_work_us() const { return last_tick_work_us_; }
  const LineObservation& last_observation() const { return obs_; }
  const ExecutiveConfig& config() const { return config_; }

  // The present-state estimate, as an ExecReport would give it now: the last decision
  // point, the heading, the signed displacement along it (from the position, so a
  // turn-around mid-edge makes it negative as the robot drives back) and whether the
  // position can be vouched for.
  route::ExecReport present_report() const;
  // What a restarted control host remembered (its core memory, core_memory.hpp): the
  // present-state estimate, the position along the grid [cells] and the dead-reckoned
  // pose, as present_report(), position_x/y_cells() and odometry() gave them (the
  // displacement follows from the position; position_trusted is kept). Instead of
  // set_present_state, before the first tick; the robot may stand between decision points.
  void restore_present(const route::ExecReport& present, double pos_x_cells, double pos_y_cells,
                       const OdometryEstimate& odometry);
  double position_x_cells() const { return pos_x_cells_; }
  double position_y_cells() const { return pos_y_cells_; }
  // Nearest cell to the estimate, with the grid heading: S(x, y, dir).
  route::State estimated_state() const;
  OdometryEstimate odometry() const;
  route::ExecReport last_report() const { return last_report_; }
  std::uint16_t last_action_id() const { return last_action_id_; }

 private:
  enum class Phase : std::uint8_t { Follow, Approach, Sweep, Align, Settle };

  void update_odometry();
  void service_source();
  void start_next_action();
  void step_go_ahead(double& v, double& w);
  void step_turn(double& v, double& w);
  void finish_action(bool ok, route::FailReason reason);
  route::ExecReport where_now() const;  // the position fields of a report
  // Refuses a go-ahead to a decision point behind; one nearer than the camera sees is
  // finished by odometry.
  void start_go_ahead_near_or_behind();
  void fail_and_brake(route::FailReason reason);
  double follow_omega() const;

  HardwarePort& port_;
  ActionSource& source_;
  std::span<std::uint8_t> frame_;
  ExecutiveConfig config_;
  BodyDescription body_;
  LineVision vision_;
  const char* config_error_ = nullptr;
  std::uint64_t period_us_ = 50'000;

  // Local action queue (ring buffer, DEQ_E's tail end on this side).
  util::FixedRing<ActionItem, kQueueCapacity> queue_;
  std::array<std::uint16_t, kQueueCapacity> cancel_ids_{};

  // Current action.
  bool running_ = false;
  ActionItem action_{};
  Phase phase_ = Phase::Follow;
  route::FailReason pending_reason_ = route::FailReason::None;
  std::uint64_t action_deadline_us_ = 0;
  double s_start_m_ = 0.0;       // [m] path at action start
  double yaw_start_rad_ = 0.0;   // [rad] odometry yaw at action start
  double expected_m_ = 0.0;      // [m] distance to the expected decision point
  double target_m_ = 0.0;        // [m] from s_start: where to stop
  double target_sum_m_ = 0.0;
  int target_hits_ = 0;
  int end_hits_ = 0;
  int obstacle_hits_ = 0;
  int lost_frames_ = 0;
  int acquire_hits_ = 0;
  int still_ticks_ = 0;
  double turn_goal_rad_ = 0.0;   // [rad] signed nominal rotation
  double prev_offset_m_ = 0.0;

  // Sensors and estimates.
  LineObservation obs_{};
  bool have_frame_ = false;
  std::uint32_t last_frame_seq_ = 0;
  bool have_encoders_ = false;
  EncoderCounts last_enc_{};
  double odo_x_m_ = 0.0, odo_y_m_ = 0.0, odo_theta_rad_ = 0.0;  // [m, m, rad] map-aligned
  double yaw_total_rad_ = 0.0;   // [rad] unwrapped
  double path_m_ = 0.0;          // [m] forward path length (absolute)
  double tick_motion_m_ = 0.0;   // [m] |motion| over the last tick (wheel-centre)
  double tick_rotation_rad_ = 0.0;
  double cmd_v_mps_ = 0.0;

  // Present state: last decision point, grid heading, and the position along the grid
  // [cells] (dead-reckoned along the heading; it gives the report's displacement and the
  // next go-ahead's expected distance). position_trusted_ is false from a disagreement
  // with the plan (or a restored untrusted estimate) until a decision point is reached.
  route::Cell last_dp_{};
  route::Dir heading_ = route::Dir::N;
  bool position_trusted_ = true;
  double pos_x_cells_ = 0.0, pos_y_cells_ = 0.0;

  route::ExecReport last_report_{};
  std::uint16_t last_action_id_ = 0;
  ExecutiveStats stats_{};
  std::uint64_t last_tick_work_us_ = 0;  // [us]
};

}  // namespace rig::control
