// Large messages (PROTOCOL.md §12): BulkSender and BulkReceiver through the real frame codec,
// with seeded faults (loss, duplication, bit flips anywhere in a frame) applied to both the
// SegmentData frames and the BlockAcks. The oracle is the message itself: it must arrive
// exactly once, byte for byte, or not at all — never altered.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "link/crc.hpp"
#include "link/segment.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 4;
constexpr std::uint32_t kRto_us = 10'000, kRtoMax_us = 640'000;

std::vector<std::uint8_t> pattern(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

struct Faults {
  double loss = 0, duplicate = 0, corrupt = 0;
};

// One message from a sender to a receiver over a lossy channel, driven by a fake clock: every
// frame is encoded, maybe lost, duplicated or altered (one flipped bit in id, length or data,
// as netem's corrupt does to a struct can_frame), and decoded again; a frame that no longer
// decodes as a frame for this receiver is dropped, as the session would.
struct Transfer {
  std::vector<std::vector<std::uint8_t>> delivered;
  std::size_t data_frames = 0, block_acks = 0, repairs = 0, restarts = 0, fd_frames = 0;
  std::vector<std::uint8_t> frame_lens;  // of every SegmentData frame sent, in order
  bool finished = false;  // the sender was told the message arrived
};

CanFrame flip_one_bit(CanFrame f, std::mt19937& rng) {
  const unsigned bit = rng() % (11 + 4 + 8u * std::max<unsigned>(8, f.len));
  if (bit < 11) f.id ^= 1u << bit;
  else if (bit < 15) f.len = static_cast<std::uint8_t>((f.len ^ (1u << (bit - 11))) & 0x0F);
  else f.data[(bit - 15) / 8] ^= static_cast<std::uint8_t>(1u << ((bit - 15) % 8));
  return f;
}

// The copies of `f` that arrive: none (lost), one, or two (duplicated), each maybe altered.
std::vector<CanFrame> channel(const CanFrame& f, const Faults& x, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<CanFrame> out;
  if (u(rng) < x.loss) return out;
  out.push_back(f);
  if (u(rng) < x.duplicate) out.push_back(f);
  for (auto& c : out)
    if (u(rng) < x.corrupt) c = flip_one_bit(c, rng);
  return out;
}

template <class Msg>
const Msg* decoded_as(const CanFrame& f, Direction dir, DecodedFrame& d) {
  if (decode_frame(f, d) != FrameError::None) return nullptr;
  if (d.node != kNode || d.direction != dir) return nullptr;
  return std::get_if<Msg>(&d.body);
}

Transfer transfer(const std::vector<std::uint8_t>& msg, const Faults& x, std::uint32_t seed,
                  std::size_t max_steps = 100'000, std::size_t payload = kDataPayload) {
  std::mt19937 rng(seed);
  BulkSender tx;
  BulkReceiver rx;
  tx.set_frame_payload(payload);
  rx.set_frame_payload(payload);
  Transfer run;
  EXPECT_TRUE(tx.start(LargeKind::PlanUpdate, msg, 1));
  // The start frame travels in the sequenced stream (reliable, tested in session_test).
  if (rx.open(tx.start_frame()) == ReassemblyResult::Complete)
    run.delivered.emplace_back(rx.message().begin(), rx.message().end());
  std::uint64_t now = 0;
  for (std::size_t step = 0; step < max_steps && tx.active(); ++step) {
    while (const auto m = tx.peek()) {
      CanFrame f;
      EXPECT_EQ(encode_segment_data(*m, Direction::Down, kNode, f), EncodeError::None);
      tx.sent(now, kRto_us, kRtoMax_us);
      ++run.data_frames;
      run.frame_lens.push_back(f.len);
      run.fd_frames += f.fd;
      for (const CanFrame& c : channel(f, x, rng)) {
        DecodedFrame d;
        const auto* dm = decoded_as<SegmentDataMsg>(c, Direction::Down, d);
        if (!dm) continue;
        bool reply = false;
        if (rx.accept(*dm, reply) == ReassemblyResult::Complete)
          run.delivered.emplace_back(rx.message().begin(), rx.message().end());
        if (!reply) continue;
        CanFrame af;
        EXPECT_EQ(encode_block_ack(rx.block_ack(2), Direction::Up, kNode, af), EncodeError::None);
        ++run.block_acks;
        for (const CanFrame& ac : channel(af, x, rng)) {
          DecodedFrame ad;
          const auto* a = decoded_as<BlockAckMsg>(ac, Direction::Up, ad);
          if (!a) continue;
          std::optional<std::uint32_t> rtt;
          switch (tx.on_block_ack(*a, now, rtt)) {
            case BulkSender::AckResult::Repair: ++run.repairs; break;
            case BulkSender::AckResult::Restart: ++run.restarts; break;
            case BulkSender::AckResult::Done: run.finished = true; break;
            default: break;
          }
        }
      }
      now += 100;  // [us] one frame time
    }
    if (const auto due = tx.due_us()) {
      now = std::max(now, *due);
      EXPECT_TRUE(tx.on_timer(now));
    }
  }
  return run;
}

// Issue 32 (an independent fuzz run): BulkReceiver trusted decode_frame to bound what it is
// given. A SegmentDataMsg built by any other caller with an index of 24..31 (the 5-bit
// field's range) shifted a 32-bit mask by up to 31 — 188 with a wider index — and open()
// took a total length above the 4096-byte buffer. Both are refused now, whatever the caller.
TEST(LinkBulk, TheReceiverBoundsWhatTheCodecBoundsForAnyCaller) {
  BulkReceiver rx;
  SegmentMsg start;
  start.total_len = static_cast<std::uint16_t>(kMaxLargeMessage + 1);
  EXPECT_EQ(rx.open(start), ReassemblyResult::TooLong);
  EXPECT_FALSE(rx.is_open());
  start.total_len = static_cast<std::uint16_t>(kMaxLargeMessage);  // 586 frames: k = index is in range
  ASSERT_EQ(rx.open(start), ReassemblyResult::Accepted);
  for (unsigned index : {24u, 25u, 31u, 188u, 255u}) {
    SegmentDataMsg m;
    m.index = static_cast<std::uint8_t>(index);
    m.len = 7;
    bool reply = false;
    EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::BadIndex) << "index " << index;
  }
}

TEST(LinkBulk, FrameAndBlockCountsOfEverySizeClass) {
  for (std::size_t n : {0u, 1u, 6u, 7u, 8u, 167u, 168u, 169u, 333u, 4095u, 4096u}) {
    SCOPED_TRACE(n);
    const auto msg = pattern(n, static_cast<std::uint32_t>(n));
    const Transfer r = transfer(msg, {}, 1);
    ASSERT_EQ(r.delivered.size(), 1u);
    EXPECT_EQ(r.delivered[0], msg);
    // Counted by hand from PROTOCOL.md §12.1: 7 bytes a frame, 24 frames a block.
    EXPECT_EQ(r.data_frames, (n + 6) / 7);
    EXPECT_EQ(r.block_acks, ((n + 6) / 7 + 23) / 24);
    EXPECT_EQ(r.finished, n > 0);  // the empty message has no data frames to confirm
  }
  EXPECT_EQ(data_frame_count(4096), 586u);
  EXPECT_EQ(block_count(4096), 25u);
  EXPECT_EQ(kMaxBlocks, 25u);
}

// Seeded sweep: whatever the faults, the message arrives once and unaltered, and the sender
// learns it did; only the number of frames varies.
TEST(LinkBulk, SeededFaultSweepDeliversExactlyOnceAndUnaltered) {
  const Faults kinds[] = {{0.05, 0, 0}, {0.20, 0, 0}, {0, 0.2, 0}, {0, 0, 0.01}, {0, 0, 0.05},
                          {0.20, 0.05, 0.01}, {0.3, 0.1, 0.05}};
  for (const Faults& x : kinds) {
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
      SCOPED_TRACE("loss " + std::to_string(x.loss) + " dup " + std::to_string(x.duplicate) +
                   " corrupt " + std::to_string(x.corrupt) + " seed " + std::to_string(seed));
      const auto msg = pattern(seed * 331 % 4097, seed);
      const Transfer r = transfer(msg, x, seed);
      ASSERT_EQ(r.delivered.size(), 1u);
      EXPECT_EQ(r.delivered[0], msg);
      EXPECT_TRUE(r.finished || msg.empty());
    }
  }
}

// CAN FD (PROTOCOL.md §15): 63 payload bytes a frame, 64-byte frames but the last, which is
// padded to a CAN FD length; counted by hand from §15.
TEST(LinkBulkFd, FrameCountsAndLengthsOfEverySizeClass) {
  for (std::size_t n : {0u, 1u, 7u, 8u, 10u, 40u, 62u, 63u, 64u, 1512u, 1513u, 4095u, 4096u}) {
    SCOPED_TRACE(n);
    const auto msg = pattern(n, static_cast<std::uint32_t>(n) + 5);
    const Transfer r = transfer(msg, {}, 1, 100'000, kFdDataPayload);
    ASSERT_EQ(r.delivered.size(), 1u);
    EXPECT_EQ(r.delivered[0], msg);
    const std::size_t frames = (n + 62) / 63;
    EXPECT_EQ(r.data_frames, frames);
    EXPECT_EQ(r.block_acks, (frames + 23) / 24);
    if (frames == 0) continue;
    for (std::size_t k = 0; k + 1 < frames; ++k) EXPECT_EQ(r.frame_lens[k], 64u) << k;
    const std::size_t last = n - 63 * (frames - 1);  // 1..63 payload bytes
    const std::uint8_t want = last + 1 <= 8 ? last + 1 : last + 1 <= 12 ? 12 : last + 1 <= 16 ? 16
                            : last + 1 <= 20 ? 20 : last + 1 <= 24 ? 24 : last + 1 <= 32 ? 32
                            : last + 1 <= 48 ? 48 : 64;
    EXPECT_EQ(r.frame_lens.back(), want);
    // Frames above 8 bytes are CAN FD frames; the session marks the rest (§15).
    EXPECT_EQ(r.fd_frames, frames - (want <= 8 ? 1 : 0));
  }
  EXPECT_EQ(data_frame_count(4096, kFdDataPayload), 66u);
  EXPECT_EQ(block_count(4096, kFdDataPayload), 3u);
}

TEST(LinkBulkFd, SeededFaultSweepDeliversExactlyOnceAndUnaltered) {
  const Faults kinds[] = {{0.20, 0, 0}, {0, 0.2, 0}, {0, 0, 0.05}, {0.3, 0.1, 0.05}};
  for (const Faults& x : kinds) {
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
      SCOPED_TRACE("loss " + std::to_string(x.loss) + " dup " + std::to_string(x.duplicate) +
                   " corrupt " + std::to_string(x.corrupt) + " seed " + std::to_string(seed));
      const auto msg = pattern(seed * 331 % 4097, seed);
      const Transfer r = transfer(msg, x, seed, 100'000, kFdDataPayload);
      ASSERT_EQ(r.delivered.size(), 1u);
      EXPECT_EQ(r.delivered[0], msg);
      EXPECT_TRUE(r.finished || msg.empty());
    }
  }
}

// A classic receiver (7 bytes a frame) refuses CAN FD SegmentData, and the reverse: the
// ends must agree (§15), and a mismatch delivers nothing.
TEST(LinkBulkFd, EndsThatDisagreeDeliverNothing) {
  const auto msg = pattern(500, 9);
  BulkSender tx;
  BulkReceiver rx;
  tx.set_frame_payload(kFdDataPayload);
  ASSERT_TRUE(tx.start(LargeKind::MapUpdate, msg, 0));
  rx.open(tx.start_frame());
  const auto m = tx.peek();
  ASSERT_TRUE(m);
  CanFrame f;
  ASSERT_EQ(encode_segment_data(*m, Direction::Down, kNode, f), EncodeError::None);
  DecodedFrame d;
  const auto* dm = decoded_as<SegmentDataMsg>(f, Direction::Down, d);
  ASSERT_TRUE(dm);
  bool reply = false;
  EXPECT_EQ(rx.accept(*dm, reply), ReassemblyResult::LengthMismatch);
  // Padding must be zero: the last frame of a 10-byte message is 12 bytes long.
  BulkSender tx2;
  BulkReceiver rx2;
  tx2.set_frame_payload(kFdDataPayload);
  rx2.set_frame_payload(kFdDataPayload);
  const auto small = pattern(10, 3);
  ASSERT_TRUE(tx2.start(LargeKind::MapUpdate, small, 0));
  rx2.open(tx2.start_frame());
  ASSERT_EQ(encode_segment_data(*tx2.peek(), Direction::Down, kNode, f), EncodeError::None);
  ASSERT_EQ(f.len, 12u);
  f.data[11] = 0x01;
  dm = decoded_as<SegmentDataMsg>(f, Direction::Down, d);
  ASSERT_TRUE(dm);
  EXPECT_EQ(rx2.accept(*dm, reply), ReassemblyResult::LengthMismatch);
  // Above 8 bytes only SegmentData in a CAN FD frame decodes.
  f.fd = false;
  EXPECT_EQ(decode_frame(f, d), FrameError::WrongLength);
}

TEST(LinkBulk, LossRepeatsOnlyTheLostFrames) {
  const auto msg = pattern(4096, 7);
  const Transfer r = transfer(msg, {0.05, 0, 0}, 3);
  ASSERT_EQ(r.delivered.size(), 1u);
  // 586 frames, about 5 % lost once (and some probes): far fewer than ISO-TP's whole-message
  // repeat, and well under 2 × 586.
  EXPECT_LT(r.data_frames, 700u);
  EXPECT_GT(r.data_frames, 586u);
}

TEST(LinkBulk, AnAlteredFrameIsRepairedByItsBlock) {
  const auto msg = pattern(400, 9);
  BulkSender tx;
  BulkReceiver rx;
  ASSERT_TRUE(tx.start(LargeKind::MapUpdate, msg, 2));
  ASSERT_EQ(rx.open(tx.start_frame()), ReassemblyResult::Accepted);
  bool reply = false;
  std::optional<std::uint32_t> rtt;
  // Block 0 with frame 3's payload altered in flight.
  for (int i = 0; i < 24; ++i) {
    auto m = *tx.peek();
    tx.sent(0, kRto_us, kRtoMax_us);
    if (m.index == 3) m.bytes[2] ^= 0x40;
    EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::Accepted);
  }
  ASSERT_TRUE(reply);
  const BlockAckMsg a = rx.block_ack(0);
  EXPECT_EQ(a.have, kFullBlock);
  EXPECT_NE(a.block_crc, crc16({msg.data(), 24 * 7}));
  EXPECT_EQ(tx.on_block_ack(a, 500, rtt), BulkSender::AckResult::Repair);
  ASSERT_TRUE(rtt);
  EXPECT_EQ(*rtt, 500u);
  // The whole block again, which overwrites the altered frame.
  int again = 0;
  while (const auto m = tx.peek()) {
    tx.sent(600, kRto_us, kRtoMax_us);
    EXPECT_EQ(m->block_mod4, 0);
    EXPECT_EQ(rx.accept(*m, reply), ReassemblyResult::Accepted);
    ++again;
  }
  EXPECT_EQ(again, 24);
  EXPECT_EQ(rx.block_ack(0).block_crc, crc16({msg.data(), 24 * 7}));
  EXPECT_EQ(tx.on_block_ack(rx.block_ack(0), 700, rtt), BulkSender::AckResult::NextBlock);
  EXPECT_EQ(tx.block(), 1u);
}

TEST(LinkBulk, AWrongMessageCrcIsNeverDeliveredAndRestartsTheMessage) {
  const auto msg = pattern(20, 4);  // 3 frames, one block
  SegmentMsg start{.end = false, .transfer_id = 1, .kind = LargeKind::OperatorText,
                   .total_len = 20, .message_crc = static_cast<std::uint16_t>(crc16(msg) ^ 1)};
  BulkSender tx;
  ASSERT_TRUE(tx.start(LargeKind::OperatorText, msg, 1));
  BulkReceiver rx;
  ASSERT_EQ(rx.open(start), ReassemblyResult::Accepted);
  bool reply = false;
  std::vector<ReassemblyResult> results;
  while (const auto m = tx.peek()) {
    tx.sent(0, kRto_us, kRtoMax_us);
    results.push_back(rx.accept(*m, reply));
  }
  EXPECT_EQ(results.back(), ReassemblyResult::BadMessageCrc);
  EXPECT_TRUE(rx.message().empty());
  const BlockAckMsg a = rx.block_ack(1);
  EXPECT_TRUE(a.restart);
  EXPECT_EQ(a.have, 0u);
  std::optional<std::uint32_t> rtt;
  EXPECT_EQ(tx.on_block_ack(a, 10, rtt), BulkSender::AckResult::Restart);
  EXPECT_EQ(tx.peek()->index, 0);
}

TEST(LinkBulk, ReceiverRefusesWhatDoesNotBelong) {
  const auto msg = pattern(200, 5);  // 29 frames: blocks of 24 and 5
  BulkSender tx;
  ASSERT_TRUE(tx.start(LargeKind::MapUpdate, msg, 0));
  BulkReceiver rx;
  bool reply = false;
  SegmentDataMsg first = *tx.peek();
  EXPECT_EQ(rx.accept(first, reply), ReassemblyResult::NoStart);
  ASSERT_EQ(rx.open(tx.start_frame()), ReassemblyResult::Accepted);
  SegmentDataMsg m = first;
  m.len = 6;  // not the last frame: must be 7 bytes
  EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::LengthMismatch);
  m = first;
  m.block_mod4 = 1;  // the next block before this one is complete
  EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::BadIndex);
  m.block_mod4 = 2;  // neither this block nor the next
  EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::BadIndex);
  m = first;
  m.block_mod4 = 0;
  m.index = 23;
  m.request_ack = true;
  EXPECT_EQ(rx.accept(m, reply), ReassemblyResult::Accepted);
  EXPECT_TRUE(reply);
  EXPECT_EQ(rx.block_ack(0).have, 1u << 23);
  EXPECT_EQ(rx.block_ack(0).block_crc, 0);  // incomplete: no block CRC
  // A start while the message is incomplete replaces it.
  EXPECT_EQ(rx.open(tx.start_frame()), ReassemblyResult::Restarted);
  EXPECT_EQ(rx.block_ack(0).have, 0u);
}

TEST(LinkBulk, TimeoutSendsOneProbeAndBacksOff) {
  const auto msg = pattern(70, 6);  // 10 frames
  BulkSender tx;
  ASSERT_TRUE(tx.start(LargeKind::MapUpdate, msg, 0));
  while (tx.peek()) tx.sent(1000, kRto_us, kRtoMax_us);
  ASSERT_EQ(tx.due_us(), 1000u + kRto_us);
  EXPECT_FALSE(tx.on_timer(1000 + kRto_us - 1));
  EXPECT_TRUE(tx.on_timer(1000 + kRto_us));
  const auto probe = tx.peek();
  ASSERT_TRUE(probe);
  EXPECT_EQ(probe->index, 9);  // the highest frame not known held
  EXPECT_TRUE(probe->request_ack);
  tx.sent(20'000, kRto_us, kRtoMax_us);
  EXPECT_FALSE(tx.peek());
  EXPECT_EQ(tx.due_us(), 20'000u + 2 * kRto_us);  // doubled
  // A BlockAck after a timeout gives no RTT sample (Karn).
  std::optional<std::uint32_t> rtt;
  EXPECT_EQ(tx.on_block_ack(BlockAckMsg{.block = 0, .have = 1u << 9}, 21'000, rtt),
            BulkSender::AckResult::Repeat);
  EXPECT_FALSE(rtt);
  EXPECT_EQ(tx.peek()->index, 0);
}

}  // namespace
}  // namespace rig::link
