// messages: the frame codec of the link protocol — every message type, byte for byte as
// PROTOCOL.md §3 gives it. Stateless and allocation-free: encode_* fill a CanFrame, and
// decode_frame() checks id, length, CRC-8 and field ranges and returns a typed error for
// anything else. Session checks (is it for me, is the epoch tag current, is the sequence
// number in the window) belong to LinkEndpoint (session.hpp), which uses the same error enum.
//
// Frame shapes (n = frame length, 1..8):
//   sequenced  [tag:2|seq:6] [payload ...] [crc8]    ActionAssign, ActionRequest, ExecReport,
//                                                    Cancel, CancelConfirm, ResyncState, Segment
//   ack        [tag:2|next:6] [selective lo] [selective hi] [crc8]
//   heartbeat  [epoch lo hi] [peer epoch lo hi] [status] [crc8]
//   block ack  [tag:2|tid:2|000|restart:1] [block] [have 3 bytes] [bcrc lo hi] [crc8]
//   data       [blk:2|req:1|idx:5] [1..7 payload bytes]     SegmentData: the one frame with
//                                                           no crc8 (PROTOCOL.md §12)
// crc8 (crc.hpp) covers the 11-bit id as two bytes (id>>8, id&0xFF) followed by data[0..n-2].
// Multi-byte fields are little-endian.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <variant>

#include "link/can_frame.hpp"
#include "link/can_id.hpp"
#include "link/wire_layout.hpp"
#include "route/route.hpp"

namespace rig::link {

// ---- sequence header ------------------------------------------------------------------
constexpr std::uint8_t kSeqModulus = 64;  // 6-bit sequence numbers
// The session tag: two bits that change whenever either end restarts with a new epoch, so a
// frame of a previous session is recognised and dropped. Epochs are 16-bit, 0 = unknown.
constexpr std::uint8_t session_tag(std::uint16_t planner_epoch, std::uint16_t host_epoch) {
  return static_cast<std::uint8_t>((planner_epoch + host_epoch) & 0x3u);
}
struct SeqHeader {
  std::uint8_t tag = 0;  // 0..3
  std::uint8_t seq = 0;  // 0..63
  friend constexpr bool operator==(const SeqHeader&, const SeqHeader&) = default;
};

// ---- application (control) messages: each one classic frame ---------------------------
using ActionId = std::uint16_t;                 // 11 bits on the wire
constexpr ActionId kActionIdModulus = wire::kActionIdMask + 1;  // action ids wrap mod 2048
// Application rule (not checked by the codec): after an execution report that failed for
// id k, the planner's next new action has an id beyond k + kFailureIdGap, and it never has
// more than kMaxUnreportedActions actions handed out and unreported. So an ActionAssign the
// control host receives after reporting the failure with an id in (k, k + kFailureIdGap]
// was planned before the planner knew of the failure: it is stale and is dropped, even
// when it arrives late (lost and resent); the Cancel that follows it is answered as done.
constexpr ActionId kFailureIdGap = 32;
constexpr std::size_t kMaxUnreportedActions = 24;
static_assert(kMaxUnreportedActions < kFailureIdGap);
constexpr std::uint32_t kMaxCoord = 0xFFFF;     // x, y are 16-bit in ActionAssign/ResyncState
// Where the robot stands along its heading, relative to the last decision point (signed:
// negative = behind it, after turning round past it). Two's complement in centimetres:
// 15 bits in ExecReport, 13 bits in ResyncState (PROTOCOL.md §3.3). The make_* helpers
// saturate a larger value and mark the position untrusted; the encoders refuse it.
constexpr std::int16_t kMaxReportDisplacement_cm = 16383;    // +163.83 m
constexpr std::int16_t kMinReportDisplacement_cm = -16384;   // -163.84 m
constexpr std::int16_t kMaxResyncDisplacement_cm = 4095;     // +40.95 m
constexpr std::int16_t kMinResyncDisplacement_cm = -4096;    // -40.96 m

// Control host -> planner: "I can take `want` more actions; my queue has `free_slots`".
struct ActionRequestMsg {
  std::uint8_t want = 0;
  std::uint8_t free_slots = 0;
  friend bool operator==(const ActionRequestMsg&, const ActionRequestMsg&) = default;
};

// Planner -> control host: one DEQ_E pair, the planned state S(x, y, dir) and the action to
// execute from it. Actions are executed in action-id order.
struct ActionAssignMsg {
  ActionId action_id = 0;
  route::Action action = route::Action::Stop;
  route::State state;  // x, y in 0..65535
  friend bool operator==(const ActionAssignMsg&, const ActionAssignMsg&) = default;
};

// Control host -> planner: what happened to action `action_id`. ok() iff reason == None.
// The last decision point is sent RELATIVE to the cell of the action's assigned state (one
// frame has no room for two absolute 16-bit coordinates besides everything else); the
// planner holds that state in DEQ_E until the report arrives. Offsets are -127..127 cells;
// dp_dx = dp_dy = -128 (kFarDecisionPoint) means "further away: the absolute position
// follows in the next ResyncStateMsg". See make_exec_report.
constexpr std::int8_t kFarDecisionPoint = -128;
struct ExecReportMsg {
  ActionId action_id = 0;
  route::FailReason reason = route::FailReason::None;
  std::int8_t dp_dx = 0;  // last decision point - action state cell [cells]
  std::int8_t dp_dy = 0;
  route::Dir heading = route::Dir::N;
  // Signed displacement along `heading` from the last decision point [cm],
  // kMinReportDisplacement_cm..kMaxReportDisplacement_cm.
  std::int16_t displacement_cm = 0;
  bool position_untrusted = false;  // the executor cannot vouch for where it stands
  bool ok() const { return reason == route::FailReason::None; }
  bool far_decision_point() const {
    return dp_dx == kFarDecisionPoint && dp_dy == kFarDecisionPoint;
  }
  friend bool operator==(const ExecReportMsg&, const ExecReportMsg&) = default;
};

// Planner -> control host: retract actions first_action_id .. first_action_id+count-1
// (mod 2048; the newest end of DEQ_E after backtracking). count 1..255.
struct CancelMsg {
  ActionId first_action_id = 0;
  std::uint8_t count = 0;
  friend bool operator==(const CancelMsg&, const CancelMsg&) = default;
};

// Control host -> planner: answer to a Cancel. The retracted actions are the LAST
// `cancelled` of the requested range (the earlier ones had started or finished).
struct CancelConfirmMsg {
  ActionId first_action_id = 0;
  std::uint8_t count = 0;
  std::uint8_t cancelled = 0;  // <= count
  friend bool operator==(const CancelConfirmMsg&, const CancelConfirmMsg&) = default;
};

// Control host -> planner, after a session reset (LinkEvent::PeerRestarted or its own
// restart): where the robot believes it is, so the planner can resume from S(?, y, dir).
struct ResyncStateMsg {
  route::Cell last_decision_point;            // x, y in 0..65535
  route::Dir heading = route::Dir::N;
  // Signed displacement along `heading` from the decision point [cm],
  // kMinResyncDisplacement_cm..kMaxResyncDisplacement_cm.
  std::int16_t displacement_cm = 0;
  bool position_untrusted = false;
  friend bool operator==(const ResyncStateMsg&, const ResyncStateMsg&) = default;
};

using AppMessage = std::variant<ActionRequestMsg, ActionAssignMsg, ExecReportMsg, CancelMsg,
                                CancelConfirmMsg, ResyncStateMsg>;
MsgType type_of(const AppMessage& m);
// The direction a message type travels in; Ack, Heartbeat and Segment go both ways.
bool allowed_direction(MsgType t, Direction d);

// Builds the wire form of a route::ExecReport for an action assigned at `action_cell`.
// Never undefined for any input: coordinates are compared in 64 bits, a displacement that
// is not finite or does not fit is saturated (0 for NaN) and the position marked untrusted.
enum class ExecReportFit : std::uint8_t {
  Fits,              // `out` says it all
  FarDecisionPoint,  // `out` carries kFarDecisionPoint: send make_resync(report) right after it
  Invalid,           // not sendable (out untouched): ok contradicts reason, bad id or enum
};
ExecReportFit make_exec_report(ActionId id, const route::ExecReport& report,
                               route::Cell action_cell, ExecReportMsg& out);
// Precondition: !m.far_decision_point() (then the decision point comes from the ResyncState).
route::ExecReport to_route_report(const ExecReportMsg& m, route::Cell action_cell);
// The ResyncState for a present-state estimate. false (out untouched) when no frame can
// carry it: a decision point outside 0..65535 or a heading out of range. The displacement
// saturates as in make_exec_report.
bool make_resync(const route::ExecReport& present, ResyncStateMsg& out);
// Completes a far ExecReport from the ResyncState that followed it: decision point from
// the resync; reason, heading and displacement from the report (the finer field); the
// position is untrusted if either says so.
route::ExecReport complete_far_report(const ExecReportMsg& m, const ResyncStateMsg& where);

// ---- session frames ---------------------------------------------------------------------
enum class NodeStatus : std::uint8_t { Starting = 0, Ready = 1, Executing = 2, Fault = 3 };
constexpr int kNodeStatusCount = 4;
std::string_view node_status_name(NodeStatus s);

struct HeartbeatMsg {
  std::uint16_t epoch = 0;       // sender's epoch, never 0
  std::uint16_t peer_epoch = 0;  // the epoch the sender knows of its peer; 0 = none yet
  NodeStatus status = NodeStatus::Starting;
  friend bool operator==(const HeartbeatMsg&, const HeartbeatMsg&) = default;
};

// Acknowledges the peer's stream: every seq before `next_expected` arrived, and bit i of
// `selective` says seq next_expected+1+i arrived (buffered out of order).
struct AckMsg {
  std::uint8_t tag = 0;
  std::uint8_t next_expected = 0;  // 0..63
  std::uint16_t selective = 0;
  friend bool operator==(const AckMsg&, const AckMsg&) = default;
};

// The Auth frame (PROTOCOL.md §11): sent right after every heartbeat, ack and sequenced
// frame when the link is authenticated; `mac` is the truncated MAC (auth.hpp) of that frame,
// whose message code and the low 3 bits of whose byte 0 it repeats (so that a frame and
// an Auth frame that do not belong together are told apart without the MAC). Unsequenced,
// 8 bytes: [low3:3 | for_code:5] [mac 6] [crc8].
constexpr std::size_t kMacBytes = 6;  // 48-bit truncated MAC
using Mac = std::array<std::uint8_t, kMacBytes>;
struct AuthMsg {
  std::uint8_t for_code = 0;  // MsgType of the authenticated frame, 5 bits
  std::uint8_t for_low3 = 0;  // its data[0] & 7
  Mac mac{};
  friend bool operator==(const AuthMsg&, const AuthMsg&) = default;
};

// ---- large (segmented) messages (PROTOCOL.md §12) ----------------------------------------
// LearnAssign and LearnReport: learning by experiment on the rig (learn_wire.hpp, PROTOCOL.md §13).
enum class LargeKind : std::uint8_t { MapUpdate = 1, PlanUpdate = 2, OperatorText = 3, LearnAssign = 4, LearnReport = 5 };
constexpr std::uint8_t kLargeKindMax = 5;
std::string_view large_kind_name(LargeKind k);
constexpr std::size_t kMaxLargeMessage = 4096;   // [bytes]
constexpr std::size_t kDataPayload = 7;          // payload bytes per SegmentData frame (classic CAN)
constexpr std::size_t kFdDataPayload = 63;       // ... on a CAN FD link (PROTOCOL.md §15)
constexpr std::size_t kBlockFrames = 24;         // SegmentData frames per block (one BlockAck)
// SegmentData frames of a message of `len` bytes, `payload` bytes per frame.
constexpr std::size_t data_frame_count(std::size_t len, std::size_t payload = kDataPayload) {
  return (len + payload - 1) / payload;
}
constexpr std::size_t block_count(std::size_t len, std::size_t payload = kDataPayload) {
  return (data_frame_count(len, payload) + kBlockFrames - 1) / kBlockFrames;
}
constexpr std::size_t kMaxBlocks = block_count(kMaxLargeMessage);  // 25
static_assert(kMaxBlocks <= 256, "the block number is one byte");
constexpr std::uint32_t kFullBlock = (1u << kBlockFrames) - 1;  // `have` of a full 24-frame block

// The Segment start frame, after the sequence header (the only Segment frame since issue 12):
//   [S=1|E|transfer:2|0000] [kind] [len lo] [len hi] [crc16 lo] [crc16 hi]
// E = 1 exactly for the empty message. S = 0 is `bad-field`.
struct SegmentMsg {
  bool end = false;              // the message is empty (nothing follows)
  std::uint8_t transfer_id = 0;  // 0..3, increments per large message
  LargeKind kind = LargeKind::MapUpdate;
  std::uint16_t total_len = 0;    // [bytes], 0..kMaxLargeMessage
  std::uint16_t message_crc = 0;  // crc16 over the whole payload
  friend bool operator==(const SegmentMsg&, const SegmentMsg&) = default;
};

// SegmentData: [block mod 4:2 | req:1 | index:5] [1..7 payload bytes]; no crc8, no tag. On
// a CAN FD link up to 63 payload bytes, the frame padded with zeros to a CAN FD length
// (§15): `len` is then the frame's length - 1, padding included (the receiver knows the
// message's length and checks the padding).
struct SegmentDataMsg {
  std::uint8_t block_mod4 = 0;  // block number mod 4
  bool request_ack = false;     // the sender asks for a BlockAck now
  std::uint8_t index = 0;       // frame within the block, 0..kBlockFrames-1
  std::uint8_t len = 0;         // payload bytes, 1..7 (CAN FD: 1..63)
  std::array<std::uint8_t, kFdDataPayload> bytes{};
  friend bool operator==(const SegmentDataMsg&, const SegmentDataMsg&) = default;
};

// BlockAck: [tag:2|tid:2|000|restart:1] [block] [have 24 bits LE] [bcrc lo hi] [crc8].
struct BlockAckMsg {
  std::uint8_t tag = 0;
  std::uint8_t transfer_id = 0;
  bool restart = false;          // message CRC failed: send it again from block 0
  std::uint8_t block = 0;        // 0..kMaxBlocks-1
  std::uint32_t have = 0;        // bit i: frame i of the block is held (24 bits)
  std::uint16_t block_crc = 0;   // crc16 of the held block when complete, else 0
  friend bool operator==(const BlockAckMsg&, const BlockAckMsg&) = default;
};

// ---- errors: why a received frame was dropped -------------------------------------------
// The first group is found by decode_frame(); the second by LinkEndpoint. LinkCounters keeps
// one counter per value. Values are stable (tools print them): append only.
enum class FrameError : std::uint8_t {
  None = 0,
  NotRigFrame,     // extended, remote or error frame, or id bit 10 set
  UnknownType,     // message code not in the table
  ReservedNode,    // node field 0
  WrongDirection,  // e.g. an ActionAssign travelling Up
  WrongLength,     // DLC not what the type requires
  BadCrc,          // crc8 mismatch (corruption)
  BadField,        // enum or range out of bounds (action 7, epoch 0, cancelled > count, ...)
  // endpoint (session) checks:
  NotForMe,        // another node's id, or our own direction echoed back
  StaleSession,    // tag (or heartbeat epoch) of a previous session
  NotUp,           // sequenced frame or ack before the session is up
  OutOfWindow,     // sequence number / ack outside the window
  BadSegment,      // reassembly rejected it (see ReassemblyError)
  // authenticated link (PROTOCOL.md §11):
  BadMac,          // the Auth frame after it carries another MAC: forged, altered or replayed
  MissingMac,      // another frame came before its Auth frame (no MAC, or lost)
  UnexpectedMac,   // an Auth frame with no frame waiting for it, or on a link without a key
  Count
};
constexpr std::size_t kFrameErrorCount = static_cast<std::size_t>(FrameError::Count);
std::string_view frame_error_name(FrameError e);  // "bad-crc", ...

enum class EncodeError : std::uint8_t {
  None = 0,
  BadNode,         // not 1..15
  WrongDirection,
  OutOfRange,      // coordinate, id, count or distance does not fit its field
};

// ---- codec ------------------------------------------------------------------------------
struct DecodedFrame {
  MsgType type = MsgType::Heartbeat;
  Direction direction = Direction::Down;
  std::uint8_t node = 0;
  SeqHeader header;  // sequenced types only
  std::variant<AckMsg, HeartbeatMsg, SegmentMsg, AppMessage, AuthMsg, SegmentDataMsg, BlockAckMsg> body;
};

// All encoders are O(1), write exactly the PROTOCOL.md layout and set the crc8.
EncodeError encode_app(const AppMessage& m, Direction d, std::uint8_t node, SeqHeader h,
                       CanFrame& out);
EncodeError encode_ack(const AckMsg& m, Direction d, std::uint8_t node, CanFrame& out);
EncodeError encode_heartbeat(const HeartbeatMsg& m, Direction d, std::uint8_t node,
                             CanFrame& out);
EncodeError encode_auth(const AuthMsg& m, Direction d, std::uint8_t node, CanFrame& out);
EncodeError encode_segment(const SegmentMsg& m, Direction d, std::uint8_t node, SeqHeader h,
                           CanFrame& out);
EncodeError encode_segment_data(const SegmentDataMsg& m, Direction d, std::uint8_t node,
                                CanFrame& out);  // no crc8 (PROTOCOL.md §12.1)
EncodeError encode_block_ack(const BlockAckMsg& m, Direction d, std::uint8_t node, CanFrame& out);

// O(1). Never trusts the input; on error `out` is unspecified.
FrameError decode_frame(const CanFrame& f, DecodedFrame& out);

// The crc8 a frame of this id and data should carry (over data[0..len-2]); for tools.
std::uint8_t frame_crc8(const CanFrame& f);

}  // namespace rig::link
