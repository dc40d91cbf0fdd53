// segment: a large message (map or plan update, operator text; up to kMaxLargeMessage bytes)
// as one Segment start frame in the sequenced stream and SegmentData frames beside it, in
// blocks of kBlockFrames acknowledged by BlockAcks (PROTOCOL.md §12).
//
// BulkSender and BulkReceiver are the two ends' state machines, with no clock and no
// transport of their own: the session (session.hpp) feeds them frames and time and sends
// what they produce. SegmentData frames carry no crc8; a repeated block repairs an altered
// frame (the sender compares the block CRC in the BlockAck), and the receiver delivers only a
// message whose CRC-16 matches the start frame's, so nothing altered is ever delivered.
//
// Memory: each object owns one kMaxLargeMessage buffer (4 KiB); no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "link/messages.hpp"

namespace rig::link {

// Frames of block `block` of a message of `frames` SegmentData frames, as a `have` mask.
constexpr std::uint32_t block_mask(std::size_t frames, std::size_t block) {
  const std::size_t first = block * kBlockFrames;
  const std::size_t n = frames > first ? std::min(kBlockFrames, frames - first) : 0;
  return n >= 32 ? ~0u : (1u << n) - 1u;
}

class BulkSender {
 public:
  // Payload bytes per SegmentData frame: kDataPayload (classic CAN) or kFdDataPayload (CAN
  // FD, §15). Set before start().
  void set_frame_payload(std::size_t bytes) { payload_ = bytes; }
  // False (and state unchanged) when bytes.size() > kMaxLargeMessage. O(len).
  bool start(LargeKind kind, std::span<const std::uint8_t> bytes, std::uint8_t transfer_id);
  SegmentMsg start_frame() const;
  bool active() const { return active_; }  // started and not yet confirmed complete
  void clear() { active_ = false; pending_ = have_ = 0; waiting_ = false; }

  // The frame to send next (a round in progress), or nullopt. Call sent() once the
  // transport took it; `rto_us` is the session's current retransmission timeout.
  std::optional<SegmentDataMsg> peek() const;
  void sent(std::uint64_t now_us, std::uint32_t rto_us, std::uint32_t rto_max_us);
  // Timer: after a round with no BlockAck for the wait, a probe (the highest frame not
  // known held, with req) is queued and the wait doubles. True when it fired.
  bool on_timer(std::uint64_t now_us);
  // When on_timer() must be called (nullopt: nothing waiting).
  std::optional<std::uint64_t> due_us() const;

  enum class AckResult : std::uint8_t { Stale, Repeat, Repair, NextBlock, Restart, Done };
  // A BlockAck of the peer. `rtt_sample_us` is set when it answers the last frame of a
  // round sent once (Karn's rule: no sample across a timeout).
  AckResult on_block_ack(const BlockAckMsg& a, std::uint64_t now_us,
                         std::optional<std::uint32_t>& rtt_sample_us);

  std::uint8_t transfer_id() const { return transfer_id_; }
  std::size_t block() const { return block_; }
  std::size_t blocks() const { return blocks_; }
  // The absolute frame number of a data frame of the current block (for the MAC counter).
  std::size_t frame_number(const SegmentDataMsg& m) const { return block_ * kBlockFrames + m.index; }

 private:
  void begin_round(std::uint32_t missing);
  std::uint32_t pending_probe_mask() const;  // frames of the block not known to be held
  std::uint16_t block_crc(std::size_t block) const;

  std::array<std::uint8_t, kMaxLargeMessage> buf_{};
  LargeKind kind_ = LargeKind::MapUpdate;
  std::uint16_t len_ = 0;
  std::uint16_t crc_ = 0;
  std::uint8_t transfer_id_ = 0;
  bool active_ = false;
  std::size_t frames_ = 0, blocks_ = 0, block_ = 0;
  std::uint32_t pending_ = 0;  // frames of the block still to send in this round
  std::uint32_t have_ = 0;     // frames of the block the last BlockAck said are held
  bool waiting_ = false;       // the round went out: waiting for a BlockAck
  bool sample_ok_ = false;     // the round's last frame was sent once since the last ack
  std::uint64_t sent_us_ = 0, due_us_ = 0;
  std::uint32_t wait_us_ = 0, wait_max_us_ = 0;
  unsigned backoff_ = 0;
  std::size_t payload_ = kDataPayload;
};

// What became of a received SegmentData frame (or start frame); counted per value in
// LinkCounters::reassembly. Values are stable (tools print them): append only.
enum class ReassemblyResult : std::uint8_t {
  Accepted = 0,    // stored (or a copy of a frame of a delivered message)
  Complete,        // message() / kind() now hold a whole, CRC-checked message
  // errors (the frame is dropped):
  NoStart,         // SegmentData with no message open
  Restarted,       // a start frame while a message was incomplete: the old one is dropped
  WrongTransfer,   // (unused since PROTOCOL.md §12: kept so the printed values stay)
  BadIndex,        // a frame of neither the current nor the next block, or past the end
  LengthMismatch,  // not 8 bytes (CAN FD: 64) for a frame that is not the last, the last one's
                   // length wrong, or (CAN FD) padding that is not zero
  BadMessageCrc,   // the whole message's CRC-16 does not match: it is received again
  TooLong,         // open() of a length above kMaxLargeMessage (the codec refuses those
                   // first; open() holds the same bound for any other caller)
  Count
};
constexpr std::size_t kReassemblyResultCount = static_cast<std::size_t>(ReassemblyResult::Count);
std::string_view reassembly_result_name(ReassemblyResult r);
constexpr bool is_error(ReassemblyResult r) { return r >= ReassemblyResult::NoStart; }

class BulkReceiver {
 public:
  // As BulkSender's; the two ends of a link must agree. Set before open().
  void set_frame_payload(std::size_t bytes) { payload_ = bytes; }
  // A start frame delivered in order opens its message (Complete for the empty message,
  // Restarted when it replaces an incomplete one, else Accepted). O(1).
  ReassemblyResult open(const SegmentMsg& s);
  // A SegmentData frame. `reply` is set when a BlockAck (block_ack()) is due now. O(len) when
  // it completes the message (CRC-16), O(block) when it completes a block, else O(1).
  ReassemblyResult accept(const SegmentDataMsg& m, bool& reply);
  BlockAckMsg block_ack(std::uint8_t tag) const;
  std::span<const std::uint8_t> message() const { return {buf_.data(), delivered_ ? total_len_ : 0u}; }
  LargeKind kind() const { return kind_; }
  bool is_open() const { return open_; }
  void reset() { open_ = delivered_ = restart_ = false; }
  // The absolute frame number a data frame would take (for the MAC counter).
  std::size_t frame_number(const SegmentDataMsg& m) const;

 private:
  std::size_t block_of(const SegmentDataMsg& m) const;  // kMaxBlocks: neither current nor next
  std::uint16_t block_crc(std::size_t block) const;

  std::array<std::uint8_t, kMaxLargeMessage> buf_{};
  bool open_ = false, delivered_ = false, restart_ = false;
  LargeKind kind_ = LargeKind::MapUpdate;
  std::uint8_t transfer_id_ = 0;
  std::uint16_t total_len_ = 0, crc_ = 0;
  std::size_t frames_ = 0, blocks_ = 0, block_ = 0;
  std::uint32_t have_ = 0;
  std::size_t payload_ = kDataPayload;
};

}  // namespace rig::link
