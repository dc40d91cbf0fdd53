// segment: splitting a large message (map or plan update, operator text; up to
// kMaxLargeMessage bytes) into Segment frames and putting it back together (PROTOCOL.md §4).
//
// The session already delivers segments reliably and in order; the Reassembler still checks
// every segment on its own (start flag, transfer id, index, lengths, CRC-16 over the whole
// message), so a bug or a hostile sender can never make it deliver garbage: on any error the
// partial message is discarded and nothing is delivered.
//
// Memory: each object owns one kMaxLargeMessage buffer (4 KiB); no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "link/messages.hpp"

namespace rig::link {

// Produces the segments of one message, in order. O(1) per segment; start() copies the
// message (O(len)).
class Segmenter {
 public:
  // False (and state unchanged) when bytes.size() > kMaxLargeMessage.
  bool start(LargeKind kind, std::span<const std::uint8_t> bytes, std::uint8_t transfer_id);
  bool active() const { return next_index_ < count_; }
  std::size_t remaining() const { return count_ - next_index_; }  // segments still to emit
  SegmentMsg next();  // precondition: active()
  void clear() { count_ = next_index_ = 0; }

 private:
  std::array<std::uint8_t, kMaxLargeMessage> buf_{};
  LargeKind kind_ = LargeKind::MapUpdate;
  std::uint16_t len_ = 0;
  std::uint16_t crc_ = 0;
  std::uint8_t transfer_id_ = 0;
  std::size_t count_ = 0;
  std::size_t next_index_ = 0;
};

enum class ReassemblyResult : std::uint8_t {
  Accepted = 0,    // part of a message in progress
  Complete,        // message() / kind() now hold a whole, CRC-checked message
  // errors (the partial message, if any, is discarded):
  NoStart,         // a continuation with no message in progress
  Restarted,       // a start while a message was in progress: the old one is dropped, the new
                   // kept (an empty new message is reported as Complete instead)
  WrongTransfer,   // transfer id differs from the message in progress
  BadIndex,        // missing, duplicate or out-of-order segment
  LengthMismatch,  // more bytes than announced, end flag too early/late, short middle segment
  BadMessageCrc,   // the whole message's CRC-16 does not match
  TooLong,         // announced length above kMaxLargeMessage
  Count
};
constexpr std::size_t kReassemblyResultCount = static_cast<std::size_t>(ReassemblyResult::Count);
std::string_view reassembly_result_name(ReassemblyResult r);
constexpr bool is_error(ReassemblyResult r) { return r >= ReassemblyResult::NoStart; }

class Reassembler {
 public:
  // O(payload) per segment. The view returned by message() stays valid until the next accept().
  ReassemblyResult accept(const SegmentMsg& s);
  std::span<const std::uint8_t> message() const { return {buf_.data(), done_len_}; }
  LargeKind kind() const { return kind_; }
  bool in_progress() const { return in_progress_; }
  void reset() { in_progress_ = false; done_len_ = 0; }

 private:
  std::array<std::uint8_t, kMaxLargeMessage> buf_{};
  bool in_progress_ = false;
  LargeKind kind_ = LargeKind::MapUpdate;
  std::uint8_t transfer_id_ = 0;
  std::uint8_t next_index_ = 0;
  std::uint16_t total_len_ = 0;
  std::uint16_t crc_ = 0;
  std::size_t have_ = 0;
  std::size_t done_len_ = 0;
};

}  // namespace rig::link
