// port_wire: the HardwarePort (hardware_port.hpp) carried over a local socket, so the
// robot body (firmware_sim's `robot` process) and the control host are separate processes
// — as the PDP-12 and its devices were separate machines. Killing the control host leaves
// the robot and its world where they are; a restarted control host connects again.
//
// Transport: one SOCK_SEQPACKET connection on the abstract Unix socket "\0rig-port-<name>"
// (abstract, because the CAN test VM cannot bind sockets on its shared filesystem). One
// PortRequest datagram per call, answered by one PortReply datagram; a ReadFrame reply
// carries the pixels right after the PortReply. Both ends are this project's binaries on
// the same machine, so the structs travel in host byte order; kPortWireVersion and the
// struct sizes are checked at Hello and a mismatch is refused.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>

#include "control_host/hardware_port.hpp"

namespace rig::control {

constexpr std::uint32_t kPortWireVersion = 1;

enum class PortOp : std::uint8_t {
  Hello = 1,         // -> PortReply.body (describe()), version and sizes
  ReadFrame = 2,     // max_frame_bytes -> ok, frame, then the pixels
  ReadEncoders = 3,  // -> encoders
  SetWheels = 4,     // wheels -> (ack)
  Now = 5,           // -> t_us
  WaitUntil = 6,     // t_us -> t_us once the port clock reached it
  Probe = 7,         // probe_event, action_id, action, probe_ok -> (ack)
};

struct PortRequest {
  PortOp op = PortOp::Hello;
  std::uint8_t probe_event = 0;
  std::uint8_t action = 0;
  std::uint8_t probe_ok = 0;
  std::uint16_t action_id = 0;
  std::uint16_t reserved = 0;
  std::uint32_t version = kPortWireVersion;
  std::uint32_t max_frame_bytes = 0;
  std::uint64_t t_us = 0;
  WheelCommand wheels{};
};

struct PortReply {
  PortOp op = PortOp::Hello;
  std::uint8_t ok = 0;
  std::uint16_t reserved = 0;
  std::uint32_t version = kPortWireVersion;
  std::uint32_t request_size = sizeof(PortRequest);
  std::uint32_t reply_size = 0;  // set to sizeof(PortReply) by the server
  std::uint64_t t_us = 0;
  BodyDescription body{};
  FrameInfo frame{};
  EncoderCounts encoders{};
};

static_assert(std::is_trivially_copyable_v<PortRequest>);
static_assert(std::is_trivially_copyable_v<PortReply>);

// "\0rig-port-<name>" as a sockaddr_un path of the returned length (for bind/connect).
inline std::string port_socket_address(const std::string& name) {
  return std::string(1, '\0') + "rig-port-" + name;
}

}  // namespace rig::control
