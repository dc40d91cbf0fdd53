// fuzz_reassembly: Reassembler::accept on arbitrary segment sequences, then a Segmenter
// round trip of a message taken from the input.
// Oracle: a Complete message has the announced length and CRC-16 (checked here with
// crc16()); the segments of any message reassemble to exactly that message.
#include <algorithm>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "link/crc.hpp"
#include "link/segment.hpp"

using namespace rig::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  static Reassembler r;  // 4 KiB each: static, as the session keeps them
  static Segmenter seg;
  r.reset();
  std::uint16_t announced_len = 0, announced_crc = 0;
  const unsigned n = in.u8() % 64;
  for (unsigned k = 0; k < n && !in.empty(); ++k) {
    SegmentMsg s;
    const std::uint8_t h = in.u8();
    s.start = h & 0x80;
    s.end = h & 0x40;
    s.transfer_id = (h >> 4) & 3;
    s.index = h & 0xF;
    if (s.start) {
      s.kind = static_cast<LargeKind>(1 + in.u8() % 3);
      s.total_len = in.u16() % (kMaxLargeMessage + 64);
      s.message_crc = in.u16();
      announced_len = s.total_len;
      announced_crc = s.message_crc;
    } else {
      s.payload_len = static_cast<std::uint8_t>(1 + in.u8() % kSegmentPayload);
      for (auto& b : s.payload) b = in.u8();
    }
    const ReassemblyResult res = r.accept(s);
    if (res == ReassemblyResult::Complete) {
      RIG_FUZZ_CHECK(r.message().size() == announced_len);
      RIG_FUZZ_CHECK(crc16(r.message()) == announced_crc);
    } else {
      RIG_FUZZ_CHECK(r.message().empty());
    }
  }
  // Round trip: the rest of the input is a message.
  const std::string_view text = in.rest();
  const std::span<const std::uint8_t> msg(reinterpret_cast<const std::uint8_t*>(text.data()),
                                          std::min(text.size(), kMaxLargeMessage));
  r.reset();
  RIG_FUZZ_CHECK(seg.start(LargeKind::OperatorText, msg, static_cast<std::uint8_t>(size & 3)));
  RIG_FUZZ_CHECK(seg.remaining() == segment_count(msg.size()));
  ReassemblyResult last = ReassemblyResult::Accepted;
  while (seg.active()) last = r.accept(seg.next());
  RIG_FUZZ_CHECK(last == ReassemblyResult::Complete);
  RIG_FUZZ_CHECK(r.kind() == LargeKind::OperatorText);
  RIG_FUZZ_CHECK(r.message().size() == msg.size() &&
                 std::equal(msg.begin(), msg.end(), r.message().begin()));
  return 0;
}
