// HardwarePort: everything the control host may touch of the robot, as the PDP-12 reached
// its devices — read a camera frame, read the wheel encoders, set wheel speeds, and the
// clock that paces the tick. It never offers the true pose or the true world.
//
// Implementations: firmware_sim's SimHardwarePort (lockstep or real time). A real robot
// would implement the same five calls.
//
// Real-time contract: read_camera_frame, read_encoders, set_wheel_command and now_us are
// called inside the tick and must not allocate or block. wait_until_us is the tick hook,
// called between ticks: a lockstep port advances its simulation to t there, a real-time
// port sleeps. describe() is called once before the loop.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/camera_geometry.hpp"
#include "route/route.hpp"

namespace rig::control {

// The robot's nominal calibration, as printed on its datasheet (not the truth: the real
// body may differ by its tolerances).
struct BodyDescription {
  double wheel_base_m = 0.30;          // [m] between the wheel contact points
  double ticks_per_m = 8149.0;         // [ticks/m] encoder resolution at the rim
  double max_wheel_speed_mps = 0.5;    // [m/s]
  double max_wheel_accel_mps2 = 1.0;   // [m/s^2]
  camera::CameraGeometry camera;       // mount and optics
};

struct FrameInfo {
  int width_px = 0;
  int height_px = 0;
  std::uint32_t sequence = 0;   // increments per new frame
  std::uint64_t time_us = 0;    // [us] port clock at the end of exposure
};

struct EncoderCounts {
  std::int32_t left = 0;    // [ticks] cumulative, wraps modulo 2^32
  std::int32_t right = 0;   // [ticks]
  std::uint64_t time_us = 0;  // [us] port clock when latched
};

struct WheelCommand {
  float left_mps = 0.0f;   // [m/s] rim speed set-point, forward positive
  float right_mps = 0.0f;  // [m/s]
};

// Markers the executive drops into the port's log; a simulator records them beside the
// true pose (its truth log). Nothing comes back: the executive learns nothing from it.
enum class ProbeEvent : std::uint8_t { ActionStarted = 0, ActionEnded = 1 };

class HardwarePort {
 public:
  virtual ~HardwarePort() = default;
  virtual BodyDescription describe() const = 0;
  // Copies the newest frame (row-major grey, width*height bytes) into buffer. Returns
  // false, leaving info untouched, if there is no frame or the buffer is too small.
  virtual bool read_camera_frame(std::span<std::uint8_t> buffer, FrameInfo& info) = 0;
  virtual EncoderCounts read_encoders() = 0;
  virtual void set_wheel_command(const WheelCommand& command) = 0;
  virtual std::uint64_t now_us() = 0;             // [us] port clock, monotonic
  virtual void wait_until_us(std::uint64_t t_us) = 0;
  virtual void probe(ProbeEvent /*event*/, std::uint16_t /*action_id*/, route::Action /*action*/,
                     bool /*ok*/) {}
};

}  // namespace rig::control
