// port_wire: the HardwarePort (hardware_port.hpp) carried over a local socket, so the
// robot body (firmware_sim's `robot` process) and the control host are separate processes
// — as the PDP-12 and its devices were separate machines. Killing the control host leaves
// the robot and its world where they are; a restarted control host connects again.
//
// Transport: one SOCK_SEQPACKET connection on the abstract Unix socket "\0rig-port-<name>"
// (abstract, because the CAN test VM cannot bind sockets on its shared filesystem). One
// PortRequest datagram per exchange, answered by one PortReply datagram; a ReadFrame or
// Step reply carries the pixels right after the PortReply. Both ends are this project's
// binaries on the same machine, so the structs travel in host byte order; kPortWireVersion
// and the struct sizes are checked at Hello and a mismatch is refused.
//
// Version 2 adds Step, the whole port traffic of one lockstep tick in one round trip: the
// tick's probes and wheel command, then wait-until, then the clock, encoders and frame
// read at the new time. It is exactly the call sequence probe* → set_wheel_command →
// wait_until_us → now_us → read_encoders → read_camera_frame, so a lockstep run over Step
// is the same run as over the single ops. The single ops stay (real time uses them, and
// a version 1 client is still served: its request is the version 2 request without the
// fields after `wheels`).
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <cstddef>
#include <cstdint>
#include <string>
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
};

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

// The abstract socket "\0rig-port-<name>" as an address for bind/connect: fills `sa` and
// returns its length, or 0 when the name is too long for a sockaddr_un.
socklen_t port_socket_address(const std::string& name, sockaddr_un& sa);

// A SOCK_SEQPACKET connection to `sa`, retried every 50 ms for timeout_ms while nobody
// listens there (the serving process may start later). The fd, or -1 with *error set to
// the reason ("socket: ..." or the last connect's strerror text).
int connect_local_socket(const sockaddr_un& sa, socklen_t len, int timeout_ms, std::string* error);

}  // namespace rig::control
