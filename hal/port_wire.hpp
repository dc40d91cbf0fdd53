// port_wire: the HardwarePort (hardware_port.hpp) carried over a local socket, so the
// robot body (firmware_sim's `robot` process) and the control host are separate processes
// — as the PDP-12 and its devices were separate machines. Killing the control host leaves
// the robot and its world where they are; a restarted control host connects again.
//
// Transports (hal/local_socket.hpp has the Linux addresses):
// - datagrams: one SOCK_SEQPACKET connection on the abstract Unix socket
//   "\0rig-port-<name>" (abstract, because the CAN test VM cannot bind sockets on its
//   shared filesystem). One PortRequest datagram per exchange, answered by one PortReply
//   datagram; a ReadFrame or Step reply carries the pixels right after the PortReply.
// - a byte stream: the firmware's robot UART (control_host/board/), which QEMU connects to
//   the SOCK_STREAM socket "\0rig-port-serial-<name>". Each message is one frame: the two
//   bytes of kPortFrameMagic, the payload's length (uint16, little-endian), the payload —
//   exactly what one datagram holds.
// Both ends are this project's code on little-endian machines (x86-64, the Cortex-M), so
// the structs travel in that byte order; the layouts are asserted below for both
// compilers, and kPortWireVersion and the struct sizes are checked at Hello.
//
// NvRead / NvWrite: the port's battery-backed RAM, kPortNvBytes that survive the control
// computer's power loss while the robot (its battery) lives. The firmware keeps its core
// memory there (control_host/core_image.hpp); the Linux control host keeps it in a file.
//
// Version 2 adds Step, the whole port traffic of one lockstep tick in one round trip: the
// tick's probes and wheel command, then wait-until, then the clock, encoders and frame
// read at the new time. It is exactly the call sequence probe* → set_wheel_command →
// wait_until_us → now_us → read_encoders → read_camera_frame, so a lockstep run over Step
// is the same run as over the single ops. The single ops stay (real time uses them, and
// a version 1 client is still served: its request is the version 2 request without the
// fields after `wheels`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "hal/hardware_port.hpp"

namespace rig::control {

constexpr std::uint32_t kPortWireVersion = 2;
constexpr std::uint32_t kPortWireVersionV1 = 1;  // still served: no Step, no probes in a request

enum class PortOp : std::uint8_t {
  Hello = 1,         // -> PortReply.body (describe()), version and sizes
  ReadFrame = 2,     // max_frame_bytes -> ok, frame, then the pixels
  ReadEncoders = 3,  // -> encoders
  SetWheels = 4,     // wheels -> (ack)
  Now = 5,           // -> t_us
  WaitUntil = 6,     // t_us -> t_us once the port clock reached it
  Probe = 7,         // probe_event, action_id, action, probe_ok -> (ack)
  Step = 8,          // v2: probes[probe_count], wheels, t_us, max_frame_bytes -> t_us,
                     //     encoders, frame (+ kReplyFrame), then the pixels
  NvRead = 9,        // v2: -> the kPortNvBytes of battery-backed RAM after the reply
  NvWrite = 10,      // v2: max_frame_bytes (1..kPortNvBytes) bytes after the request, to
                     //     the RAM at offset t_us (offset + count <= kPortNvBytes) -> (ack)
};

// The port's battery-backed RAM [bytes]: all zero until first written.
constexpr std::size_t kPortNvBytes = 512;

// PortReply.flags bits.
constexpr std::uint16_t kReplyLockstep = 1;  // Hello: the robot's clock moves only at
                                             // WaitUntil/Step (its time scale is 0)
constexpr std::uint16_t kReplyFrame = 2;     // Step: a frame follows (frame is valid)
constexpr std::uint16_t kReplySharedClock = 4;  // Hello: the lockstep clock is shared by a
                                                // fleet (firmware_sim/fleet.hpp): it moves only
                                                // when every robot's control host waits, so an
                                                // idle control host must go on ticking, never
                                                // hold it (it would freeze every robot)

// One probe carried in a Step request (the single Probe op's fields).
struct PortProbe {
  std::uint8_t event = 0;   // ProbeEvent
  std::uint8_t action = 0;  // route::Action
  std::uint8_t ok = 0;
  std::uint8_t reserved = 0;
  std::uint16_t action_id = 0;
};

// At most this many probes ride in one Step: a tick drops one at an action's start and one
// at its end, so 4 leaves room; a port with more pending sends the oldest as Probe ops.
constexpr std::size_t kMaxStepProbes = 4;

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
  // Version 2 from here on (a version 1 request ends above).
  std::uint32_t probe_count = 0;  // Step: probes[0..probe_count) are applied first, in order
  std::uint32_t reserved2 = 0;
  PortProbe probes[kMaxStepProbes]{};
};

// The size of a version 1 PortRequest: the version 2 one up to its new fields.
constexpr std::size_t kPortRequestBytesV1 = offsetof(PortRequest, probe_count);

struct PortReply {
  PortOp op = PortOp::Hello;
  std::uint8_t ok = 0;
  std::uint16_t flags = 0;  // kReply* bits (version 1 had this as reserved, always 0)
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
static_assert(kPortRequestBytesV1 == 32, "the version 1 request layout is fixed");

// The layouts both compilers must agree on (x86-64 SysV and the Cortex-M's AAPCS align
// 8-byte fields alike): a changed struct fails the build on both, not the Hello at run time.
static_assert(sizeof(PortRequest) == 64 && offsetof(PortRequest, probes) == 40);
static_assert(sizeof(PortReply) == 136 && offsetof(PortReply, encoders) == 120);


// Stream framing: magic, length (little-endian), payload.
constexpr std::uint8_t kPortFrameMagic[2] = {'R', 'P'};
constexpr std::size_t kPortFrameHeaderBytes = 4;
// The longest payload a frame carries: a reply with the largest camera frame.
constexpr std::size_t kPortFrameMaxPayload = 0xFFFF;

inline void port_frame_header(std::size_t payload_bytes, std::uint8_t out[kPortFrameHeaderBytes]) {
  out[0] = kPortFrameMagic[0];
  out[1] = kPortFrameMagic[1];
  out[2] = static_cast<std::uint8_t>(payload_bytes & 0xFF);
  out[3] = static_cast<std::uint8_t>(payload_bytes >> 8);
}
// The payload length a header announces; nullopt when it is not a frame's header (the
// stream is out of step: the peer must drop the connection, there is no resynchronising
// on a local line).
inline std::optional<std::size_t> port_frame_length(const std::uint8_t header[kPortFrameHeaderBytes]) {
  if (header[0] != kPortFrameMagic[0] || header[1] != kPortFrameMagic[1]) return std::nullopt;
  return static_cast<std::size_t>(header[2]) | static_cast<std::size_t>(header[3]) << 8;
}

}  // namespace rig::control
