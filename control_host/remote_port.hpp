// RemoteHardwarePort: the control host's HardwarePort when the robot body runs in another
// process (firmware_sim's `robot`), over the port_wire protocol.
//
// Real-time contract: after connect(), no call allocates, and every call that goes to the
// robot is one request/reply round trip on a local socket (the frame is received straight
// into a caller's buffer). If the robot process goes away, the port is marked broken:
// reads return nothing, commands are dropped, and broken() tells the owner, which should
// stop.
//
// Lockstep robots (the robot says so at Hello; its clock moves only when it is told to
// wait): one round trip per tick. set_wheel_command and probe are kept until the tick
// hook, wait_until_us, sends them with the wait in one Step (port_wire.hpp); the Step's
// reply holds the clock, encoders and frame at the new time, and now_us, read_encoders
// and read_camera_frame answer from it until the next Step — nothing on the robot can
// change them in between. The executive sees the same values in the same order as over
// the single ops, so the run is the same run. Real-time robots get the single ops, each a
// round trip at the moment of the call, as the clock runs on between them.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "hal/port_wire.hpp"

namespace rig::control {

struct RemotePortStats {
  std::uint64_t requests = 0;           // round trips to the robot
  std::uint64_t steps = 0;              // of them Step (lockstep: one per tick)
  std::uint64_t round_trip_us = 0;      // [us] wall time in round trips, the robot's work
                                        // (physics, render, holds) included
  std::uint64_t max_round_trip_us = 0;  // [us]
};

class RemoteHardwarePort final : public HardwarePort {
 public:
  // Connects to the robot named `name`, retrying for up to timeout_ms (the robot may start
  // after the control host). nullopt with *error on failure or a version mismatch.
  static std::optional<RemoteHardwarePort> connect(const std::string& name, int timeout_ms,
                                                   std::string* error);
  RemoteHardwarePort(RemoteHardwarePort&& other) noexcept;
  RemoteHardwarePort& operator=(RemoteHardwarePort&&) = delete;
  RemoteHardwarePort(const RemoteHardwarePort&) = delete;
  ~RemoteHardwarePort() override;

  BodyDescription describe() const override { return body_; }
  bool read_camera_frame(std::span<std::uint8_t> buffer, FrameInfo& info) override;
  EncoderCounts read_encoders() override;
  void set_wheel_command(const WheelCommand& command) override;
  std::uint64_t now_us() override;
  void wait_until_us(std::uint64_t t_us) override;
  void probe(ProbeEvent event, std::uint16_t action_id, route::Action action, bool ok) override;

  // The frame buffer the caller will read into (the executive's, which it reads only
  // inside its tick): a Step receives the frame straight into it, and read_camera_frame
  // into that same buffer copies nothing. Without it a lockstep tick costs one more round
  // trip (ReadFrame). Must outlive the port.
  void bind_frame_buffer(std::span<std::uint8_t> buffer) { frame_buffer_ = buffer; }
  // Lockstep: sends what waits for the next Step — probes (the truth log's last action
  // end, when the loop stops right after it) and the wheel command — as single ops. For
  // the owner when its loop has stopped; a no-op in real time.
  void flush();
  bool lockstep() const { return lockstep_; }
  // Whether an idle control host may hold the clock while it waits on the planner (see
  // control_host/serve_command.cpp): only on a lockstep clock of its own; a fleet's shared
  // clock (kReplySharedClock) would stop for every robot.
  bool may_hold_clock() const { return lockstep_ && !shared_clock_; }
  bool broken() const { return broken_; }
  // While a wait (wait_until_us: WaitUntil, or lockstep's Step) waits for the robot's reply,
  // `service()` runs whenever `wake_fd` (the CAN
  // socket) is readable, and at least every period_ms: the owner serves its link there, so
  // acknowledgements and heartbeats go out while the emulated hardware keeps the executive
  // waiting, as real hardware, which answers at once, would not. A lockstep Step waits for
  // the slowest body of a fleet and through every hold of the shared clock (a kill in the
  // fleet holds every body while the demo acts): without this the planner heard nothing
  // from any control host meanwhile, took their links down, and retransmitted to them. The
  // hook must not call the port. Set once, before the loop (no allocation per call).
  void set_wait_service(int wake_fd, int period_ms, std::function<void()> service);
  const RemotePortStats& stats() const { return stats_; }

 private:
  explicit RemoteHardwarePort(int fd) : fd_(fd) {}
  // One round trip; `pixels` (may be empty) receives what follows the reply; *pixel_bytes
  // (optional) how many came. serve_while_waiting: the waits (WaitUntil, Step), which end the
  // executive's tick, run the wait service; calls inside a tick do not. false: broken.
  bool call(const PortRequest& req, PortReply& reply, std::span<std::uint8_t> pixels = {},
            std::size_t* pixel_bytes = nullptr, bool serve_while_waiting = false);
  void send_probe(const PortProbe& p);

  // Blocks until fd_ is readable, running wait_service_ meanwhile (set_wait_service).
  void await_reply();

  int fd_ = -1;
  int wake_fd_ = -1;
  int wake_period_ms_ = 0;
  std::function<void()> wait_service_;
  bool broken_ = false;
  bool lockstep_ = false;
  bool shared_clock_ = false;
  BodyDescription body_{};
  EncoderCounts last_encoders_{};
  std::span<std::uint8_t> frame_buffer_{};
  RemotePortStats stats_{};

  // Lockstep: what the tick set, sent with the next wait (Step).
  WheelCommand pending_wheels_{};
  std::array<PortProbe, kMaxStepProbes> pending_probes_{};
  std::size_t pending_probes_count_ = 0;
  // Lockstep: the last Step's reply, the robot's state until the next Step.
  bool have_step_ = false;
  std::uint64_t step_t_us_ = 0;       // [us] port clock
  bool step_has_frame_ = false;       // the frame is in frame_buffer_
  FrameInfo step_frame_{};
};

}  // namespace rig::control
