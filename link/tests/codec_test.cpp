// Codec: CRC check values and error-detection strength, byte-exact layouts (PROTOCOL.md §3),
// round trips of every message type, and a typed error for every kind of bad input.
#include <gtest/gtest.h>

#include <limits>
#include <string_view>
#include <vector>

#include "link/can_id.hpp"
#include "link/crc.hpp"
#include "link/describe.hpp"
#include "link/messages.hpp"

namespace rig::link {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(LinkCrc, CheckValuesOfTheCatalogue) {
  // The standard "check" values of CRC-8/AUTOSAR and CRC-16/CCITT-FALSE over "123456789".
  EXPECT_EQ(crc8(bytes_of("123456789")), 0xDF);
  EXPECT_EQ(crc16(bytes_of("123456789")), 0x29B1);
}

CanFrame assign_frame() {
  CanFrame f;
  const ActionAssignMsg m{1234, route::Action::TurnRight, {65535, 1023, route::Dir::W}};
  EXPECT_EQ(encode_app(m, Direction::Down, 3, {2, 41}, f), EncodeError::None);
  return f;
}

// Every pattern of 1, 2 or 3 flipped bits among the 11 id bits and all data bits (the CRC
// byte included) must be rejected: proves the Hamming distance >= 4 claimed in crc.hpp for the
// frame lengths we use. The one exception (PROTOCOL.md §1, §12.1): 2 or 3 flipped id bits can
// turn a frame into a SegmentData frame, which has no crc8; the session takes such a frame
// only into an open large message, whose block and message CRCs catch it. No single flipped
// bit does (the SegmentData code's five neighbours are free codes).
void expect_all_small_errors_detected(const CanFrame& good) {
  const int bits = 11 + 8 * good.len;
  auto flip = [](CanFrame& f, int b) {
    if (b < 11) f.id ^= 1u << b;
    else f.data[(b - 11) / 8] ^= static_cast<std::uint8_t>(1u << ((b - 11) % 8));
  };
  DecodedFrame d;
  ASSERT_EQ(decode_frame(good, d), FrameError::None);
  int undetected = 0;
  std::array<int, 4> as_data{};  // errors of 1, 2, 3 bits that decode as SegmentData
  auto check = [&](std::initializer_list<int> flips) {
    CanFrame f = good;
    for (int b : flips) flip(f, b);
    if (decode_frame(f, d) != FrameError::None) return;
    if (d.type == MsgType::SegmentData) ++as_data[flips.size()];
    else ++undetected;
  };
  for (int a = 0; a < bits; ++a) {
    check({a});
    for (int b = a + 1; b < bits; ++b) {
      check({a, b});
      for (int c = b + 1; c < bits; ++c) check({a, b, c});
    }
  }
  EXPECT_EQ(undetected, 0) << "frame length " << int(good.len);
  EXPECT_EQ(as_data[1], 0) << "frame length " << int(good.len);
}

// On the CRC function alone (no other check of decode_frame can hide a miss): for every
// frame length the rig uses (2 id bytes + 1..7 data bytes before the CRC byte), every
// pattern of 1, 2 or 3 flipped bits across the 11 id bits, the data bits and the CRC byte
// changes the relation crc8(id, data) == crc byte. That is Hamming distance >= 4.
TEST(LinkCrc, Crc8HasHammingDistanceFourOverEveryRigFrameLength) {
  for (int data_len = 1; data_len <= 7; ++data_len) {
    // Message: 2 id bytes (5 fixed zero bits + 11 id bits) then data; codeword = message + crc.
    std::vector<std::uint8_t> word(2 + data_len + 1);
    for (std::size_t i = 0; i < word.size(); ++i) word[i] = static_cast<std::uint8_t>(0x5A + 37 * i);
    word[0] &= 0x07;  // the id's top 5 bits are always zero
    const std::size_t msg_len = word.size() - 1;
    word.back() = crc8({word.data(), msg_len});
    std::vector<int> bits;  // flippable bit positions: id bits 0..10, then every data/crc bit
    for (int b = 5; b < 16; ++b) bits.push_back(b);
    for (int b = 16; b < static_cast<int>(8 * word.size()); ++b) bits.push_back(b);
    auto flip = [&](std::vector<std::uint8_t>& w, int b) { w[b / 8] ^= static_cast<std::uint8_t>(0x80 >> (b % 8)); };
    auto valid = [&](const std::vector<std::uint8_t>& w) { return crc8({w.data(), msg_len}) == w.back(); };
    ASSERT_TRUE(valid(word));
    int undetected = 0;
    const std::size_t n = bits.size();
    for (std::size_t a = 0; a < n; ++a) {
      auto w1 = word;
      flip(w1, bits[a]);
      undetected += valid(w1);
      for (std::size_t b = a + 1; b < n; ++b) {
        auto w2 = w1;
        flip(w2, bits[b]);
        undetected += valid(w2);
        for (std::size_t c = b + 1; c < n; ++c) {
          auto w3 = w2;
          flip(w3, bits[c]);
          undetected += valid(w3);
        }
      }
    }
    EXPECT_EQ(undetected, 0) << data_len << " data bytes before the CRC";
  }
}

TEST(LinkCrc, DetectsEveryOneTwoAndThreeBitError) {
  expect_all_small_errors_detected(assign_frame());  // 8 bytes
  CanFrame hb;
  ASSERT_EQ(encode_heartbeat({7, 12, NodeStatus::Ready}, Direction::Up, 3, hb), EncodeError::None);
  expect_all_small_errors_detected(hb);  // 6 bytes
  CanFrame ack;
  ASSERT_EQ(encode_ack({1, 9, 0x0005}, Direction::Down, 15, ack), EncodeError::None);
  expect_all_small_errors_detected(ack);  // 4 bytes
}

TEST(LinkCanId, LayoutAndFilters) {
  // ActionAssign = code 0x08, Down, node 3: 0x08<<5 | 0<<4 | 3.
  EXPECT_EQ(make_can_id(MsgType::ActionAssign, Direction::Down, 3), 0x103u);
  EXPECT_EQ(make_can_id(MsgType::Heartbeat, Direction::Up, 3), 0x213u);
  EXPECT_EQ(make_can_id(MsgType::Segment, Direction::Up, 15), 0x31Fu);
  EXPECT_EQ(priority_class(MsgType::Ack), 0);
  EXPECT_EQ(priority_class(MsgType::ExecReport), 1);
  EXPECT_EQ(priority_class(MsgType::Heartbeat), 2);
  EXPECT_EQ(priority_class(MsgType::Segment), 3);
  auto matches = [](RxFilter flt, std::uint32_t id) { return (id & flt.mask) == (flt.id & flt.mask); };
  const auto host3 = control_host_rx_filter(3);
  const auto planner3 = planner_rx_filter(3);
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    const auto fields = decode_can_id(id);
    EXPECT_EQ(matches(kRigRxFilter, id), (id & 0x400) == 0);
    if (!fields) continue;
    EXPECT_EQ(matches(kPlannerRxFilter, id), fields->direction == Direction::Up) << id;
    EXPECT_EQ(matches(host3, id), fields->direction == Direction::Down && fields->node == 3) << id;
    EXPECT_EQ(matches(planner3, id), fields->direction == Direction::Up && fields->node == 3) << id;
  }
  // Extended and remote frames never match (the flags are part of every mask).
  EXPECT_FALSE(matches(kRigRxFilter, 0x103u | kCanEffFlag));
  EXPECT_FALSE(matches(host3, 0x103u | kCanRtrFlag));
}

TEST(LinkCodec, ActionAssignIsByteExact) {
  // PROTOCOL.md §3.3 example: aid 1234 turn-right S(65535,1023,W), node 3, tag 2, seq 41.
  const CanFrame f = assign_frame();
  EXPECT_EQ(f.id, 0x103u);
  ASSERT_EQ(f.len, 8);
  // [tag 2|seq 41]=0xA9; aid 1234=0x4D2 | right(2)<<11 | W(3)<<14 = 0xD4D2; x FFFF; y 03FF.
  const std::uint8_t want[7] = {0xA9, 0xD2, 0xD4, 0xFF, 0xFF, 0xFF, 0x03};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(f.data[i], want[i]) << "byte " << i;
  EXPECT_EQ(f.data[7], frame_crc8(f));
  EXPECT_EQ(f.data[7], 0x29);  // the value PROTOCOL.md prints
}

template <class M>
M round_trip(const M& m, Direction d, SeqHeader h = {1, 17}) {
  CanFrame f;
  EXPECT_EQ(encode_app(AppMessage{m}, d, 5, h, f), EncodeError::None);
  DecodedFrame out;
  EXPECT_EQ(decode_frame(f, out), FrameError::None);
  EXPECT_EQ(out.type, type_of(AppMessage{m}));
  EXPECT_EQ(out.direction, d);
  EXPECT_EQ(out.node, 5);
  EXPECT_EQ(out.header, h);
  const auto* app = std::get_if<AppMessage>(&out.body);
  EXPECT_NE(app, nullptr);
  const auto* back = app ? std::get_if<M>(app) : nullptr;
  EXPECT_NE(back, nullptr);
  return back ? *back : M{};
}

TEST(LinkCodec, RoundTripEveryAppMessage) {
  const ActionRequestMsg req{3, 7};
  EXPECT_EQ(round_trip(req, Direction::Up), req);
  for (int a = 0; a < route::kActionCount; ++a)
    for (auto dir : {route::Dir::N, route::Dir::E, route::Dir::S, route::Dir::W}) {
      const ActionAssignMsg as{static_cast<ActionId>(2047 - a), static_cast<route::Action>(a),
                               {1024 + a, 65535 - a, dir}};
      EXPECT_EQ(round_trip(as, Direction::Down, {3, 63}), as);
    }
  for (int r = 0; r <= static_cast<int>(route::kLastFailReason); ++r) {
    // Both ends of the 15-bit displacement, with and without the untrusted bit.
    const ExecReportMsg ex{2000, static_cast<route::FailReason>(r), -127, 127, route::Dir::E,
                           r % 2 ? kMaxReportDisplacement_cm : kMinReportDisplacement_cm, r % 3 == 0};
    EXPECT_EQ(round_trip(ex, Direction::Up, {0, 0}), ex);
  }
  const CancelMsg c{2047, 255};
  EXPECT_EQ(round_trip(c, Direction::Down), c);
  const CancelConfirmMsg cc{12, 5, 3};
  EXPECT_EQ(round_trip(cc, Direction::Up), cc);
  for (const ResyncStateMsg rs : {ResyncStateMsg{{65535, 0}, route::Dir::S, kMaxResyncDisplacement_cm, false},
                                  ResyncStateMsg{{0, 65535}, route::Dir::W, kMinResyncDisplacement_cm, true},
                                  ResyncStateMsg{{7, 9}, route::Dir::N, -1, false}})
    EXPECT_EQ(round_trip(rs, Direction::Up), rs);
}

TEST(LinkCodec, RoundTripSessionFrames) {
  CanFrame f;
  DecodedFrame d;
  const AckMsg ack{3, 63, 0x7FFF};
  ASSERT_EQ(encode_ack(ack, Direction::Up, 1, f), EncodeError::None);
  EXPECT_EQ(f.len, 4);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<AckMsg>(d.body), ack);
  const HeartbeatMsg hb{65535, 0, NodeStatus::Executing};
  ASSERT_EQ(encode_heartbeat(hb, Direction::Down, 15, f), EncodeError::None);
  EXPECT_EQ(f.len, 6);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<HeartbeatMsg>(d.body), hb);
  EXPECT_EQ(d.type, MsgType::Heartbeat);

  SegmentMsg start;
  start.transfer_id = 2;
  start.kind = LargeKind::OperatorText;
  start.total_len = 4096;
  start.message_crc = 0xBEEF;
  ASSERT_EQ(encode_segment(start, Direction::Down, 2, {1, 2}, f), EncodeError::None);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<SegmentMsg>(d.body), start);
  const SegmentMsg empty{.end = true, .transfer_id = 3, .kind = LargeKind::PlanUpdate,
                         .total_len = 0, .message_crc = 0xFFFF};
  ASSERT_EQ(encode_segment(empty, Direction::Up, 2, {1, 3}, f), EncodeError::None);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<SegmentMsg>(d.body), empty);

  const SegmentDataMsg last{.block_mod4 = 3, .request_ack = true, .index = 23, .len = 2,
                            .bytes = {0xAB, 0xCD}};
  ASSERT_EQ(encode_segment_data(last, Direction::Up, 2, f), EncodeError::None);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[0], 0xF7);  // 3 << 6 | req << 5 | 23: no crc8 on this frame
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<SegmentDataMsg>(d.body), last);
  const BlockAckMsg ba{.tag = 2, .transfer_id = 1, .restart = false, .block = 24, .have = 0x00A5F0,
                       .block_crc = 0};
  ASSERT_EQ(encode_block_ack(ba, Direction::Down, 2, f), EncodeError::None);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.id, 0x062u);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<BlockAckMsg>(d.body), ba);
  const BlockAckMsg restart{.tag = 2, .transfer_id = 1, .restart = true};
  ASSERT_EQ(encode_block_ack(restart, Direction::Down, 2, f), EncodeError::None);
  EXPECT_EQ(f.data[0], 0x91);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<BlockAckMsg>(d.body), restart);
}

CanFrame resealed(CanFrame f) {
  f.data[f.len - 1] = frame_crc8(f);
  return f;
}

TEST(LinkCodec, EveryKindOfBadInputHasItsError) {
  DecodedFrame d;
  const CanFrame good = assign_frame();
  CanFrame f = good;
  f.data[7] ^= 0x01;
  EXPECT_EQ(decode_frame(f, d), FrameError::BadCrc);
  f = good;
  f.data[3] ^= 0x10;
  EXPECT_EQ(decode_frame(f, d), FrameError::BadCrc);
  f = good;
  f.len = 7;
  EXPECT_EQ(decode_frame(f, d), FrameError::WrongLength);
  f = good;
  f.len = 9;
  EXPECT_EQ(decode_frame(f, d), FrameError::WrongLength);
  f = good;
  f.id = 0x0A3;  // code 0x05: a free slot in P0
  EXPECT_EQ(decode_frame(resealed(f), d), FrameError::UnknownType);
  f = good;
  f.id |= 0x400;
  EXPECT_EQ(decode_frame(resealed(f), d), FrameError::NotRigFrame);
  f = good;
  f.extended = true;
  EXPECT_EQ(decode_frame(f, d), FrameError::NotRigFrame);
  f = good;
  f.remote = true;
  EXPECT_EQ(decode_frame(f, d), FrameError::NotRigFrame);
  f = good;
  f.id &= ~0x0Fu;  // node 0
  EXPECT_EQ(decode_frame(resealed(f), d), FrameError::ReservedNode);
  f = good;
  f.id |= 0x10;  // an ActionAssign travelling Up
  EXPECT_EQ(decode_frame(resealed(f), d), FrameError::WrongDirection);
  f = good;
  f.data[2] = static_cast<std::uint8_t>((f.data[2] & ~0x38) | (7 << 3));  // action 7
  EXPECT_EQ(decode_frame(resealed(f), d), FrameError::BadField);

  CanFrame hb;
  ASSERT_EQ(encode_heartbeat({5, 6, NodeStatus::Ready}, Direction::Up, 3, hb), EncodeError::None);
  hb.data[0] = hb.data[1] = 0;  // epoch 0
  EXPECT_EQ(decode_frame(resealed(hb), d), FrameError::BadField);
  CanFrame cc;
  ASSERT_EQ(encode_app(CancelConfirmMsg{1, 2, 2}, Direction::Up, 3, {}, cc), EncodeError::None);
  cc.data[4] = 3;  // cancelled > count
  EXPECT_EQ(decode_frame(resealed(cc), d), FrameError::BadField);
  CanFrame rep;
  ASSERT_EQ(encode_app(ExecReportMsg{}, Direction::Up, 3, {}, rep), EncodeError::None);
  rep.data[2] |= 7 << 3;  // reason 7, the last the 3-bit field holds, exists
  ASSERT_EQ(decode_frame(resealed(rep), d), FrameError::None);
  EXPECT_EQ(std::get<ExecReportMsg>(std::get<AppMessage>(d.body)).reason, route::FailReason::TargetNotAhead);
  CanFrame far;
  ASSERT_EQ(encode_app(ExecReportMsg{}, Direction::Up, 3, {}, far), EncodeError::None);
  far.data[3] = 0x80;  // dp_dx -128 with dp_dy 0: half a "far" marker
  EXPECT_EQ(decode_frame(resealed(far), d), FrameError::BadField);
  CanFrame seg;
  ASSERT_EQ(encode_segment(SegmentMsg{.total_len = 5}, Direction::Up, 3, {}, seg), EncodeError::None);
  seg.data[1] &= 0x7F;  // S = 0: the old continuation frames are gone (PROTOCOL.md §12.1)
  EXPECT_EQ(decode_frame(resealed(seg), d), FrameError::BadField);
  seg.len = 5;
  EXPECT_EQ(decode_frame(resealed(seg), d), FrameError::WrongLength);
  CanFrame data;
  ASSERT_EQ(encode_segment_data(SegmentDataMsg{.index = 0, .len = 1}, Direction::Up, 3, data), EncodeError::None);
  data.data[0] = 24;  // index past the block
  EXPECT_EQ(decode_frame(data, d), FrameError::BadField);
  data.len = 1;  // no payload
  EXPECT_EQ(decode_frame(data, d), FrameError::WrongLength);
  CanFrame ba;
  ASSERT_EQ(encode_block_ack(BlockAckMsg{}, Direction::Up, 3, ba), EncodeError::None);
  ba.data[1] = 25;  // block past kMaxBlocks
  EXPECT_EQ(decode_frame(resealed(ba), d), FrameError::BadField);
  ba.data[1] = 0;
  ba.data[0] = 0x02;  // a reserved bit
  EXPECT_EQ(decode_frame(resealed(ba), d), FrameError::BadField);
  ba.data[0] = 0x01;  // restart with a bitmap
  ba.data[2] = 1;
  EXPECT_EQ(decode_frame(resealed(ba), d), FrameError::BadField);
}

TEST(LinkCodec, EncoderRefusesWhatDoesNotFit) {
  CanFrame f;
  EXPECT_EQ(encode_app(ActionAssignMsg{0, route::Action::GoAhead, {65536, 0, route::Dir::N}},
                       Direction::Down, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(ActionAssignMsg{2048, route::Action::GoAhead, {}}, Direction::Down, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(ActionAssignMsg{}, Direction::Up, 3, {}, f), EncodeError::WrongDirection);
  EXPECT_EQ(encode_app(ActionAssignMsg{}, Direction::Down, 0, {}, f), EncodeError::BadNode);
  EXPECT_EQ(encode_app(ActionAssignMsg{}, Direction::Down, 16, {}, f), EncodeError::BadNode);
  EXPECT_EQ(encode_app(ResyncStateMsg{{0, 0}, route::Dir::N, 4096}, Direction::Up, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(ResyncStateMsg{{0, 0}, route::Dir::N, -4097}, Direction::Up, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(ExecReportMsg{.displacement_cm = 16384}, Direction::Up, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(ExecReportMsg{.displacement_cm = -16385}, Direction::Up, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(CancelMsg{0, 0}, Direction::Down, 3, {}, f), EncodeError::OutOfRange);
  ExecReportMsg bad_reason;
  bad_reason.reason = static_cast<route::FailReason>(8);  // not a FailReason: past the 3-bit field
  EXPECT_EQ(encode_app(bad_reason, Direction::Up, 3, {}, f), EncodeError::OutOfRange);
  SegmentMsg bad_kind;
  bad_kind.total_len = 3;
  bad_kind.kind = static_cast<LargeKind>(0);
  EXPECT_EQ(encode_segment(bad_kind, Direction::Up, 3, {}, f), EncodeError::OutOfRange);
  EXPECT_EQ(encode_heartbeat({0, 1, NodeStatus::Ready}, Direction::Down, 3, f),
            EncodeError::OutOfRange);
}

TEST(LinkCodec, ExecReportIsRelativeToTheActionCell) {
  route::ExecReport r;
  r.ok = false;
  r.reason = route::FailReason::LineEnded;
  r.last_decision_point = {1000, 7};
  r.heading = route::Dir::S;
  r.distance_since_dp_m = 1.2345;
  ExecReportMsg m;
  ASSERT_EQ(make_exec_report(99, r, {1003, 2}, m), ExecReportFit::Fits);
  EXPECT_EQ(m.dp_dx, -3);
  EXPECT_EQ(m.dp_dy, 5);
  EXPECT_EQ(m.displacement_cm, 123);  // rounded to the nearest cm
  EXPECT_FALSE(m.position_untrusted);
  EXPECT_FALSE(m.far_decision_point());
  const route::ExecReport back = to_route_report(m, {1003, 2});
  EXPECT_FALSE(back.ok);
  EXPECT_EQ(back.reason, route::FailReason::LineEnded);
  EXPECT_EQ(back.last_decision_point, (route::Cell{1000, 7}));
  EXPECT_EQ(back.heading, route::Dir::S);
  EXPECT_DOUBLE_EQ(back.distance_since_dp_m, 1.23);
  EXPECT_TRUE(back.position_trusted);
  // 127 cells still fit; 128 (or -128) do not: the sentinel asks for a ResyncState.
  r.last_decision_point = {1003 + 127, 2 - 127};
  ASSERT_EQ(make_exec_report(99, r, {1003, 2}, m), ExecReportFit::Fits);
  EXPECT_EQ(to_route_report(m, {1003, 2}).last_decision_point, r.last_decision_point);
  r.last_decision_point = {1003 - 128, 2};
  ASSERT_EQ(make_exec_report(99, r, {1003, 2}, m), ExecReportFit::FarDecisionPoint);
  EXPECT_TRUE(m.far_decision_point());
  EXPECT_EQ(m.action_id, 99);
  EXPECT_EQ(m.reason, route::FailReason::LineEnded);
  CanFrame f;
  ASSERT_EQ(encode_app(m, Direction::Up, 3, {1, 2}, f), EncodeError::None);
  EXPECT_EQ(describe_frame(f),
            "153 up   n3 exec-report tag=1 seq=2 aid=99 fail line-ended dp=far heading=S disp=+123cm");
  ExecReportMsg untouched;
  const ExecReportMsg before = untouched;
  r.last_decision_point = {1000, 7};
  r.ok = true;  // ok with a failure reason is contradictory
  EXPECT_EQ(make_exec_report(99, r, {1003, 2}, untouched), ExecReportFit::Invalid);
  EXPECT_EQ(make_exec_report(2048, route::ExecReport{}, {0, 0}, untouched), ExecReportFit::Invalid);
  EXPECT_EQ(untouched, before);
}

// Fuzz finding: make_exec_report subtracted ints (overflow for an extreme decision point)
// and refused distances it should have saturated. Now: defined for every input, and a
// number that does not fit is saturated and marked untrusted, never sent as if true.
TEST(LinkCodec, ExecReportSaturatesInsteadOfOverflowing) {
  route::ExecReport r;
  r.last_decision_point = {std::numeric_limits<int>::max(), std::numeric_limits<int>::min()};
  ExecReportMsg m;
  ASSERT_EQ(make_exec_report(5, r, {-5, 5}, m), ExecReportFit::FarDecisionPoint);
  EXPECT_TRUE(m.far_decision_point());
  r.last_decision_point = {std::numeric_limits<int>::min(), 0};
  ASSERT_EQ(make_exec_report(5, r, {std::numeric_limits<int>::max(), 0}, m), ExecReportFit::FarDecisionPoint);
  r.last_decision_point = {3, 9};
  const struct { double m; std::int16_t cm; bool untrusted; } cases[] = {
      {-0.986, -99, false},  // behind the decision point: signed, not refused
      {163.83, kMaxReportDisplacement_cm, false},
      {163.84, kMaxReportDisplacement_cm, true},
      {-163.85, kMinReportDisplacement_cm, true},
      {1e300, kMaxReportDisplacement_cm, true},
      {std::numeric_limits<double>::infinity(), kMaxReportDisplacement_cm, true},
      {-std::numeric_limits<double>::infinity(), kMinReportDisplacement_cm, true},
      {std::numeric_limits<double>::quiet_NaN(), 0, true},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.m);
    r.distance_since_dp_m = c.m;
    ASSERT_EQ(make_exec_report(5, r, {3, 9}, m), ExecReportFit::Fits);
    EXPECT_EQ(m.displacement_cm, c.cm);
    EXPECT_EQ(m.position_untrusted, c.untrusted);
    CanFrame f;
    EXPECT_EQ(encode_app(m, Direction::Up, 3, {}, f), EncodeError::None) << "every result is sendable";
    EXPECT_EQ(to_route_report(m, {3, 9}).position_trusted, !c.untrusted);
  }
  r.distance_since_dp_m = 1.0;
  r.position_trusted = false;  // the executor's own flag goes through
  ASSERT_EQ(make_exec_report(5, r, {3, 9}, m), ExecReportFit::Fits);
  EXPECT_TRUE(m.position_untrusted);
}

TEST(LinkCodec, ResyncSaturatesAndRefusesOnlyWhatHasNoFrame) {
  route::ExecReport r;
  r.last_decision_point = {65535, 0};
  r.heading = route::Dir::W;
  r.distance_since_dp_m = -1.97;
  ResyncStateMsg m;
  ASSERT_TRUE(make_resync(r, m));
  EXPECT_EQ(m.displacement_cm, -197);
  EXPECT_FALSE(m.position_untrusted);
  r.distance_since_dp_m = 41.0;  // beyond 13 bits of centimetres
  ASSERT_TRUE(make_resync(r, m));
  EXPECT_EQ(m.displacement_cm, kMaxResyncDisplacement_cm);
  EXPECT_TRUE(m.position_untrusted);
  r.distance_since_dp_m = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(make_resync(r, m));
  EXPECT_EQ(m.displacement_cm, 0);
  EXPECT_TRUE(m.position_untrusted);
  CanFrame f;
  EXPECT_EQ(encode_app(m, Direction::Up, 3, {}, f), EncodeError::None);
  const ResyncStateMsg before = m;
  for (const route::Cell c : {route::Cell{-1, 0}, route::Cell{0, 65536}, route::Cell{std::numeric_limits<int>::min(), 0}}) {
    r.last_decision_point = c;
    EXPECT_FALSE(make_resync(r, m));
    EXPECT_EQ(m, before) << "untouched";
  }
  // A far report completed from its ResyncState: the decision point from the resync, the
  // rest from the report, untrusted if either says so.
  ExecReportMsg far{.action_id = 7, .reason = route::FailReason::Obstacle, .dp_dx = kFarDecisionPoint,
                    .dp_dy = kFarDecisionPoint, .heading = route::Dir::E, .displacement_cm = 250};
  const route::ExecReport done =
      complete_far_report(far, ResyncStateMsg{{4000, 12}, route::Dir::E, 250, true});
  EXPECT_EQ(done.last_decision_point, (route::Cell{4000, 12}));
  EXPECT_DOUBLE_EQ(done.distance_since_dp_m, 2.5);
  EXPECT_EQ(done.reason, route::FailReason::Obstacle);
  EXPECT_FALSE(done.position_trusted);
}

// PROTOCOL.md §3.3, byte for byte: the displacement word of each message.
TEST(LinkCodec, DisplacementWordsAreByteExact) {
  CanFrame f;
  ASSERT_EQ(encode_app(ExecReportMsg{.action_id = 17, .reason = route::FailReason::Interrupted, .dp_dx = 0,
                                     .dp_dy = 0, .heading = route::Dir::W, .displacement_cm = -100,
                                     .position_untrusted = false},
                       Direction::Up, 3, {0, 4}, f),
            EncodeError::None);
  // -100 = 0x7F9C in 15 bits; trusted: bit 15 clear.
  EXPECT_EQ(f.data[5], 0x9C);
  EXPECT_EQ(f.data[6], 0x7F);
  EXPECT_EQ(describe_frame(f), "153 up   n3 exec-report tag=0 seq=4 aid=17 fail interrupted dp=+0,+0 heading=W disp=-100cm");
  ASSERT_EQ(encode_app(ExecReportMsg{.action_id = 17, .displacement_cm = 197, .position_untrusted = true},
                       Direction::Up, 3, {0, 4}, f),
            EncodeError::None);
  EXPECT_EQ(f.data[5], 0xC5);  // 197 = 0x00C5, | 0x8000 untrusted
  EXPECT_EQ(f.data[6], 0x80);
  ASSERT_EQ(encode_app(ResyncStateMsg{{3, 9}, route::Dir::W, -197, true}, Direction::Up, 3, {0, 5}, f),
            EncodeError::None);
  // -197 = 0x1F3B in 13 bits, | 0x2000 untrusted, | W (3) << 14 = 0xFF3B.
  EXPECT_EQ(f.data[5], 0x3B);
  EXPECT_EQ(f.data[6], 0xFF);
  EXPECT_EQ(describe_frame(f), "173 up   n3 resync-state tag=0 seq=5 dp=(3,9) heading=W disp=-197cm untrusted");
}

TEST(LinkCodec, FrameLengthsAndIdsMatchTheIdTable) {
  // PROTOCOL.md §2.1, node 3: (frame, id, len).
  CanFrame f;
  ASSERT_EQ(encode_ack({0, 0, 0}, Direction::Down, 3, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x003u);
  EXPECT_EQ(f.len, 4);
  ASSERT_EQ(encode_app(CancelMsg{1, 1}, Direction::Down, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x023u);
  EXPECT_EQ(f.len, 5);
  ASSERT_EQ(encode_app(CancelConfirmMsg{1, 1, 1}, Direction::Up, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x053u);
  EXPECT_EQ(f.len, 6);
  ASSERT_EQ(encode_app(ActionAssignMsg{}, Direction::Down, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x103u);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(encode_app(ActionRequestMsg{}, Direction::Up, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x133u);
  EXPECT_EQ(f.len, 4);
  ASSERT_EQ(encode_app(ExecReportMsg{}, Direction::Up, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x153u);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(encode_app(ResyncStateMsg{}, Direction::Up, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x173u);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(encode_heartbeat({1, 0, NodeStatus::Starting}, Direction::Up, 3, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x213u);
  EXPECT_EQ(f.len, 6);
  SegmentMsg s;
  s.total_len = 1;
  ASSERT_EQ(encode_segment(s, Direction::Down, 3, {}, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x303u);
  EXPECT_EQ(f.len, 8);
}

TEST(LinkDescribe, OneReadableLinePerFrame) {
  EXPECT_EQ(describe_frame(assign_frame()),
            "103 down n3 action-assign tag=2 seq=41 aid=1234 turn-right S(65535,1023,W)");
  CanFrame hb;
  ASSERT_EQ(encode_heartbeat({7, 12, NodeStatus::Ready}, Direction::Up, 3, hb), EncodeError::None);
  EXPECT_EQ(describe_frame(hb), "213 up   n3 heartbeat epoch=7 peer=12 status=ready");
  CanFrame bad = assign_frame();
  bad.data[7] ^= 0xFF;
  EXPECT_EQ(describe_frame(bad),
            "103 down n3 action-assign MALFORMED bad-crc (crc D6, expected 29) 8 bytes "
            "A9 D2 D4 FF FF FF 03 D6");
  // The remaining examples of PROTOCOL.md §7.
  CanFrame f;
  ASSERT_EQ(encode_ack({1, 9, 0x0005}, Direction::Up, 3, f), EncodeError::None);
  EXPECT_EQ(describe_frame(f), "013 up   n3 ack tag=1 next=9 sack=0005");
  ASSERT_EQ(encode_app(ExecReportMsg{17, route::FailReason::LineEnded, 0, -1, route::Dir::N, 35},
                       Direction::Up, 3, {0, 3}, f),
            EncodeError::None);
  EXPECT_EQ(describe_frame(f),
            "153 up   n3 exec-report tag=0 seq=3 aid=17 fail line-ended dp=+0,-1 heading=N disp=+35cm");
  SegmentMsg seg;
  seg.transfer_id = 2;
  seg.kind = LargeKind::MapUpdate;
  seg.total_len = 4096;
  seg.message_crc = 0xBEEF;
  ASSERT_EQ(encode_segment(seg, Direction::Down, 3, {1, 7}, f), EncodeError::None);
  EXPECT_EQ(describe_frame(f),
            "303 down n3 segment tag=1 seq=7 xfer=2 idx=0 start map-update len=4096 crc16=BEEF");
  CanFrame foreign;
  foreign.id = 0x7FF;
  foreign.len = 1;
  EXPECT_EQ(describe_frame(foreign), "7FF MALFORMED not-rig-frame 1 bytes 00");
}

}  // namespace
}  // namespace rig::link
