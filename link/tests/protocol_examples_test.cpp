// PROTOCOL.md §3.5 is the oracle: every message type, encoded from the fields stated here,
// must give the document's bytes; the document's bytes must decode to those fields and
// describe as the document's line. A byte changed in the code or in the document fails.
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "link/describe.hpp"
#include "link/messages.hpp"
#include "link/tests/protocol_doc.hpp"

namespace rig::link {
namespace {

using route::Dir;

constexpr std::uint8_t kNode = 3;

struct Example {
  DecodedFrame message;  // type, direction, node, header, body
};

DecodedFrame app(MsgType t, Direction d, SeqHeader h, AppMessage m) {
  DecodedFrame f;
  f.type = t;
  f.direction = d;
  f.node = kNode;
  f.header = h;
  f.body = m;
  return f;
}

// The fields of each example, written down from the table in PROTOCOL.md §3.5.
std::map<std::string, DecodedFrame> expected_messages() {
  std::map<std::string, DecodedFrame> m;
  DecodedFrame ack;
  ack.type = MsgType::Ack;
  ack.direction = Direction::Down;
  ack.node = kNode;
  ack.header = {1, 9};
  ack.body = AckMsg{1, 9, 0x0005};
  m["ack"] = ack;
  DecodedFrame hb;
  hb.type = MsgType::Heartbeat;
  hb.direction = Direction::Up;
  hb.node = kNode;
  hb.body = HeartbeatMsg{7, 12, NodeStatus::Ready};
  m["heartbeat"] = hb;
  m["action-request"] = app(MsgType::ActionRequest, Direction::Up, {2, 5}, ActionRequestMsg{3, 7});
  m["action-assign"] = app(MsgType::ActionAssign, Direction::Down, {2, 41},
                           ActionAssignMsg{1234, route::Action::TurnRight, {65535, 1023, Dir::W}});
  m["exec-report"] = app(MsgType::ExecReport, Direction::Up, {0, 3},
                         ExecReportMsg{17, route::FailReason::LineEnded, 0, -1, Dir::N, 35, false});
  m["cancel"] = app(MsgType::Cancel, Direction::Down, {1, 8}, CancelMsg{40, 3});
  m["cancel-confirm"] = app(MsgType::CancelConfirm, Direction::Up, {1, 9}, CancelConfirmMsg{40, 3, 2});
  m["resync-state"] = app(MsgType::ResyncState, Direction::Up, {3, 12}, ResyncStateMsg{{300, 7}, Dir::E, -150, true});
  DecodedFrame start;
  start.type = MsgType::Segment;
  start.direction = Direction::Down;
  start.node = kNode;
  start.header = {1, 7};
  start.body = SegmentMsg{.end = false, .transfer_id = 2, .kind = LargeKind::MapUpdate,
                          .total_len = 4096, .message_crc = 0xBEEF};
  m["segment-start"] = start;
  auto data = [](std::uint8_t blk, bool req, std::uint8_t idx, std::string_view bytes) {
    DecodedFrame f;
    f.type = MsgType::SegmentData;
    f.direction = Direction::Down;
    f.node = kNode;
    SegmentDataMsg d{.block_mod4 = blk, .request_ack = req, .index = idx,
                     .len = static_cast<std::uint8_t>(bytes.size())};
    std::copy(bytes.begin(), bytes.end(), d.bytes.begin());
    f.body = d;
    return f;
  };
  m["segment-data"] = data(1, false, 5, "HELLO!\n");
  m["segment-data-req"] = data(1, true, 23, "AB");
  DecodedFrame ba;
  ba.type = MsgType::BlockAck;
  ba.direction = Direction::Up;
  ba.node = kNode;
  ba.header = {1, 0};
  ba.body = BlockAckMsg{.tag = 1, .transfer_id = 2, .restart = false, .block = 3, .have = 0xFFFFFF,
                        .block_crc = 0x1234};
  m["block-ack"] = ba;
  return m;
}

bool encode(const DecodedFrame& m, CanFrame& out) {
  if (const auto* a = std::get_if<AppMessage>(&m.body))
    return encode_app(*a, m.direction, m.node, m.header, out) == EncodeError::None;
  if (const auto* a = std::get_if<AckMsg>(&m.body)) return encode_ack(*a, m.direction, m.node, out) == EncodeError::None;
  if (const auto* h = std::get_if<HeartbeatMsg>(&m.body))
    return encode_heartbeat(*h, m.direction, m.node, out) == EncodeError::None;
  if (const auto* d = std::get_if<SegmentDataMsg>(&m.body))
    return encode_segment_data(*d, m.direction, m.node, out) == EncodeError::None;
  if (const auto* b = std::get_if<BlockAckMsg>(&m.body))
    return encode_block_ack(*b, m.direction, m.node, out) == EncodeError::None;
  const auto& s = std::get<SegmentMsg>(m.body);
  return encode_segment(s, m.direction, m.node, m.header, out) == EncodeError::None;
}

struct DocExample {
  std::string name, frame_text, described;
};

std::vector<DocExample> doc_examples() {
  std::vector<DocExample> out;
  for (const std::string& line : testdoc::fenced_block("```examples")) {
    std::istringstream s(line);
    DocExample e;
    s >> e.name >> e.frame_text;
    std::getline(s >> std::ws, e.described);
    if (!e.name.empty()) out.push_back(e);
  }
  return out;
}

TEST(ProtocolMd, HasOneExampleOfEveryFrameKind) {
  const auto examples = doc_examples();
  const auto expected = expected_messages();
  ASSERT_EQ(examples.size(), expected.size()) << "PROTOCOL.md §3.5 lists " << examples.size() << " examples";
  for (const auto& e : examples) EXPECT_TRUE(expected.count(e.name)) << "unknown example " << e.name;
  // Every message type of the id table appears.
  for (MsgType t : {MsgType::Ack, MsgType::Cancel, MsgType::CancelConfirm, MsgType::ActionAssign,
                    MsgType::ActionRequest, MsgType::ExecReport, MsgType::ResyncState,
                    MsgType::Heartbeat, MsgType::Segment, MsgType::SegmentData,
                    MsgType::BlockAck}) {
    bool found = false;
    for (const auto& [name, m] : expected) found = found || m.type == t;
    EXPECT_TRUE(found) << msg_type_name(t);
  }
}

TEST(ProtocolMd, EveryExampleEncodesDecodesAndDescribesAsDocumented) {
  const auto expected = expected_messages();
  for (const auto& e : doc_examples()) {
    SCOPED_TRACE(e.name);
    std::string error;
    const auto doc_frame = testdoc::frame_of(e.frame_text, &error);
    ASSERT_TRUE(doc_frame) << error;
    const auto it = expected.find(e.name);
    ASSERT_NE(it, expected.end());
    CanFrame encoded;
    ASSERT_TRUE(encode(it->second, encoded));
    EXPECT_EQ(encoded.id, doc_frame->id);
    ASSERT_EQ(encoded.len, doc_frame->len);
    for (int i = 0; i < encoded.len; ++i) EXPECT_EQ(encoded.data[i], doc_frame->data[i]) << "byte " << i;
    DecodedFrame decoded;
    ASSERT_EQ(decode_frame(*doc_frame, decoded), FrameError::None);
    EXPECT_EQ(decoded.type, it->second.type);
    EXPECT_EQ(decoded.direction, it->second.direction);
    EXPECT_EQ(decoded.node, it->second.node);
    if (decoded.type != MsgType::Heartbeat) {
      EXPECT_EQ(decoded.header, it->second.header);
    }
    EXPECT_TRUE(decoded.body == it->second.body);
    EXPECT_EQ(describe_frame(*doc_frame), e.described);
  }
}

}  // namespace
}  // namespace rig::link
