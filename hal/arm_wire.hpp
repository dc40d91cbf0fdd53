// arm_wire: the Manipulator (manipulator.hpp) carried over a local socket, so the arm
// (firmware_sim's `arm` process, which holds the true world) and the control host are
// separate processes: killing the control host leaves the arm and what it did where they
// are. One SOCK_SEQPACKET connection on the abstract Unix socket "\0rig-arm-<name>"; one
// ArmRequest datagram per exchange, answered by one ArmReply (its facts truncated to
// facts_length bytes on the wire). Host byte order (both ends are this project's binaries
// on one machine); version and sizes are checked on every request.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include "hal/manipulator.hpp"

namespace rig::control {

constexpr std::uint32_t kArmWireVersion = 1;

enum class ArmOp : std::uint8_t { Apply = 1, Query = 2 };

struct ArmRequest {
  std::uint32_t version = kArmWireVersion;
  ArmOp op = ArmOp::Query;
  std::uint8_t action_length = 0;
  std::uint16_t reserved = 0;
  std::uint32_t primitive = 0;
  char action[kMaxArmActionText]{};
};

struct ArmReply {
  std::uint32_t version = kArmWireVersion;
  ArmStatus status = ArmStatus::Broken;
  std::uint8_t applied = 0;
  std::uint16_t facts_length = 0;
  std::uint32_t last = 0;
  char facts[kMaxArmFactsText]{};
};
constexpr std::size_t kArmReplyHeader = offsetof(ArmReply, facts);

static_assert(std::is_trivially_copyable_v<ArmRequest>);
static_assert(std::is_trivially_copyable_v<ArmReply>);
static_assert(kMaxArmFactsText <= 0xffff);

// The abstract socket "\0rig-arm-<name>": fills `sa`, returns its length (0: name too long).
socklen_t arm_socket_address(const std::string& name, sockaddr_un& sa);

}  // namespace rig::control

namespace rig::control {

// The serving end's half: answers one request of `bytes` bytes from `arm` into `reply`;
// returns the reply's bytes on the wire (the header plus facts_length). A request of the
// wrong size or version, or an action longer than its field, is answered Refused with the
// reason as its facts text and never reaches the arm.
std::size_t serve_arm_request(Manipulator& arm, const ArmRequest& request, std::size_t bytes, ArmReply& reply);

}  // namespace rig::control
