// PortClient: the control host's HardwarePort when the robot body is on the other end of
// the port wire (hal/port_wire.hpp) — the part that does not care how the bytes travel.
// RemoteHardwarePort carries it over a Linux socket (remote_port.hpp), StreamHardwarePort
// over a serial line (stream_port.hpp: the firmware's robot UART).
//
// Lockstep robots (the robot says so at Hello; its clock moves only when it is told to
// wait): one round trip per tick. set_wheel_command and probe are kept until the tick
// hook, wait_until_us, sends them with the wait in one Step; the Step's reply holds the
// clock, encoders and frame at the new time, and now_us, read_encoders and
// read_camera_frame answer from it until the next Step — nothing on the robot can change
// them in between. The executive sees the same values in the same order as over the single
// ops, so the run is the same run. Real-time robots get the single ops, each a round trip
// at the moment of the call, as the clock runs on between them.
//
// If a round trip fails the port is marked broken: reads return nothing, commands are
// dropped, and broken() tells the owner, which should stop. Portable (Linux and the
// firmware): no call allocates; the frame is received straight into a caller's buffer.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hal/port_wire.hpp"

namespace rig::control {

struct RemotePortStats {
  std::uint64_t requests = 0;           // round trips to the robot
  std::uint64_t steps = 0;              // of them Step (lockstep: one per tick)
  std::uint64_t round_trip_us = 0;      // [us] wall time in round trips, the robot's work
                                        // (physics, render, holds) included (transports
                                        // with a clock: RemoteHardwarePort)
  std::uint64_t max_round_trip_us = 0;  // [us]
};

class PortClient : public HardwarePort {
 public:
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
  // Lockstep: probes wait for the next Step (the truth log's action ends).
  bool has_pending_probes() const { return pending_probes_count_ > 0; }
  bool lockstep() const { return lockstep_; }
  // Whether an idle control host may hold the clock while it waits on the planner
  // (control_host/link_service.hpp): only on a lockstep clock of its own; a fleet's shared
  // clock (kReplySharedClock) would stop for every robot.
  bool may_hold_clock() const { return lockstep_ && !shared_clock_; }
  bool broken() const { return broken_; }
  const RemotePortStats& stats() const { return stats_; }

  // The port's battery-backed RAM (kPortNvBytes, PortOp::NvRead / NvWrite). false: the
  // round trip failed (the port is then broken) or the robot refused.
  bool nv_read(std::span<std::uint8_t, kPortNvBytes> out);
  // Writes `bytes` at `offset` (offset + size <= kPortNvBytes; false otherwise, unsent).
  bool nv_write(std::size_t offset, std::span<const std::uint8_t> bytes);

 protected:
  PortClient() = default;
  // Hello: takes the robot's body, lockstep and clock flags. false with *wrong_version
  // (when given) the robot's version when it speaks another protocol, 0 when the round
  // trip failed.
  bool hello(std::uint32_t* wrong_version = nullptr);

  // One round trip over the transport: `req` (and `payload`, bytes that follow it) out,
  // `reply` and the bytes after it into `after` (*after_bytes: how many came) back.
  // serve_while_waiting: the waits (WaitUntil, Step), which end the executive's tick, let
  // the owner serve its link meanwhile; calls inside a tick do not. false: the transport
  // failed or the reply is not a reply to `req` (the caller marks the port broken).
  virtual bool transfer(const PortRequest& req, std::span<const std::uint8_t> payload,
                        PortReply& reply, std::span<std::uint8_t> after, std::size_t* after_bytes,
                        bool serve_while_waiting) = 0;
  void note_round_trip(std::uint64_t us);
  void mark_broken() { broken_ = true; }

 private:
  bool call(const PortRequest& req, PortReply& reply, std::span<std::uint8_t> after = {},
            std::size_t* after_bytes = nullptr, bool serve_while_waiting = false,
            std::span<const std::uint8_t> payload = {});
  void send_probe(const PortProbe& p);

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
