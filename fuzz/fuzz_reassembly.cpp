// fuzz_reassembly: BulkReceiver on arbitrary start and SegmentData frames, then a BulkSender ->
// BulkReceiver round trip of a message taken from the input (PROTOCOL.md §12).
// Oracle: a Complete message has the announced length and CRC-16 (checked here with
// crc16()), and nothing else is ever delivered; a message sent without faults arrives as it
// was sent, in data_frame_count() frames.
#include <algorithm>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "link/crc.hpp"
#include "link/segment.hpp"

using namespace rig::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  static BulkReceiver r;  // 4 KiB each: static, as the session keeps them
  static BulkSender tx;
  r.reset();
  std::uint16_t announced_len = 0, announced_crc = 0;
  const unsigned n = in.u16() % 1024;
  for (unsigned k = 0; k < n && !in.empty(); ++k) {
    const std::uint8_t h = in.u8();
    if (h == 0xFF) {  // a start frame
      SegmentMsg s;
      s.kind = static_cast<LargeKind>(1 + in.u8() % 3);
      // Any 16-bit length: the receiver bounds it itself, not only the codec (issue 32).
      s.total_len = in.u16();
      s.end = s.total_len == 0;
      s.message_crc = in.u16();
      const ReassemblyResult res = r.open(s);
      RIG_FUZZ_CHECK((res == ReassemblyResult::TooLong) == (s.total_len > kMaxLargeMessage));
      if (res == ReassemblyResult::TooLong) continue;  // the message open before stays open
      announced_len = s.total_len;
      announced_crc = s.message_crc;
      RIG_FUZZ_CHECK(res != ReassemblyResult::Complete || (announced_len == 0 && announced_crc == crc16({})));
      continue;
    }
    SegmentDataMsg m;
    m.block_mod4 = h >> 6;
    m.request_ack = h & 0x20;
    // The 5-bit field's whole range (24..31 are past a block), and now and then any byte:
    // the receiver must bound the index itself (issue 32).
    m.index = static_cast<std::uint8_t>((h & 0x1F) == 0x1F ? in.u8() : (h & 0x1F));
    m.len = static_cast<std::uint8_t>(1 + in.u8() % kDataPayload);
    for (auto& b : m.bytes) b = in.u8();
    bool reply = false;
    const ReassemblyResult res = r.accept(m, reply);
    if (res == ReassemblyResult::Complete) {
      RIG_FUZZ_CHECK(r.message().size() == announced_len);
      RIG_FUZZ_CHECK(crc16(r.message()) == announced_crc);
    }
    if (reply) {
      const BlockAckMsg a = r.block_ack(0);
      CanFrame f;
      RIG_FUZZ_CHECK(encode_block_ack(a, Direction::Up, 1, f) == EncodeError::None);
    }
  }
  // Round trip: the rest of the input is a message.
  const std::string_view text = in.rest();
  const std::span<const std::uint8_t> msg(reinterpret_cast<const std::uint8_t*>(text.data()),
                                          std::min(text.size(), kMaxLargeMessage));
  r.reset();
  RIG_FUZZ_CHECK(tx.start(LargeKind::OperatorText, msg, static_cast<std::uint8_t>(size & 3)));
  ReassemblyResult last = r.open(tx.start_frame());
  std::size_t frames = 0;
  while (tx.active()) {
    while (const auto m = tx.peek()) {
      tx.sent(0, 1000, 64000);
      ++frames;
      bool reply = false;
      last = r.accept(*m, reply);
      if (!reply) continue;
      std::optional<std::uint32_t> rtt;
      tx.on_block_ack(r.block_ack(0), 0, rtt);
    }
    RIG_FUZZ_CHECK(!tx.active() || tx.peek());  // no faults: never a timeout
  }
  RIG_FUZZ_CHECK(last == ReassemblyResult::Complete);
  RIG_FUZZ_CHECK(frames == data_frame_count(msg.size()));
  RIG_FUZZ_CHECK(r.kind() == LargeKind::OperatorText);
  RIG_FUZZ_CHECK(r.message().size() == msg.size() &&
                 std::equal(msg.begin(), msg.end(), r.message().begin()));
  return 0;
}
