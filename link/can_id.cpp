#include "link/can_id.hpp"

namespace rig::link {

std::optional<MsgType> msg_type_from_code(std::uint8_t code) {
  switch (code) {
    case 0x00: case 0x01: case 0x02: case 0x03: case 0x04:
    case 0x08: case 0x09: case 0x0A: case 0x0B:
    case 0x10: case 0x18: case 0x1F:
      return static_cast<MsgType>(code);
    default:
      return std::nullopt;
  }
}

std::string_view msg_type_name(MsgType t) {
  switch (t) {
    case MsgType::Ack: return "ack";
    case MsgType::Cancel: return "cancel";
    case MsgType::CancelConfirm: return "cancel-confirm";
    case MsgType::Auth: return "auth";
    case MsgType::ActionAssign: return "action-assign";
    case MsgType::ActionRequest: return "action-request";
    case MsgType::ExecReport: return "exec-report";
    case MsgType::ResyncState: return "resync-state";
    case MsgType::Heartbeat: return "heartbeat";
    case MsgType::Segment: return "segment";
    case MsgType::BlockAck: return "block-ack";
    case MsgType::SegmentData: return "segment-data";
  }
  return "?";
}

std::optional<CanIdFields> decode_can_id(std::uint32_t std_id) {
  if (std_id > kStdIdMask || (std_id & kRigIdBit)) return std::nullopt;
  const auto type = msg_type_from_code(static_cast<std::uint8_t>(std_id >> 5));
  const auto node = static_cast<std::uint8_t>(std_id & 0x0F);
  if (!type || node == kReservedNodeId) return std::nullopt;
  return CanIdFields{*type, static_cast<Direction>((std_id >> 4) & 1), node};
}

}  // namespace rig::link
