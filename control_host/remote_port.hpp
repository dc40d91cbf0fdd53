// RemoteHardwarePort: the control host's HardwarePort on Linux when the robot body runs in
// another process (firmware_sim's `robot`): the port wire (PortClient, port_client.hpp)
// over a SOCK_SEQPACKET Unix socket.
//
// Real-time contract: after connect(), no call allocates, and every call that goes to the
// robot is one request/reply round trip on a local socket (the frame is received straight
// into a caller's buffer). If the robot process goes away, the port is marked broken.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "control_host/port_client.hpp"

namespace rig::control {

class RemoteHardwarePort final : public PortClient {
 public:
  // Connects to the robot named `name`, retrying for up to timeout_ms (the robot may start
  // after the control host). nullopt with *error on failure or a version mismatch.
  static std::optional<RemoteHardwarePort> connect(const std::string& name, int timeout_ms,
                                                   std::string* error);
  RemoteHardwarePort(RemoteHardwarePort&& other) noexcept;
  RemoteHardwarePort& operator=(RemoteHardwarePort&&) = delete;
  RemoteHardwarePort(const RemoteHardwarePort&) = delete;
  ~RemoteHardwarePort() override;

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

 private:
  explicit RemoteHardwarePort(int fd) : fd_(fd) {}
  bool transfer(const PortRequest& req, std::span<const std::uint8_t> payload, PortReply& reply,
                std::span<std::uint8_t> after, std::size_t* after_bytes, bool serve_while_waiting) override;
  // Blocks until fd_ is readable, running wait_service_ meanwhile (set_wait_service).
  void await_reply();

  int fd_ = -1;
  int wake_fd_ = -1;
  int wake_period_ms_ = 0;
  std::function<void()> wait_service_;
};

}  // namespace rig::control
