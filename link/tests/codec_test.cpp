// Codec: CRC check values and error-detection strength, byte-exact layouts (PROTOCOL.md §3),
// round trips of every message type, and a typed error for every kind of bad input.
#include <gtest/gtest.h>

#include <string_view>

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
// frame lengths we use.
void expect_all_small_errors_detected(const CanFrame& good) {
  const int bits = 11 + 8 * good.len;
  auto flip = [](CanFrame& f, int b) {
    if (b < 11) f.id ^= 1u << b;
    else f.data[(b - 11) / 8] ^= static_cast<std::uint8_t>(1u << ((b - 11) % 8));
  };
  DecodedFrame d;
  ASSERT_EQ(decode_frame(good, d), FrameError::None);
  int undetected = 0;
  auto check = [&](std::initializer_list<int> flips) {
    CanFrame f = good;
    for (int b : flips) flip(f, b);
    if (decode_frame(f, d) == FrameError::None) ++undetected;
  };
  for (int a = 0; a < bits; ++a) {
    check({a});
    for (int b = a + 1; b < bits; ++b) {
      check({a, b});
      for (int c = b + 1; c < bits; ++c) check({a, b, c});
    }
  }
  EXPECT_EQ(undetected, 0) << "frame length " << int(good.len);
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
    const ExecReportMsg ex{2000, static_cast<route::FailReason>(r), -127, 127, route::Dir::E,
                           65535};
    EXPECT_EQ(round_trip(ex, Direction::Up, {0, 0}), ex);
  }
  const CancelMsg c{2047, 255};
  EXPECT_EQ(round_trip(c, Direction::Down), c);
  const CancelConfirmMsg cc{12, 5, 3};
  EXPECT_EQ(round_trip(cc, Direction::Up), cc);
  const ResyncStateMsg rs{{65535, 0}, route::Dir::S, kMaxResyncDistance_mm};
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
  start.start = true;
  start.transfer_id = 2;
  start.kind = LargeKind::OperatorText;
  start.total_len = 4096;
  start.message_crc = 0xBEEF;
  ASSERT_EQ(encode_segment(start, Direction::Down, 2, {1, 2}, f), EncodeError::None);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<SegmentMsg>(d.body), start);
  SegmentMsg last;
  last.end = true;
  last.transfer_id = 2;
  last.index = 15;
  last.payload_len = 2;
  last.payload = {0xAB, 0xCD, 0, 0, 0};
  ASSERT_EQ(encode_segment(last, Direction::Up, 2, {1, 3}, f), EncodeError::None);
  EXPECT_EQ(f.len, 5);
  ASSERT_EQ(decode_frame(f, d), FrameError::None);
  EXPECT_EQ(std::get<SegmentMsg>(d.body), last);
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
  f.id = 0x063;  // code 0x03: a free slot in P0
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
  SegmentMsg mid;
  mid.index = 1;
  mid.payload_len = 5;
  ASSERT_EQ(encode_segment(mid, Direction::Up, 3, {}, seg), EncodeError::None);
  seg.len = 7;  // a middle segment must carry exactly 5 bytes
  EXPECT_EQ(decode_frame(resealed(seg), d), FrameError::WrongLength);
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
  EXPECT_EQ(encode_app(ResyncStateMsg{{0, 0}, route::Dir::N, 16384}, Direction::Up, 3, {}, f),
            EncodeError::OutOfRange);
  EXPECT_EQ(encode_app(CancelMsg{0, 0}, Direction::Down, 3, {}, f), EncodeError::OutOfRange);
  ExecReportMsg bad_reason;
  bad_reason.reason = static_cast<route::FailReason>(8);  // not a FailReason: past the 3-bit field
  EXPECT_EQ(encode_app(bad_reason, Direction::Up, 3, {}, f), EncodeError::OutOfRange);
  SegmentMsg bad_kind;
  bad_kind.start = true;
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
  EXPECT_EQ(m.distance_since_dp_mm, 1235);  // rounded to the nearest mm
  EXPECT_FALSE(m.far_decision_point());
  const route::ExecReport back = to_route_report(m, {1003, 2});
  EXPECT_FALSE(back.ok);
  EXPECT_EQ(back.reason, route::FailReason::LineEnded);
  EXPECT_EQ(back.last_decision_point, (route::Cell{1000, 7}));
  EXPECT_EQ(back.heading, route::Dir::S);
  EXPECT_DOUBLE_EQ(back.distance_since_dp_m, 1.235);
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
            "153 up   n3 exec-report tag=1 seq=2 aid=99 fail line-ended dp=far heading=S dist=1235mm");
  ExecReportMsg untouched;
  const ExecReportMsg before = untouched;
  r.last_decision_point = {1000, 7};
  r.ok = true;  // ok with a failure reason is contradictory
  EXPECT_EQ(make_exec_report(99, r, {1003, 2}, untouched), ExecReportFit::Invalid);
  r.reason = route::FailReason::None;
  r.distance_since_dp_m = 65.536;
  EXPECT_EQ(make_exec_report(99, r, {1003, 2}, untouched), ExecReportFit::Invalid);
  r.distance_since_dp_m = -0.1;
  EXPECT_EQ(make_exec_report(99, r, {1003, 2}, untouched), ExecReportFit::Invalid);
  EXPECT_EQ(make_exec_report(2048, route::ExecReport{}, {0, 0}, untouched), ExecReportFit::Invalid);
  EXPECT_EQ(untouched, before);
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
  s.start = true;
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
  ASSERT_EQ(encode_app(ExecReportMsg{17, route::FailReason::LineEnded, 0, -1, route::Dir::N, 350},
                       Direction::Up, 3, {0, 3}, f),
            EncodeError::None);
  EXPECT_EQ(describe_frame(f),
            "153 up   n3 exec-report tag=0 seq=3 aid=17 fail line-ended dp=+0,-1 heading=N dist=350mm");
  SegmentMsg seg;
  seg.start = true;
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
