// Segmentation and reassembly (PROTOCOL.md §4): round trips through the real frame codec,
// and every way a segment stream can be wrong is rejected without delivering anything.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "link/crc.hpp"
#include "link/segment.hpp"

namespace rig::link {
namespace {

std::vector<std::uint8_t> pattern(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

// Segments of `msg`, each through encode_segment/decode_frame (so the wire form is tested).
std::vector<SegmentMsg> segments_of(const std::vector<std::uint8_t>& msg, LargeKind kind,
                                    std::uint8_t tid) {
  Segmenter seg;
  EXPECT_TRUE(seg.start(kind, msg, tid));
  std::vector<SegmentMsg> out;
  std::uint8_t seq = 0;
  while (seg.active()) {
    CanFrame f;
    EXPECT_EQ(encode_segment(seg.next(), Direction::Down, 4, {0, seq++}, f), EncodeError::None);
    DecodedFrame d;
    EXPECT_EQ(decode_frame(f, d), FrameError::None);
    out.push_back(std::get<SegmentMsg>(d.body));
  }
  return out;
}

// Feeds segments; returns the results, and the delivered message if any.
std::vector<ReassemblyResult> feed(Reassembler& r, const std::vector<SegmentMsg>& segs,
                                   std::vector<std::uint8_t>* delivered = nullptr) {
  std::vector<ReassemblyResult> results;
  for (const auto& s : segs) {
    results.push_back(r.accept(s));
    if (results.back() == ReassemblyResult::Complete && delivered)
      delivered->assign(r.message().begin(), r.message().end());
  }
  return results;
}

bool any_complete(const std::vector<ReassemblyResult>& rs) {
  for (auto r : rs)
    if (r == ReassemblyResult::Complete) return true;
  return false;
}

TEST(LinkSegment, RoundTripOfEverySizeClass) {
  for (std::size_t n : {0u, 1u, 4u, 5u, 6u, 10u, 11u, 333u, 4095u, 4096u}) {
    const auto msg = pattern(n, static_cast<std::uint32_t>(n));
    const auto segs = segments_of(msg, LargeKind::MapUpdate, 3);
    EXPECT_EQ(segs.size(), segment_count(n)) << n;
    Reassembler r;
    std::vector<std::uint8_t> got;
    const auto results = feed(r, segs, &got);
    EXPECT_EQ(results.back(), ReassemblyResult::Complete) << n;
    EXPECT_EQ(got, msg) << n;
    EXPECT_EQ(r.kind(), LargeKind::MapUpdate);
  }
  // 4 KiB: 1 start frame + ceil(4096/5) = 820 payload frames.
  EXPECT_EQ(segment_count(4096), 821u);
}

TEST(LinkSegment, BadMessageCrcDeliversNothing) {
  const auto msg = pattern(100, 1);
  auto segs = segments_of(msg, LargeKind::PlanUpdate, 0);
  segs[7].payload[2] ^= 0x40;  // corruption the frame CRC did not see (e.g. before encoding)
  Reassembler r;
  const auto results = feed(r, segs);
  EXPECT_EQ(results.back(), ReassemblyResult::BadMessageCrc);
  EXPECT_FALSE(any_complete(results));
  EXPECT_TRUE(r.message().empty());
}

TEST(LinkSegment, MissingSegmentIsRejected) {
  const auto msg = pattern(60, 2);
  auto segs = segments_of(msg, LargeKind::MapUpdate, 1);
  segs.erase(segs.begin() + 4);
  Reassembler r;
  const auto results = feed(r, segs);
  EXPECT_EQ(results[4], ReassemblyResult::BadIndex);
  for (std::size_t i = 5; i < results.size(); ++i) EXPECT_EQ(results[i], ReassemblyResult::NoStart);
  EXPECT_FALSE(any_complete(results));
}

TEST(LinkSegment, SixteenMissingSegmentsAreCaughtByLengthOrCrc) {
  // The 4-bit index wraps: losing exactly 16 segments realigns it. The total length and the
  // message CRC must still refuse the result.
  const auto msg = pattern(200, 3);
  auto segs = segments_of(msg, LargeKind::MapUpdate, 1);
  segs.erase(segs.begin() + 3, segs.begin() + 19);
  Reassembler r;
  const auto results = feed(r, segs);
  EXPECT_FALSE(any_complete(results));
  EXPECT_TRUE(is_error(results.back()));
}

TEST(LinkSegment, DuplicateAndOutOfOrderAreRejected) {
  const auto msg = pattern(40, 4);
  const auto segs = segments_of(msg, LargeKind::OperatorText, 2);
  {
    auto dup = segs;
    dup.insert(dup.begin() + 3, dup[2]);
    Reassembler r;
    const auto results = feed(r, dup);
    EXPECT_EQ(results[3], ReassemblyResult::BadIndex);
    EXPECT_FALSE(any_complete(results));
  }
  {
    auto swapped = segs;
    std::swap(swapped[2], swapped[3]);
    Reassembler r;
    const auto results = feed(r, swapped);
    EXPECT_EQ(results[2], ReassemblyResult::BadIndex);
    EXPECT_FALSE(any_complete(results));
  }
}

TEST(LinkSegment, WrongTransferNoStartTooLongAndEarlyEnd) {
  const auto msg = pattern(30, 5);
  auto segs = segments_of(msg, LargeKind::MapUpdate, 1);
  Reassembler r;
  {
    auto other = segs;
    other[3].transfer_id = 2;
    EXPECT_EQ(feed(r, other)[3], ReassemblyResult::WrongTransfer);
  }
  {
    std::vector<SegmentMsg> no_start(segs.begin() + 1, segs.end());
    const auto results = feed(r, no_start);
    EXPECT_EQ(results[0], ReassemblyResult::NoStart);
    EXPECT_FALSE(any_complete(results));
  }
  {
    SegmentMsg start = segs[0];
    start.total_len = kMaxLargeMessage + 1;
    EXPECT_EQ(r.accept(start), ReassemblyResult::TooLong);
  }
  {
    auto early = segs;
    early[3].end = true;  // claims to be last with 4 of 7 segments
    const auto results = feed(r, early);
    EXPECT_EQ(results[3], ReassemblyResult::LengthMismatch);
    EXPECT_FALSE(any_complete(results));
  }
}

TEST(LinkSegment, NewStartAbandonsTheOldMessage) {
  const auto first = pattern(50, 6);
  const auto second = pattern(12, 7);
  const auto a = segments_of(first, LargeKind::MapUpdate, 0);
  const auto b = segments_of(second, LargeKind::PlanUpdate, 1);
  Reassembler r;
  std::vector<SegmentMsg> mixed(a.begin(), a.begin() + 4);
  mixed.insert(mixed.end(), b.begin(), b.end());
  std::vector<std::uint8_t> got;
  const auto results = feed(r, mixed, &got);
  EXPECT_EQ(results[4], ReassemblyResult::Restarted);
  EXPECT_EQ(results.back(), ReassemblyResult::Complete);
  EXPECT_EQ(got, second);
  EXPECT_EQ(r.kind(), LargeKind::PlanUpdate);
}

TEST(LinkSegment, EmptyMessageAfterAnAbandonedOneIsStillDelivered) {
  const auto first = pattern(50, 8);
  const auto a = segments_of(first, LargeKind::MapUpdate, 0);
  const auto empty = segments_of({}, LargeKind::OperatorText, 1);
  ASSERT_EQ(empty.size(), 1u);
  Reassembler r;
  EXPECT_EQ(r.accept(a[0]), ReassemblyResult::Accepted);
  EXPECT_EQ(r.accept(a[1]), ReassemblyResult::Accepted);
  EXPECT_EQ(r.accept(empty[0]), ReassemblyResult::Complete);
  EXPECT_TRUE(r.message().empty());
  EXPECT_EQ(r.kind(), LargeKind::OperatorText);
  EXPECT_EQ(r.accept(a[2]), ReassemblyResult::NoStart);  // the abandoned one stays abandoned
}

TEST(LinkSegment, RandomGarbageNeverCompletesWithWrongBytes) {
  // Random segment streams: whatever the reassembler completes must match its own CRC-16
  // (it can only be a message someone really segmented).
  std::mt19937 rng(42);
  Reassembler r;
  int completes = 0;
  std::uint16_t announced_crc = 0;  // of the start segment that opened the message
  for (int i = 0; i < 50000; ++i) {
    SegmentMsg s;
    s.start = rng() % 8 == 0;
    s.end = rng() % 4 == 0;
    s.transfer_id = rng() % 2;
    s.index = rng() % 3;
    s.kind = LargeKind::MapUpdate;
    s.total_len = static_cast<std::uint16_t>(rng() % 12);
    s.message_crc = static_cast<std::uint16_t>(rng() % 4);  // small space: collisions happen
    s.payload_len = static_cast<std::uint8_t>(1 + rng() % 5);
    for (auto& b : s.payload) b = static_cast<std::uint8_t>(rng() % 2);
    const auto result = r.accept(s);
    if (s.start) announced_crc = s.message_crc;
    if (result == ReassemblyResult::Complete) {
      ++completes;
      EXPECT_EQ(crc16(r.message()), announced_crc);
    }
    if (i % 100 == 0) {  // a genuine message amid the garbage must still come through whole
      const auto msg = pattern(1 + i % 37, static_cast<std::uint32_t>(i));
      std::vector<std::uint8_t> got;
      const auto results = feed(r, segments_of(msg, LargeKind::PlanUpdate, 1));
      EXPECT_EQ(results.back(), ReassemblyResult::Complete);
      got.assign(r.message().begin(), r.message().end());
      EXPECT_EQ(got, msg);
      ++completes;
    }
  }
  EXPECT_GT(completes, 0) << "the generator should produce some valid messages";
}

}  // namespace
}  // namespace rig::link
