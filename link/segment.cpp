#include "link/segment.hpp"

#include <algorithm>
#include <bit>

#include "link/crc.hpp"

namespace rig::link {

namespace {

constexpr unsigned kMaxProbeBackoff = 2;  // the probe wait is at most 4 RTOs

// Payload bytes of frame k of a message of `len` bytes, `payload` bytes per frame.
std::size_t frame_len(std::size_t len, std::size_t k, std::size_t payload) {
  return std::min(payload, len - k * payload);
}

std::uint16_t crc_of_block(const std::array<std::uint8_t, kMaxLargeMessage>& buf, std::size_t len,
                           std::size_t block, std::size_t payload) {
  const std::size_t from = block * kBlockFrames * payload;
  const std::size_t to = std::min(len, from + kBlockFrames * payload);
  return crc16({buf.data() + from, to - from});
}

}  // namespace

// ---- sender ------------------------------------------------------------------------------

bool BulkSender::start(LargeKind kind, std::span<const std::uint8_t> bytes,
                       std::uint8_t transfer_id) {
  if (bytes.size() > kMaxLargeMessage) return false;
  std::copy(bytes.begin(), bytes.end(), buf_.begin());
  kind_ = kind;
  len_ = static_cast<std::uint16_t>(bytes.size());
  crc_ = crc16(bytes);
  transfer_id_ = transfer_id & 0x3;
  frames_ = data_frame_count(len_, payload_);
  blocks_ = block_count(len_, payload_);
  block_ = 0;
  backoff_ = 0;
  have_ = 0;
  active_ = true;
  begin_round(block_mask(frames_, 0));
  if (frames_ == 0) active_ = false;  // the empty message is the start frame alone
  return true;
}

SegmentMsg BulkSender::start_frame() const {
  return SegmentMsg{.end = len_ == 0, .transfer_id = transfer_id_, .kind = kind_,
                    .total_len = len_, .message_crc = crc_};
}

void BulkSender::begin_round(std::uint32_t missing) {
  pending_ = missing;
  waiting_ = false;
}

std::optional<SegmentDataMsg> BulkSender::peek() const {
  if (!active_ || pending_ == 0) return std::nullopt;
  SegmentDataMsg m;
  m.index = static_cast<std::uint8_t>(std::countr_zero(pending_));
  m.block_mod4 = static_cast<std::uint8_t>(block_ & 0x3);
  m.request_ack = (pending_ & (pending_ - 1)) == 0;  // the round's last frame
  const std::size_t k = block_ * kBlockFrames + m.index;
  m.len = static_cast<std::uint8_t>(frame_len(len_, k, payload_));
  std::copy_n(buf_.begin() + static_cast<std::ptrdiff_t>(k * payload_), m.len, m.bytes.begin());
  return m;
}

void BulkSender::sent(std::uint64_t now_us, std::uint32_t rto_us, std::uint32_t rto_max_us) {
  pending_ &= pending_ - 1;  // the lowest pending frame went out
  if (pending_ != 0) return;
  waiting_ = true;
  sample_ok_ = backoff_ == 0;
  sent_us_ = now_us;
  wait_max_us_ = rto_max_us;
  // Back-off of at most kMaxProbeBackoff doublings: a silent peer is the session's to detect
  // (link timeout; nothing is sent while the link is down), so a probe never waits long.
  wait_us_ = static_cast<std::uint32_t>(std::min<std::uint64_t>(
      static_cast<std::uint64_t>(rto_us) << std::min(backoff_, kMaxProbeBackoff), rto_max_us));
  due_us_ = now_us + wait_us_;
}

bool BulkSender::on_timer(std::uint64_t now_us) {
  if (!active_ || !waiting_ || now_us < due_us_) return false;
  // Probe: the highest frame of the block not known to be held, asking for a BlockAck.
  const std::uint32_t unknown = pending_probe_mask();
  begin_round(unknown == 0 ? 0 : 1u << (31 - std::countl_zero(unknown)));
  ++backoff_;
  return true;
}

std::optional<std::uint64_t> BulkSender::due_us() const {
  if (!active_ || !waiting_) return std::nullopt;
  return due_us_;
}

BulkSender::AckResult BulkSender::on_block_ack(const BlockAckMsg& a, std::uint64_t now_us,
                                               std::optional<std::uint32_t>& rtt_sample_us) {
  rtt_sample_us.reset();
  if (!active_ || a.transfer_id != transfer_id_) return AckResult::Stale;
  if (a.restart) {
    block_ = 0;
    backoff_ = 0;
    have_ = 0;
    begin_round(block_mask(frames_, 0));
    return AckResult::Restart;
  }
  const bool next = a.block == block_ + 1 && block_ + 1 < blocks_;
  if (a.block != block_ && !next) return AckResult::Stale;
  // Mid-round, a BlockAck of this block that holds nothing new answers an earlier round or
  // probe (a probe that fired while that answer was on its way): acting on it would start
  // the round again and send its frames twice.
  const std::uint32_t held = a.have & block_mask(frames_, block_);
  if (!next && !waiting_ && (held & ~have_) == 0 && held != block_mask(frames_, block_)) return AckResult::Stale;
  if (waiting_ && sample_ok_ && now_us >= sent_us_)
    rtt_sample_us = static_cast<std::uint32_t>(std::min<std::uint64_t>(now_us - sent_us_, 0xFFFFFFFFu));
  backoff_ = 0;
  const std::uint32_t full = block_mask(frames_, block_);
  const bool complete = !next && (a.have & full) == full;
  if (next || (complete && a.block_crc == block_crc(block_))) {
    if (++block_ == blocks_) {
      clear();
      return AckResult::Done;
    }
    have_ = next ? a.have & block_mask(frames_, block_) : 0;
    begin_round(block_mask(frames_, block_) & ~have_);
    return AckResult::NextBlock;
  }
  if (complete) {  // a frame arrived altered: the whole block again, overwriting it
    have_ = 0;
    begin_round(full);
    return AckResult::Repair;
  }
  have_ = a.have & full;
  begin_round(full & ~have_);
  return AckResult::Repeat;
}

std::uint32_t BulkSender::pending_probe_mask() const {
  return block_mask(frames_, block_) & ~have_;
}

std::uint16_t BulkSender::block_crc(std::size_t block) const {
  return crc_of_block(buf_, len_, block, payload_);
}

// ---- receiver ----------------------------------------------------------------------------

std::string_view reassembly_result_name(ReassemblyResult r) {
  switch (r) {
    case ReassemblyResult::Accepted: return "accepted";
    case ReassemblyResult::Complete: return "complete";
    case ReassemblyResult::NoStart: return "no-start";
    case ReassemblyResult::Restarted: return "restarted";
    case ReassemblyResult::WrongTransfer: return "wrong-transfer";
    case ReassemblyResult::BadIndex: return "bad-index";
    case ReassemblyResult::LengthMismatch: return "length-mismatch";
    case ReassemblyResult::BadMessageCrc: return "bad-message-crc";
    case ReassemblyResult::TooLong: return "too-long";
    case ReassemblyResult::Count: break;
  }
  return "?";
}

ReassemblyResult BulkReceiver::open(const SegmentMsg& s) {
  // decode_frame bounds total_len; a caller that builds a SegmentMsg itself may not, and
  // buf_ holds kMaxLargeMessage bytes: refused, the open message (if any) kept.
  if (s.total_len > kMaxLargeMessage) return ReassemblyResult::TooLong;
  const bool restarted = open_ && !delivered_;
  open_ = true;
  delivered_ = restart_ = false;
  kind_ = s.kind;
  transfer_id_ = s.transfer_id;
  total_len_ = s.total_len;
  crc_ = s.message_crc;
  frames_ = data_frame_count(total_len_, payload_);
  blocks_ = block_count(total_len_, payload_);
  block_ = 0;
  have_ = 0;
  if (total_len_ == 0) {  // the codec guarantees E = 1; its CRC must be the CRC of nothing
    if (crc_ != crc16({})) return ReassemblyResult::BadMessageCrc;
    delivered_ = true;
    return ReassemblyResult::Complete;
  }
  return restarted ? ReassemblyResult::Restarted : ReassemblyResult::Accepted;
}

std::size_t BulkReceiver::block_of(const SegmentDataMsg& m) const {
  if (m.block_mod4 == (block_ & 0x3)) return block_;
  if (m.block_mod4 == ((block_ + 1) & 0x3) && block_ + 1 < blocks_) return block_ + 1;
  return kMaxBlocks;
}

std::size_t BulkReceiver::frame_number(const SegmentDataMsg& m) const {
  const std::size_t b = block_of(m);
  return (b == kMaxBlocks ? block_ : b) * kBlockFrames + m.index;
}

ReassemblyResult BulkReceiver::accept(const SegmentDataMsg& m, bool& reply) {
  reply = m.request_ack && open_;
  if (!open_) return ReassemblyResult::NoStart;
  if (delivered_) return ReassemblyResult::Accepted;  // a late copy: the answer is the final ack
  // decode_frame bounds the index; another caller may not, and have_ has kBlockFrames bits.
  if (m.index >= kBlockFrames) return ReassemblyResult::BadIndex;
  const std::size_t b = block_of(m);
  if (b == kMaxBlocks) return ReassemblyResult::BadIndex;
  // A frame of the next block: the sender accepted this one (its CRC matched), move on.
  if (b != block_) {
    if (have_ != block_mask(frames_, block_)) return ReassemblyResult::BadIndex;
    block_ = b;
    have_ = 0;
  }
  const std::size_t k = b * kBlockFrames + m.index;
  if (k >= frames_) return ReassemblyResult::BadIndex;
  // On CAN FD the frame is padded to a CAN FD length with zeros (§15): m.len counts them.
  const std::size_t n = frame_len(total_len_, k, payload_);
  if (m.len != fd_len_round_up(1 + n) - 1u ||
      !std::all_of(m.bytes.begin() + static_cast<std::ptrdiff_t>(n), m.bytes.begin() + m.len,
                   [](std::uint8_t byte) { return byte == 0; }))
    return ReassemblyResult::LengthMismatch;
  restart_ = false;
  std::copy_n(m.bytes.begin(), n, buf_.begin() + static_cast<std::ptrdiff_t>(k * payload_));
  const bool was_complete = have_ == block_mask(frames_, b);
  have_ |= 1u << m.index;
  if (have_ != block_mask(frames_, b)) return ReassemblyResult::Accepted;
  // Complete: say so even if the frame that asks for it was lost (a timeout saved).
  reply = reply || !was_complete;
  if (b + 1 < blocks_) return ReassemblyResult::Accepted;
  if (crc16({buf_.data(), total_len_}) == crc_) {
    delivered_ = true;
    return ReassemblyResult::Complete;
  }
  // Altered somewhere the block CRCs did not catch: receive the whole message again.
  restart_ = true;
  block_ = 0;
  have_ = 0;
  return ReassemblyResult::BadMessageCrc;
}

BlockAckMsg BulkReceiver::block_ack(std::uint8_t tag) const {
  BlockAckMsg a;
  a.tag = tag & 0x3;
  a.transfer_id = transfer_id_;
  if (restart_) {
    a.restart = true;
    return a;
  }
  a.block = static_cast<std::uint8_t>(std::min(block_, kMaxBlocks - 1));
  a.have = have_;
  if (have_ != 0 && have_ == block_mask(frames_, block_)) a.block_crc = block_crc(block_);
  return a;
}

std::uint16_t BulkReceiver::block_crc(std::size_t block) const {
  return crc_of_block(buf_, total_len_, block, payload_);
}

}  // namespace rig::link
