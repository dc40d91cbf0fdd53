// RemoteHardwarePort: the control host's HardwarePort when the robot body runs in another
// process (firmware_sim's `robot`), over the port_wire protocol.
//
// Real-time contract: after connect(), every call is one request/reply round trip on a
// local socket and allocates nothing (the frame is received straight into the caller's
// buffer). If the robot process goes away, the port is marked broken: reads return
// nothing, commands are dropped, and broken() tells the owner, which should stop.
#pragma once

#include <optional>
#include <string>

#include "control_host/port_wire.hpp"

namespace rig::control {

struct RemotePortStats {
  std::uint64_t requests = 0;           // round trips to the robot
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

  bool broken() const { return broken_; }
  const RemotePortStats& stats() const { return stats_; }

 private:
  explicit RemoteHardwarePort(int fd) : fd_(fd) {}
  // One round trip; `pixels` (may be empty) receives what follows the reply. false: broken.
  bool call(const PortRequest& req, PortReply& reply, std::span<std::uint8_t> pixels = {});

  int fd_ = -1;
  bool broken_ = false;
  BodyDescription body_{};
  EncoderCounts last_encoders_{};
  RemotePortStats stats_{};
};

}  // namespace rig::control
