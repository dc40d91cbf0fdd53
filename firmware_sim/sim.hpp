// Sim: the simulated robot in its world — DiffDrive body, World floor, CameraEmu — on a
// fixed physics step, with a truth log; and SimHardwarePort, the only face the control
// host sees of it (hal/hardware_port.hpp).
//
// Time: the simulation owns a clock (sim time [s]). In lockstep the port's tick hook
// advances it; in real time the port sleeps to the (optionally scaled) wall clock and then
// advances the simulation to it. Either way physics runs in the same fixed steps, so a
// lockstep and a real-time run of the same commands follow the same path.
//
// Memory: the truth log grows by one entry per tick and per action event (the simulator is
// not the constrained side), but only in advance_to: it keeps kProbeHeadroom entries of
// spare capacity so the port's probe, called inside the control host's tick, never
// allocates.
#pragma once

#include <chrono>
#include <functional>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "camera_emu/camera_emu.hpp"
#include "hal/hardware_port.hpp"
#include "firmware_sim/diff_drive.hpp"
#include "firmware_sim/sim_events.hpp"
#include "firmware_sim/world.hpp"
#include "firmware_sim/world_control.hpp"

namespace rig::sim {

struct SimConfig {
  DriveParams drive;
  camera::CameraConfig camera;
  std::uint64_t seed = 1;          // drives both odometry and camera noise
  double physics_step_s = 0.005;   // [s]
};

// Wall time the simulation spent [us], for the run's per-stage timing.
struct SimTiming {
  std::uint64_t advances = 0;    // advance_to calls (one per tick)
  std::uint64_t physics_us = 0;  // physics steps, events and world-socket polls
  std::uint64_t render_us = 0;   // camera renders (the frame of each tick)
};

// One line of the truth log.
struct TruthEntry {
  enum class Kind : std::uint8_t { Tick, ActionStarted, ActionEnded };
  Kind kind = Kind::Tick;
  double t_s = 0.0;          // [s] sim time
  camera::Pose2 pose;        // true pose
  std::uint16_t action_id = 0;
  route::Action action = route::Action::Stop;
  bool ok = true;            // ActionEnded: the executive's verdict
};

class Sim {
 public:
  Sim(World world, const SimConfig& config);

  World& world() { return world_; }
  const SimConfig& config() const { return config_; }
  void place_robot(route::State s);
  void place_robot(const camera::Pose2& pose);

  // Polled between physics steps while advancing; nullptr detaches.
  void attach_control(WorldControlServer* server) { control_ = server; }
  // Events keyed to sim time, the true position or action starts (sim_events.hpp),
  // checked after every physics step and at every ActionStarted.
  SimEventSchedule& events() { return events_; }

  void set_wheel_command(double left_mps, double right_mps) { drive_.set_command(left_mps, right_mps); }
  // Runs physics up to t_s [s] (no-op if t_s is not ahead), then renders the frame seen
  // there and logs a Tick entry.
  void advance_to(double t_s);
  // advance_to in two halves, for several bodies in one world (fleet.hpp): physics (and
  // events, world-socket polls) up to t_s, then the frame and the Tick entry, once every
  // body has moved and the others are painted where they now are.
  void step_to(double t_s);
  void finish_tick();
  double time_s() const { return time_s_; }
  const SimTiming& timing() const { return timing_; }

  // Truth, for the harness and tests only — never passed through the hardware port.
  camera::Pose2 true_pose() const;
  const DiffDrive& drive() const { return drive_; }
  const std::vector<TruthEntry>& truth_log() const { return truth_; }
  // Records an action event at the present time and true pose. Allocation-free; an event
  // beyond the spare capacity is counted in dropped_events() instead.
  void log_action(TruthEntry::Kind kind, std::uint16_t id, route::Action a, bool ok);
  std::size_t dropped_events() const { return dropped_events_; }
  static constexpr std::size_t kProbeHeadroom = 64;
  // Writes the truth log as text (format in sim.cpp's header line). false + *error on failure.
  // A fleet robot's log names it in a header line ("# robot NAME").
  bool write_truth_log(const std::string& path, std::string* error, std::string_view robot_name = {}) const;

  std::span<const std::uint8_t> frame() const { return frame_; }
  std::uint32_t frame_sequence() const { return frame_seq_; }
  const camera::CameraGeometry& camera_geometry() const { return config_.camera.geometry; }
  // Saves every rendered frame as DIR/frame_NNNNNN.png (empty = off).
  void set_frame_dump_dir(std::string dir) { frame_dir_ = std::move(dir); }
  const std::string& frame_dump_error() const { return frame_error_; }

 private:
  void render();
  SimConfig config_;
  World world_;
  DiffDrive drive_;
  camera::CameraEmu camera_;
  WorldControlServer* control_ = nullptr;
  SimEventSchedule events_;
  double time_s_ = 0.0;
  SimTiming timing_;
  std::vector<std::uint8_t> frame_;
  std::uint32_t frame_seq_ = 0;
  camera::Pose2 pose_exposure_start_;
  std::vector<TruthEntry> truth_;
  std::size_t dropped_events_ = 0;
  std::string frame_dir_;
  std::string frame_error_;
};

// Reads a truth log written by Sim::write_truth_log (e.g. control_host run --trace), for
// tests that run the control host as a separate process. nullopt + *error
// ("file:line: message") on a malformed line.
std::optional<std::vector<TruthEntry>> read_truth_log(const std::string& path, std::string* error);

// Checks a truth log against the ids the executive was given, in order: each must start
// exactly once, end exactly once before the next starts, and nothing else may run.
// Returns "" when it holds, otherwise what broke it.
std::string check_action_sequence(const std::vector<TruthEntry>& log,
                                  std::span<const std::uint16_t> expected_ids);

// The hardware port over a Sim. time_scale 0 = lockstep; > 0 = real time with sim time
// running time_scale times as fast as the wall clock.
class SimHardwarePort final : public control::HardwarePort {
 public:
  SimHardwarePort(Sim& sim, double time_scale = 0.0);

  control::BodyDescription describe() const override;
  bool read_camera_frame(std::span<std::uint8_t> buffer, control::FrameInfo& info) override;
  control::EncoderCounts read_encoders() override;
  void set_wheel_command(const control::WheelCommand& command) override;
  std::uint64_t now_us() override;
  void wait_until_us(std::uint64_t t_us) override;
  void probe(control::ProbeEvent event, std::uint16_t action_id, route::Action action, bool ok) override;
  // Called at the end of a tick for each hold event that fired in it (sim_events.hpp);
  // the tick's reply waits until it returns, so the simulation stands still meanwhile.
  // Without a handler a hold is only logged.
  void set_hold_handler(std::function<void(const std::string& name)> handler) {
    hold_handler_ = std::move(handler);
  }

 private:
  Sim& sim_;
  double time_scale_;
  std::function<void(const std::string&)> hold_handler_;
  std::chrono::steady_clock::time_point wall_start_;
  double sim_start_s_;
};

}  // namespace rig::sim
