// can_id: the rig's 11-bit CAN identifier layout (PROTOCOL.md §2).
//
//   bit  10     9..8        7..5        4       3..0
//       [ 0 ][ priority ][ type ][ direction ][ node ]
//
//   - bit 10 is 0 for every rig frame: the rig owns 0x000..0x3FF and leaves 0x400..0x7FF to
//     other devices on the same bus (one kernel filter covers the whole rig range).
//   - priority class 0 (highest, wins arbitration) .. 3; fixed per message type.
//   - type: 3 bits within the class; priority<<3 | type is the 5-bit message code.
//   - direction 0 = Down (planner -> control host), 1 = Up (control host -> planner).
//   - node: the control host's node id, 1..15 (0 is reserved). The planner is the one node
//     at the other end of every session, so it needs no field of its own: a session is
//     (planner, control host n) and both directions carry n, as ODrive's node_id<<5|cmd_id.
//
// Everything here is constexpr and allocation-free.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace rig::link {

enum class Direction : std::uint8_t { Down = 0, Up = 1 };  // Down: planner -> control host

// 5-bit message codes: priority class in the upper two bits. Values are protocol: append only.
enum class MsgType : std::uint8_t {
  Ack = 0x00,            // P0: session acknowledgement (cumulative + selective)
  Cancel = 0x01,         // P0: planner retracts not-yet-executed actions
  CancelConfirm = 0x02,  // P0: control host says which of them it retracted
  BlockAck = 0x03,       // P0: receiver of a large message: which frames of a block it holds
  Auth = 0x04,           // P0: the MAC of the frame its sender sent just before it (§11)
  ActionAssign = 0x08,   // P1: one DEQ_E pair (state, action)
  ActionRequest = 0x09,  // P1: control host asks for more actions
  ExecReport = 0x0A,     // P1: result of one executed action
  ResyncState = 0x0B,    // P1: control host's pose estimate after a session reset
  Heartbeat = 0x10,      // P2: liveness + session epochs (unsequenced)
  Segment = 0x18,        // P3: the start frame of a large message (map/plan update, text)
  SegmentData = 0x1F,    // P3: 7 payload bytes of a large message (unsequenced, no crc8)
};

constexpr std::uint8_t kMaxNodeId = 15;       // control hosts are 1..15
constexpr std::uint8_t kReservedNodeId = 0;   // never on the bus

constexpr std::uint32_t kRigIdBit = 0x400;    // set: not a rig frame
constexpr std::uint32_t kStdIdMask = 0x7FF;

constexpr std::uint8_t priority_class(MsgType t) { return static_cast<std::uint8_t>(t) >> 3; }

// Known message codes only; nullopt for a free slot in the table.
std::optional<MsgType> msg_type_from_code(std::uint8_t code);
std::string_view msg_type_name(MsgType t);  // "ack", "action-assign", ...

constexpr std::uint32_t make_can_id(MsgType t, Direction d, std::uint8_t node) {
  return (static_cast<std::uint32_t>(t) << 5) | (static_cast<std::uint32_t>(d) << 4) |
         (node & 0x0Fu);
}

// The fields of a rig id. decode_can_id() returns nullopt for ids outside the rig range
// (bit 10 set), unknown message codes, and the reserved node 0.
struct CanIdFields {
  MsgType type;
  Direction direction;
  std::uint8_t node;
};
std::optional<CanIdFields> decode_can_id(std::uint32_t std_id);

// Kernel receive filters (struct can_filter semantics: a frame matches when
// (frame_id & mask) == (id & mask)). The masks include CAN_EFF_FLAG and CAN_RTR_FLAG
// (same bit values as <linux/can.h>) so extended and remote frames never match; the
// SocketCAN transport can pass these values to CAN_RAW_FILTER unchanged.
constexpr std::uint32_t kCanEffFlag = 0x80000000u;
constexpr std::uint32_t kCanRtrFlag = 0x40000000u;

struct RxFilter {
  std::uint32_t id;
  std::uint32_t mask;
};

// Every rig frame, both directions, all nodes (tools, candump-like observers).
constexpr RxFilter kRigRxFilter{0x000, kCanEffFlag | kCanRtrFlag | kRigIdBit};
// What the planner listens to: Up frames from every control host.
constexpr RxFilter kPlannerRxFilter{0x010, kCanEffFlag | kCanRtrFlag | kRigIdBit | 0x010};
// A planner that keeps one socket per control host: Up frames of `node` only (the kernel
// then does the demultiplexing between sessions).
constexpr RxFilter planner_rx_filter(std::uint8_t node) {
  return {0x010u | (node & 0x0Fu), kCanEffFlag | kCanRtrFlag | kRigIdBit | 0x01F};
}
// What control host `node` listens to: Down frames addressed to it.
constexpr RxFilter control_host_rx_filter(std::uint8_t node) {
  return {static_cast<std::uint32_t>(node & 0x0Fu),
          kCanEffFlag | kCanRtrFlag | kRigIdBit | 0x01F};
}

}  // namespace rig::link
