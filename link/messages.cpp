#include "link/messages.hpp"

#include <cmath>

#include "link/crc.hpp"
#include "link/wire_layout.hpp"

namespace rig::link {

namespace {

constexpr std::uint8_t kActionAssignLen = 8, kActionRequestLen = 4, kExecReportLen = 8,
                       kCancelLen = 5, kCancelConfirmLen = 6, kResyncLen = 8,
                       kHeartbeatLen = 6, kAckLen = 4, kSegmentFullLen = 8,
                       kAuthLen = 8, kBlockAckLen = 8;

void put16(CanFrame& f, int at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v & wire::kByteMask);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> wire::kByteBits);
}
std::uint16_t get16(const CanFrame& f, int at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << wire::kByteBits));
}

// Starts a frame: id, length, zeroed data.
void begin(CanFrame& f, MsgType t, Direction d, std::uint8_t node, std::uint8_t len) {
  f = CanFrame{};
  f.id = make_can_id(t, d, node);
  f.len = len;
}
void put_header(CanFrame& f, SeqHeader h) {
  f.data[0] = static_cast<std::uint8_t>(((h.tag & wire::kTagMask) << wire::kTagShift) | (h.seq & wire::kSeqMask));
}
void seal(CanFrame& f) { f.data[f.len - 1] = frame_crc8(f); }

// A signed value in the low `bits` bits of a field, two's complement. The caller has
// checked the range.
unsigned to_twos(std::int16_t v, unsigned bits) {
  return static_cast<unsigned>(v) & ((1u << bits) - 1u);
}
std::int16_t from_twos(unsigned field, unsigned bits) {
  const int v = static_cast<int>(field);
  return static_cast<std::int16_t>(v >= (1 << (bits - 1)) ? v - (1 << bits) : v);
}

// Metres to whole centimetres within [lo, hi]. NaN gives 0, anything outside saturates;
// either way *clipped is set (the number on the wire is then not the robot's position).
std::int16_t saturate_cm(double m, std::int16_t lo, std::int16_t hi, bool* clipped) {
  const double cm = std::round(m * 100.0);
  if (std::isnan(cm)) {
    *clipped = true;
    return 0;
  }
  if (cm < lo || cm > hi) {
    *clipped = true;
    return cm < lo ? lo : hi;
  }
  return static_cast<std::int16_t>(cm);
}

// The id word of ActionAssign and ExecReport (wire_layout.hpp); `kind` is the action or
// the fail reason.
std::uint16_t id_word(ActionId action_id, unsigned kind, route::Dir heading) {
  return static_cast<std::uint16_t>(action_id | (kind << wire::kActionKindShift) |
                                    (static_cast<unsigned>(heading) << wire::kHeadingShift));
}

bool node_ok(std::uint8_t node) { return node >= 1 && node <= kMaxNodeId; }
bool dir_ok(route::Dir d) { return static_cast<unsigned>(d) <= 3; }
bool reason_ok(route::FailReason r) {
  return static_cast<unsigned>(r) <= static_cast<unsigned>(route::kLastFailReason);
}

std::uint8_t expected_length(MsgType t) {
  switch (t) {
    case MsgType::Ack: return kAckLen;
    case MsgType::Cancel: return kCancelLen;
    case MsgType::CancelConfirm: return kCancelConfirmLen;
    case MsgType::ActionAssign: return kActionAssignLen;
    case MsgType::ActionRequest: return kActionRequestLen;
    case MsgType::ExecReport: return kExecReportLen;
    case MsgType::ResyncState: return kResyncLen;
    case MsgType::Heartbeat: return kHeartbeatLen;
    case MsgType::Auth: return kAuthLen;
    case MsgType::Segment: return kSegmentFullLen;
    case MsgType::BlockAck: return kBlockAckLen;
    case MsgType::SegmentData: return 0;  // 2..8, no crc8: checked in decode_frame
  }
  return 0;
}

struct AppEncoder {
  CanFrame& f;
  Direction d;
  std::uint8_t node;
  SeqHeader h;

  EncodeError operator()(const ActionRequestMsg& m) {
    begin(f, MsgType::ActionRequest, d, node, kActionRequestLen);
    f.data[1] = m.want;
    f.data[2] = m.free_slots;
    return EncodeError::None;
  }
  EncodeError operator()(const ActionAssignMsg& m) {
    if (m.action_id >= kActionIdModulus || static_cast<int>(m.action) >= route::kActionCount ||
        !dir_ok(m.state.dir) ||
        m.state.x < 0 || m.state.y < 0 || m.state.x > static_cast<int>(kMaxCoord) ||
        m.state.y > static_cast<int>(kMaxCoord))
      return EncodeError::OutOfRange;
    begin(f, MsgType::ActionAssign, d, node, kActionAssignLen);
    put16(f, 1, id_word(m.action_id, static_cast<unsigned>(m.action), m.state.dir));
    put16(f, 3, static_cast<std::uint16_t>(m.state.x));
    put16(f, 5, static_cast<std::uint16_t>(m.state.y));
    return EncodeError::None;
  }
  EncodeError operator()(const ExecReportMsg& m) {
    if (m.action_id >= kActionIdModulus || !reason_ok(m.reason) || !dir_ok(m.heading) ||
        (m.dp_dx == kFarDecisionPoint) != (m.dp_dy == kFarDecisionPoint) ||
        m.displacement_cm < kMinReportDisplacement_cm || m.displacement_cm > kMaxReportDisplacement_cm)
      return EncodeError::OutOfRange;
    begin(f, MsgType::ExecReport, d, node, kExecReportLen);
    put16(f, 1, id_word(m.action_id, static_cast<unsigned>(m.reason), m.heading));
    f.data[3] = static_cast<std::uint8_t>(m.dp_dx);
    f.data[4] = static_cast<std::uint8_t>(m.dp_dy);
    put16(f, 5, static_cast<std::uint16_t>(to_twos(m.displacement_cm, wire::kReportDisplacementBits) |
                                           (m.position_untrusted ? wire::kReportUntrustedBit : 0u)));
    return EncodeError::None;
  }
  EncodeError operator()(const CancelMsg& m) {
    if (m.first_action_id >= kActionIdModulus || m.count == 0) return EncodeError::OutOfRange;
    begin(f, MsgType::Cancel, d, node, kCancelLen);
    put16(f, 1, m.first_action_id);
    f.data[3] = m.count;
    return EncodeError::None;
  }
  EncodeError operator()(const CancelConfirmMsg& m) {
    if (m.first_action_id >= kActionIdModulus || m.count == 0 || m.cancelled > m.count)
      return EncodeError::OutOfRange;
    begin(f, MsgType::CancelConfirm, d, node, kCancelConfirmLen);
    put16(f, 1, m.first_action_id);
    f.data[3] = m.count;
    f.data[4] = m.cancelled;
    return EncodeError::None;
  }
  EncodeError operator()(const ResyncStateMsg& m) {
    const auto& c = m.last_decision_point;
    if (c.x < 0 || c.y < 0 || c.x > static_cast<int>(kMaxCoord) ||
        c.y > static_cast<int>(kMaxCoord) || m.displacement_cm < kMinResyncDisplacement_cm ||
        m.displacement_cm > kMaxResyncDisplacement_cm || !dir_ok(m.heading))
      return EncodeError::OutOfRange;
    begin(f, MsgType::ResyncState, d, node, kResyncLen);
    put16(f, 1, static_cast<std::uint16_t>(c.x));
    put16(f, 3, static_cast<std::uint16_t>(c.y));
    put16(f, 5, static_cast<std::uint16_t>(to_twos(m.displacement_cm, wire::kResyncDisplacementBits) |
                                           (m.position_untrusted ? wire::kResyncUntrustedBit : 0u) |
                                           (static_cast<unsigned>(m.heading) << wire::kHeadingShift)));
    return EncodeError::None;
  }
};

FrameError decode_app(MsgType t, const CanFrame& f, AppMessage& out) {
  switch (t) {
    case MsgType::ActionRequest:
      out = ActionRequestMsg{f.data[1], f.data[2]};
      return FrameError::None;
    case MsgType::ActionAssign: {
      const auto w = get16(f, 1);
      const auto action = (w >> wire::kActionKindShift) & wire::kActionKindMask;
      if (action >= route::kActionCount) return FrameError::BadField;
      ActionAssignMsg m;
      m.action_id = w & wire::kActionIdMask;
      m.action = static_cast<route::Action>(action);
      m.state = {get16(f, 3), get16(f, 5), static_cast<route::Dir>(w >> wire::kHeadingShift)};
      out = m;
      return FrameError::None;
    }
    case MsgType::ExecReport: {
      const auto w = get16(f, 1);
      const auto reason = (w >> wire::kActionKindShift) & wire::kActionKindMask;
      if (!reason_ok(static_cast<route::FailReason>(reason))) return FrameError::BadField;
      ExecReportMsg m;
      m.action_id = w & wire::kActionIdMask;
      m.reason = static_cast<route::FailReason>(reason);
      m.heading = static_cast<route::Dir>(w >> wire::kHeadingShift);
      m.dp_dx = static_cast<std::int8_t>(f.data[3]);
      m.dp_dy = static_cast<std::int8_t>(f.data[4]);
      if ((m.dp_dx == kFarDecisionPoint) != (m.dp_dy == kFarDecisionPoint))
        return FrameError::BadField;  // -128 only as the "far" pair
      const auto w2 = get16(f, 5);
      m.displacement_cm = from_twos(w2 & (wire::kReportUntrustedBit - 1u), wire::kReportDisplacementBits);
      m.position_untrusted = (w2 & wire::kReportUntrustedBit) != 0;
      out = m;
      return FrameError::None;
    }
    case MsgType::Cancel: {
      const auto id = get16(f, 1);
      if (id >= kActionIdModulus || f.data[3] == 0) return FrameError::BadField;
      out = CancelMsg{id, f.data[3]};
      return FrameError::None;
    }
    case MsgType::CancelConfirm: {
      const auto id = get16(f, 1);
      if (id >= kActionIdModulus || f.data[3] == 0 || f.data[4] > f.data[3])
        return FrameError::BadField;
      out = CancelConfirmMsg{id, f.data[3], f.data[4]};
      return FrameError::None;
    }
    case MsgType::ResyncState: {
      const auto w = get16(f, 5);
      ResyncStateMsg m;
      m.last_decision_point = {get16(f, 1), get16(f, 3)};
      m.heading = static_cast<route::Dir>(w >> wire::kHeadingShift);
      m.displacement_cm = from_twos(w & ((1u << wire::kResyncDisplacementBits) - 1u), wire::kResyncDisplacementBits);
      m.position_untrusted = (w & wire::kResyncUntrustedBit) != 0;
      out = m;
      return FrameError::None;
    }
    default:
      return FrameError::UnknownType;
  }
}

FrameError decode_segment(const CanFrame& f, SegmentMsg& s) {
  const std::uint8_t b = f.data[1];
  s = SegmentMsg{};
  s.end = b & wire::kSegmentEndBit;
  s.transfer_id = (b >> wire::kTransferIdShift) & wire::kTransferIdMask;
  // Only start frames exist since PROTOCOL.md §12 (the payload goes in SegmentData).
  if (!(b & wire::kSegmentStartBit) || (b & wire::kSegmentIndexMask) != 0) return FrameError::BadField;
  const std::uint8_t kind = f.data[2];
  if (kind < 1 || kind > kLargeKindMax) return FrameError::BadField;
  s.kind = static_cast<LargeKind>(kind);
  s.total_len = get16(f, 3);
  if (s.total_len > kMaxLargeMessage) return FrameError::BadField;
  if (s.end != (s.total_len == 0)) return FrameError::BadField;
  s.message_crc = get16(f, 5);
  return FrameError::None;
}

FrameError decode_block_ack(const CanFrame& f, BlockAckMsg& a) {
  const std::uint8_t b = f.data[0];
  a.tag = static_cast<std::uint8_t>(b >> wire::kTagShift);
  a.transfer_id = (b >> wire::kTransferIdShift) & wire::kTransferIdMask;
  a.restart = b & wire::kBlockAckRestartBit;
  a.block = f.data[1];
  a.have = f.data[2] | (f.data[3] << 8) | (static_cast<std::uint32_t>(f.data[4]) << 16);
  a.block_crc = get16(f, 5);
  if ((b & wire::kBlockAckReservedMask) != 0 || a.block >= kMaxBlocks) return FrameError::BadField;
  if (a.restart && (a.block != 0 || a.have != 0 || a.block_crc != 0)) return FrameError::BadField;
  return FrameError::None;
}

FrameError decode_segment_data(const CanFrame& f, SegmentDataMsg& m) {
  if (f.len < 2) return FrameError::WrongLength;
  const std::uint8_t b = f.data[0];
  m.block_mod4 = (b >> wire::kDataBlockShift) & wire::kDataBlockMask;
  m.request_ack = b & wire::kDataRequestBit;
  m.index = b & wire::kDataIndexMask;
  m.len = static_cast<std::uint8_t>(f.len - 1);
  std::copy_n(f.data.begin() + 1, m.len, m.bytes.begin());
  if (m.index >= kBlockFrames) return FrameError::BadField;
  return FrameError::None;
}

}  // namespace

MsgType type_of(const AppMessage& m) {
  struct V {
    MsgType operator()(const ActionRequestMsg&) const { return MsgType::ActionRequest; }
    MsgType operator()(const ActionAssignMsg&) const { return MsgType::ActionAssign; }
    MsgType operator()(const ExecReportMsg&) const { return MsgType::ExecReport; }
    MsgType operator()(const CancelMsg&) const { return MsgType::Cancel; }
    MsgType operator()(const CancelConfirmMsg&) const { return MsgType::CancelConfirm; }
    MsgType operator()(const ResyncStateMsg&) const { return MsgType::ResyncState; }
  };
  return std::visit(V{}, m);
}

bool allowed_direction(MsgType t, Direction d) {
  switch (t) {
    case MsgType::Ack: case MsgType::Heartbeat: case MsgType::Segment: case MsgType::Auth:
    case MsgType::BlockAck: case MsgType::SegmentData:
      return true;
    case MsgType::Cancel: case MsgType::ActionAssign:
      return d == Direction::Down;
    case MsgType::CancelConfirm: case MsgType::ActionRequest: case MsgType::ExecReport:
    case MsgType::ResyncState:
      return d == Direction::Up;
  }
  return false;
}

ExecReportFit make_exec_report(ActionId id, const route::ExecReport& r, route::Cell action_cell,
                               ExecReportMsg& out) {
  if (r.ok != (r.reason == route::FailReason::None) || id >= kActionIdModulus ||
      !reason_ok(r.reason) || !dir_ok(r.heading))
    return ExecReportFit::Invalid;
  bool clipped = false;
  const std::int16_t cm = saturate_cm(r.distance_since_dp_m, kMinReportDisplacement_cm,
                                      kMaxReportDisplacement_cm, &clipped);
  // 64-bit: any two ints differ by less than 2^33.
  const std::int64_t dx = std::int64_t{r.last_decision_point.x} - action_cell.x;
  const std::int64_t dy = std::int64_t{r.last_decision_point.y} - action_cell.y;
  const bool near = dx >= -127 && dx <= 127 && dy >= -127 && dy <= 127;
  out = ExecReportMsg{.action_id = id,
                      .reason = r.reason,
                      .dp_dx = static_cast<std::int8_t>(near ? dx : kFarDecisionPoint),
                      .dp_dy = static_cast<std::int8_t>(near ? dy : kFarDecisionPoint),
                      .heading = r.heading,
                      .displacement_cm = cm,
                      .position_untrusted = clipped || !r.position_trusted};
  return near ? ExecReportFit::Fits : ExecReportFit::FarDecisionPoint;
}

route::ExecReport to_route_report(const ExecReportMsg& m, route::Cell action_cell) {
  route::ExecReport r;
  r.ok = m.ok();
  r.reason = m.reason;
  r.last_decision_point = {action_cell.x + m.dp_dx, action_cell.y + m.dp_dy};
  r.heading = m.heading;
  r.distance_since_dp_m = m.displacement_cm / 100.0;
  r.position_trusted = !m.position_untrusted;
  return r;
}

bool make_resync(const route::ExecReport& present, ResyncStateMsg& out) {
  const route::Cell c = present.last_decision_point;
  if (c.x < 0 || c.y < 0 || c.x > static_cast<int>(kMaxCoord) || c.y > static_cast<int>(kMaxCoord) ||
      !dir_ok(present.heading))
    return false;
  bool clipped = false;
  const std::int16_t cm = saturate_cm(present.distance_since_dp_m, kMinResyncDisplacement_cm,
                                      kMaxResyncDisplacement_cm, &clipped);
  out = ResyncStateMsg{.last_decision_point = c, .heading = present.heading, .displacement_cm = cm,
                       .position_untrusted = clipped || !present.position_trusted};
  return true;
}

route::ExecReport complete_far_report(const ExecReportMsg& m, const ResyncStateMsg& where) {
  route::ExecReport r;
  r.ok = m.ok();
  r.reason = m.reason;
  r.last_decision_point = where.last_decision_point;
  r.heading = m.heading;
  r.distance_since_dp_m = m.displacement_cm / 100.0;
  r.position_trusted = !m.position_untrusted && !where.position_untrusted;
  return r;
}

std::string_view node_status_name(NodeStatus s) {
  switch (s) {
    case NodeStatus::Starting: return "starting";
    case NodeStatus::Ready: return "ready";
    case NodeStatus::Executing: return "executing";
    case NodeStatus::Fault: return "fault";
  }
  return "?";
}

std::string_view large_kind_name(LargeKind k) {
  switch (k) {
    case LargeKind::MapUpdate: return "map-update";
    case LargeKind::PlanUpdate: return "plan-update";
    case LargeKind::OperatorText: return "operator-text";
    case LargeKind::LearnAssign: return "learn-assign";
    case LargeKind::LearnReport: return "learn-report";
  }
  return "?";
}

std::string_view frame_error_name(FrameError e) {
  switch (e) {
    case FrameError::None: return "none";
    case FrameError::NotRigFrame: return "not-rig-frame";
    case FrameError::UnknownType: return "unknown-type";
    case FrameError::ReservedNode: return "reserved-node";
    case FrameError::WrongDirection: return "wrong-direction";
    case FrameError::WrongLength: return "wrong-length";
    case FrameError::BadCrc: return "bad-crc";
    case FrameError::BadField: return "bad-field";
    case FrameError::NotForMe: return "not-for-me";
    case FrameError::StaleSession: return "stale-session";
    case FrameError::NotUp: return "not-up";
    case FrameError::OutOfWindow: return "out-of-window";
    case FrameError::BadSegment: return "bad-segment";
    case FrameError::BadMac: return "bad-mac";
    case FrameError::MissingMac: return "missing-mac";
    case FrameError::UnexpectedMac: return "unexpected-mac";
    case FrameError::Count: break;
  }
  return "?";
}

std::uint8_t frame_crc8(const CanFrame& f) {
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>((f.id >> wire::kByteBits) & wire::kIdHighBitsMask),
                                    static_cast<std::uint8_t>(f.id & wire::kByteMask)};
  std::uint8_t s = crc8_update(kCrc8Init, id_bytes);
  if (f.len > 1) s = crc8_update(s, std::span(f.data.data(), f.len - 1u));
  return crc8_final(s);
}

EncodeError encode_app(const AppMessage& m, Direction d, std::uint8_t node, SeqHeader h,
                       CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (!allowed_direction(type_of(m), d)) return EncodeError::WrongDirection;
  CanFrame f;
  const EncodeError e = std::visit(AppEncoder{f, d, node, h}, m);
  if (e != EncodeError::None) return e;
  put_header(f, h);
  seal(f);
  out = f;
  return EncodeError::None;
}

EncodeError encode_ack(const AckMsg& m, Direction d, std::uint8_t node, CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (m.tag > 3 || m.next_expected >= kSeqModulus) return EncodeError::OutOfRange;
  begin(out, MsgType::Ack, d, node, kAckLen);
  put_header(out, {m.tag, m.next_expected});
  put16(out, 1, m.selective);
  seal(out);
  return EncodeError::None;
}

EncodeError encode_heartbeat(const HeartbeatMsg& m, Direction d, std::uint8_t node,
                             CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (m.epoch == 0 || static_cast<int>(m.status) >= kNodeStatusCount)
    return EncodeError::OutOfRange;
  begin(out, MsgType::Heartbeat, d, node, kHeartbeatLen);
  put16(out, 0, m.epoch);
  put16(out, 2, m.peer_epoch);
  out.data[4] = static_cast<std::uint8_t>(m.status);
  seal(out);
  return EncodeError::None;
}

EncodeError encode_auth(const AuthMsg& m, Direction d, std::uint8_t node, CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (!msg_type_from_code(m.for_code) || m.for_code == static_cast<std::uint8_t>(MsgType::Auth) ||
      m.for_low3 > 7)
    return EncodeError::OutOfRange;
  begin(out, MsgType::Auth, d, node, kAuthLen);
  out.data[0] = static_cast<std::uint8_t>(m.for_low3 << 5 | m.for_code);
  std::copy(m.mac.begin(), m.mac.end(), out.data.begin() + 1);
  seal(out);
  return EncodeError::None;
}

EncodeError encode_segment(const SegmentMsg& m, Direction d, std::uint8_t node, SeqHeader h,
                           CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  const auto kind = static_cast<unsigned>(m.kind);
  if (m.transfer_id > 3 || m.total_len > kMaxLargeMessage || m.end != (m.total_len == 0) ||
      kind < 1 || kind > kLargeKindMax)
    return EncodeError::OutOfRange;
  begin(out, MsgType::Segment, d, node, kSegmentFullLen);
  put_header(out, h);
  out.data[1] = static_cast<std::uint8_t>(wire::kSegmentStartBit | (m.end ? wire::kSegmentEndBit : 0) |
                                          (m.transfer_id << wire::kTransferIdShift));
  out.data[2] = static_cast<std::uint8_t>(m.kind);
  put16(out, 3, m.total_len);
  put16(out, 5, m.message_crc);
  seal(out);
  return EncodeError::None;
}

EncodeError encode_segment_data(const SegmentDataMsg& m, Direction d, std::uint8_t node,
                                CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (m.block_mod4 > 3 || m.index >= kBlockFrames || m.len < 1 || m.len > kFdDataPayload)
    return EncodeError::OutOfRange;
  // Above 7 bytes a CAN FD frame, padded with zeros to a CAN FD length (§15).
  const std::uint8_t frame_len = fd_len_round_up(1u + m.len);
  begin(out, MsgType::SegmentData, d, node, frame_len);
  out.fd = frame_len > kClassicMaxLen;
  out.fd_flags = out.fd ? kFdBrs : 0;
  out.data[0] = static_cast<std::uint8_t>((m.block_mod4 << wire::kDataBlockShift) |
                                          (m.request_ack ? wire::kDataRequestBit : 0) | m.index);
  std::copy_n(m.bytes.begin(), m.len, out.data.begin() + 1);
  return EncodeError::None;  // no crc8: the block and message CRCs check it (§12.1)
}

EncodeError encode_block_ack(const BlockAckMsg& m, Direction d, std::uint8_t node, CanFrame& out) {
  if (!node_ok(node)) return EncodeError::BadNode;
  if (m.tag > 3 || m.transfer_id > 3 || m.block >= kMaxBlocks || m.have > kFullBlock ||
      (m.restart && (m.block != 0 || m.have != 0 || m.block_crc != 0)))
    return EncodeError::OutOfRange;
  begin(out, MsgType::BlockAck, d, node, kBlockAckLen);
  out.data[0] = static_cast<std::uint8_t>((m.tag << wire::kTagShift) | (m.transfer_id << wire::kTransferIdShift) |
                                          (m.restart ? wire::kBlockAckRestartBit : 0));
  out.data[1] = m.block;
  out.data[2] = static_cast<std::uint8_t>(m.have & wire::kByteMask);
  out.data[3] = static_cast<std::uint8_t>((m.have >> 8) & wire::kByteMask);
  out.data[4] = static_cast<std::uint8_t>((m.have >> 16) & wire::kByteMask);
  put16(out, 5, m.block_crc);
  seal(out);
  return EncodeError::None;
}

FrameError decode_frame(const CanFrame& f, DecodedFrame& out) {
  if (f.extended || f.remote || f.error || f.id > kStdIdMask || (f.id & kRigIdBit))
    return FrameError::NotRigFrame;
  const auto type = msg_type_from_code(static_cast<std::uint8_t>(f.id >> wire::kIdCodeShift));
  if (!type) return FrameError::UnknownType;
  out.type = *type;
  out.direction = static_cast<Direction>((f.id >> wire::kIdDirectionShift) & wire::kIdDirectionMask);
  out.node = static_cast<std::uint8_t>(f.id & wire::kIdNodeMask);
  if (out.node == kReservedNodeId) return FrameError::ReservedNode;
  if (!allowed_direction(out.type, out.direction)) return FrameError::WrongDirection;
  // Only SegmentData is longer than 8 bytes, and only in a CAN FD frame (§15).
  if (f.len > kClassicMaxLen &&
      (!f.fd || !fd_len_ok(f.len) || f.len > kFdMaxLen || out.type != MsgType::SegmentData))
    return FrameError::WrongLength;
  if (out.type == MsgType::SegmentData) {  // the one frame without a crc8 (§12.1)
    SegmentDataMsg m;
    const FrameError e = decode_segment_data(f, m);
    out.header = {};
    out.body = m;
    return e;
  }
  if (f.len != expected_length(out.type)) return FrameError::WrongLength;
  if (f.data[f.len - 1] != frame_crc8(f)) return FrameError::BadCrc;

  out.header = {static_cast<std::uint8_t>(f.data[0] >> wire::kTagShift),
                static_cast<std::uint8_t>(f.data[0] & wire::kSeqMask)};
  switch (out.type) {
    case MsgType::Ack:
      out.body = AckMsg{out.header.tag, out.header.seq, get16(f, 1)};
      return FrameError::None;
    case MsgType::Heartbeat: {
      HeartbeatMsg hb{get16(f, 0), get16(f, 2), static_cast<NodeStatus>(f.data[4])};
      if (hb.epoch == 0 || f.data[4] >= kNodeStatusCount) return FrameError::BadField;
      out.header = {};
      out.body = hb;
      return FrameError::None;
    }
    case MsgType::Auth: {
      AuthMsg a;
      a.for_code = f.data[0] & 0x1F;
      a.for_low3 = f.data[0] >> 5;
      if (!msg_type_from_code(a.for_code) || a.for_code == static_cast<std::uint8_t>(MsgType::Auth))
        return FrameError::BadField;
      std::copy_n(f.data.begin() + 1, kMacBytes, a.mac.begin());
      out.header = {};
      out.body = a;
      return FrameError::None;
    }
    case MsgType::Segment: {
      SegmentMsg s;
      const FrameError e = decode_segment(f, s);
      if (e != FrameError::None) return e;
      out.body = s;
      return FrameError::None;
    }
    case MsgType::BlockAck: {
      BlockAckMsg a;
      const FrameError e = decode_block_ack(f, a);
      if (e != FrameError::None) return e;
      out.header = {a.tag, 0};
      out.body = a;
      return FrameError::None;
    }
    default: {
      AppMessage m;
      const FrameError e = decode_app(out.type, f, m);
      if (e != FrameError::None) return e;
      out.body = m;
      return FrameError::None;
    }
  }
}

}  // namespace rig::link
