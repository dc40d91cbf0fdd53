#include "link/segment.hpp"

#include <algorithm>

#include "link/crc.hpp"

namespace rig::link {

bool Segmenter::start(LargeKind kind, std::span<const std::uint8_t> bytes,
                      std::uint8_t transfer_id) {
  if (bytes.size() > kMaxLargeMessage) return false;
  std::copy(bytes.begin(), bytes.end(), buf_.begin());
  kind_ = kind;
  len_ = static_cast<std::uint16_t>(bytes.size());
  crc_ = crc16(bytes);
  transfer_id_ = transfer_id & 0x3;
  count_ = segment_count(bytes.size());
  next_index_ = 0;
  return true;
}

SegmentMsg Segmenter::next() {
  SegmentMsg s;
  s.transfer_id = transfer_id_;
  s.index = static_cast<std::uint8_t>(next_index_ & 0x0F);
  s.start = next_index_ == 0;
  s.end = next_index_ + 1 == count_;
  if (s.start) {
    s.kind = kind_;
    s.total_len = len_;
    s.message_crc = crc_;
  } else {
    const std::size_t off = (next_index_ - 1) * kSegmentPayload;
    s.payload_len = static_cast<std::uint8_t>(std::min(kSegmentPayload, len_ - off));
    std::copy_n(buf_.begin() + static_cast<std::ptrdiff_t>(off), s.payload_len, s.payload.begin());
  }
  ++next_index_;
  return s;
}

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

ReassemblyResult Reassembler::accept(const SegmentMsg& s) {
  done_len_ = 0;
  if (s.start) {
    const bool restarted = in_progress_;
    in_progress_ = false;
    if (s.total_len > kMaxLargeMessage) return ReassemblyResult::TooLong;
    if (s.index != 0 || s.end != (s.total_len == 0)) return ReassemblyResult::LengthMismatch;
    kind_ = s.kind;
    transfer_id_ = s.transfer_id;
    total_len_ = s.total_len;
    crc_ = s.message_crc;
    have_ = 0;
    next_index_ = 1;
    if (s.end) {  // empty message: its CRC must still be the CRC of nothing
      if (crc_ != crc16({})) return ReassemblyResult::BadMessageCrc;
      return ReassemblyResult::Complete;  // delivering it matters more than naming the loss
    }
    in_progress_ = true;
    return restarted ? ReassemblyResult::Restarted : ReassemblyResult::Accepted;
  }
  if (!in_progress_) return ReassemblyResult::NoStart;
  auto fail = [this](ReassemblyResult r) {
    in_progress_ = false;
    return r;
  };
  if (s.transfer_id != transfer_id_) return fail(ReassemblyResult::WrongTransfer);
  if (s.index != next_index_) return fail(ReassemblyResult::BadIndex);
  if (s.payload_len < 1 || s.payload_len > kSegmentPayload ||
      (!s.end && s.payload_len != kSegmentPayload) || have_ + s.payload_len > total_len_)
    return fail(ReassemblyResult::LengthMismatch);
  std::copy_n(s.payload.begin(), s.payload_len, buf_.begin() + static_cast<std::ptrdiff_t>(have_));
  have_ += s.payload_len;
  next_index_ = (next_index_ + 1) & 0x0F;
  const bool full = have_ == total_len_;
  if (full != s.end) return fail(ReassemblyResult::LengthMismatch);
  if (!s.end) return ReassemblyResult::Accepted;
  in_progress_ = false;
  if (crc16({buf_.data(), have_}) != crc_) return ReassemblyResult::BadMessageCrc;
  done_len_ = have_;
  return ReassemblyResult::Complete;
}

}  // namespace rig::link
