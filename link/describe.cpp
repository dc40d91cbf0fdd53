#include "link/describe.hpp"

#include <cstdio>

#include "link/messages.hpp"
#include "link/session.hpp"

namespace rig::link {

namespace {

std::string hex_bytes(const CanFrame& f) {
  std::string s;
  char b[4];
  for (int i = 0; i < f.len && i < kFdMaxLen; ++i) {
    std::snprintf(b, sizeof b, i ? " %02X" : "%02X", f.data[i]);
    s += b;
  }
  return s;
}

// " disp=-197cm", and " untrusted" when the sender cannot vouch for it.
std::string displacement_text(std::int16_t cm, bool untrusted) {
  return std::string(" disp=") + (cm >= 0 ? "+" : "") + std::to_string(cm) + "cm" +
         (untrusted ? " untrusted" : "");
}

struct AppText {
  std::string operator()(const ActionRequestMsg& m) const {
    return "want=" + std::to_string(m.want) + " free=" + std::to_string(m.free_slots);
  }
  std::string operator()(const ActionAssignMsg& m) const {
    return "aid=" + std::to_string(m.action_id) + " " + std::string(route::action_name(m.action)) +
           " " + route::to_string(m.state);
  }
  std::string operator()(const ExecReportMsg& m) const {
    return "aid=" + std::to_string(m.action_id) + (m.ok() ? " ok" : " fail ") +
           (m.ok() ? std::string() : std::string(route::fail_reason_name(m.reason))) +
           (m.far_decision_point()
                ? std::string(" dp=far")
                : " dp=" + std::string(m.dp_dx >= 0 ? "+" : "") + std::to_string(m.dp_dx) +
                      (m.dp_dy >= 0 ? ",+" : ",") + std::to_string(m.dp_dy)) +
           " heading=" +
           route::dir_letter(m.heading) + displacement_text(m.displacement_cm, m.position_untrusted);
  }
  std::string operator()(const CancelMsg& m) const {
    return "first=" + std::to_string(m.first_action_id) + " count=" + std::to_string(m.count);
  }
  std::string operator()(const CancelConfirmMsg& m) const {
    return "first=" + std::to_string(m.first_action_id) + " count=" + std::to_string(m.count) +
           " cancelled=" + std::to_string(m.cancelled);
  }
  std::string operator()(const ResyncStateMsg& m) const {
    return "dp=(" + std::to_string(m.last_decision_point.x) + "," +
           std::to_string(m.last_decision_point.y) + ") heading=" + route::dir_letter(m.heading) +
           displacement_text(m.displacement_cm, m.position_untrusted);
  }
};

struct BodyText {
  std::string operator()(const AckMsg& m) const {
    char b[64];
    std::snprintf(b, sizeof b, "tag=%u next=%u sack=%04X", m.tag, m.next_expected, m.selective);
    return b;
  }
  std::string operator()(const HeartbeatMsg& m) const {
    return "epoch=" + std::to_string(m.epoch) + " peer=" + std::to_string(m.peer_epoch) +
           " status=" + std::string(node_status_name(m.status));
  }
  std::string operator()(const SegmentMsg& m) const {
    char crc[8];
    std::snprintf(crc, sizeof crc, "%04X", m.message_crc);
    return "xfer=" + std::to_string(m.transfer_id) + " idx=0 start " +
           std::string(large_kind_name(m.kind)) + " len=" + std::to_string(m.total_len) +
           " crc16=" + crc + (m.end ? " end" : "");
  }
  std::string operator()(const SegmentDataMsg& m) const {
    return "blk=" + std::to_string(m.block_mod4) + " idx=" + std::to_string(m.index) +
           (m.request_ack ? " req" : "") + " bytes=" + std::to_string(m.len);
  }
  std::string operator()(const BlockAckMsg& m) const {
    char b[96];
    std::snprintf(b, sizeof b, "tag=%u xfer=%u block=%u have=%06X bcrc=%04X%s", m.tag,
                  m.transfer_id, m.block, static_cast<unsigned>(m.have), m.block_crc,
                  m.restart ? " restart" : "");
    return b;
  }
  std::string operator()(const AppMessage& m) const { return std::visit(AppText{}, m); }
  std::string operator()(const AuthMsg& m) const {
    const auto t = msg_type_from_code(m.for_code);
    std::string s = "for=" + std::string(t ? msg_type_name(*t) : "?") + " low3=" +
                    std::to_string(m.for_low3) + " mac=";
    char b[4];
    for (std::uint8_t byte : m.mac) {
      std::snprintf(b, sizeof b, "%02X", byte);
      s += b;
    }
    return s;
  }
};

}  // namespace

std::string describe_frame(const CanFrame& f) {
  char id[16];
  if (f.extended) std::snprintf(id, sizeof id, "%08X", f.id & 0x1FFFFFFFu);
  else std::snprintf(id, sizeof id, "%03X", f.id & 0x7FFu);
  std::string line = id;
  if (f.error) return line + " error-frame " + std::to_string(f.len) + " bytes " + hex_bytes(f);
  DecodedFrame d;
  const FrameError e = decode_frame(f, d);
  if (e == FrameError::NotRigFrame || e == FrameError::UnknownType) {
    return line + " MALFORMED " + std::string(frame_error_name(e)) + " " +
           std::to_string(f.len) + " bytes " + hex_bytes(f);
  }
  line += d.direction == Direction::Down ? " down n" : " up   n";
  line += std::to_string(d.node) + " " + std::string(msg_type_name(d.type));
  if (e != FrameError::None) {
    line += " MALFORMED " + std::string(frame_error_name(e));
    if (e == FrameError::BadCrc) {
      char b[48];
      std::snprintf(b, sizeof b, " (crc %02X, expected %02X)", f.data[f.len - 1], frame_crc8(f));
      line += b;
    }
    return line + " " + std::to_string(f.len) + " bytes " + hex_bytes(f);
  }
  if (d.type != MsgType::Heartbeat && d.type != MsgType::Ack && d.type != MsgType::Auth &&
      d.type != MsgType::BlockAck && d.type != MsgType::SegmentData)
    line += " tag=" + std::to_string(d.header.tag) + " seq=" + std::to_string(d.header.seq);
  return line + " " + std::visit(BodyText{}, d.body);
}

std::string describe_counters(const LinkCounters& c) {
  auto u = [](std::uint64_t v) { return std::to_string(v); };
  std::string s = "sent=" + u(c.frames_sent) + " retx=" + u(c.frames_retransmitted) +
                  " would-block=" + u(c.tx_would_block) + " failed=" + u(c.tx_failed) +
                  " received=" + u(c.frames_received) + " accepted=" + u(c.messages_accepted) +
                  " large=" + u(c.large_accepted) + " delivered=" + u(c.messages_delivered) +
                  " large-delivered=" + u(c.large_delivered) + " dup=" + u(c.duplicates_dropped) +
                  " acks=" + u(c.acks_sent) + "/" + u(c.acks_received) + " hb=" +
                  u(c.heartbeats_sent) + "/" + u(c.heartbeats_received) + " up=" + u(c.link_up) +
                  " down=" + u(c.link_down) + " restarts=" + u(c.peer_restarts) +
                  " discarded=" + u(c.messages_discarded) + " window-full=" + u(c.window_full) +
                  " stale-acks=" + u(c.stale_acks) + " encode-failures=" + u(c.encode_failures) +
                  " auth=" + u(c.auth_sent) + "/" + u(c.auth_verified) + " errors:";
  bool any = false;
  for (std::size_t i = 1; i < kFrameErrorCount; ++i) {
    if (c.frame_errors[i] == 0) continue;
    s += " " + std::string(frame_error_name(static_cast<FrameError>(i))) + "=" + u(c.frame_errors[i]);
    any = true;
  }
  for (std::size_t i = static_cast<std::size_t>(ReassemblyResult::NoStart); i < kReassemblyResultCount; ++i) {
    if (c.reassembly[i] == 0) continue;
    s += " " + std::string(reassembly_result_name(static_cast<ReassemblyResult>(i))) + "=" + u(c.reassembly[i]);
    any = true;
  }
  if (!any) s += " none";
  return s;
}

}  // namespace rig::link
