// fuzz_decode_frame: decode_frame (every message type and app-message decoder of link/)
// on arbitrary classic frames, and describe_frame on the same frame.
// Oracle: a frame that decodes re-encodes to exactly the same id and bytes (the codec
// accepts one spelling per message), and fields are in their documented ranges.
#include "fuzz/fuzz_input.hpp"
#include "link/describe.hpp"
#include "link/messages.hpp"

using namespace rig::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  CanFrame f;
  const std::uint8_t flags = in.u8();
  f.extended = flags & 1;
  f.remote = flags & 2;
  f.error = flags & 4;
  f.id = f.extended ? in.u32() & 0x1FFFFFFFu : in.u16() & 0x7FFu;
  f.len = static_cast<std::uint8_t>(in.u8() % 9);
  for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = in.u8();
  // Optionally the right CRC, so the fuzzer gets past it to the field checks.
  if ((flags & 8) && f.len > 0) f.data[f.len - 1] = frame_crc8(f);

  (void)describe_frame(f);
  DecodedFrame d;
  if (decode_frame(f, d) != FrameError::None) return 0;
  RIG_FUZZ_CHECK(!f.extended && !f.remote && !f.error);
  RIG_FUZZ_CHECK(d.node >= 1 && d.node <= kMaxNodeId);
  RIG_FUZZ_CHECK(d.header.tag <= 3 && d.header.seq < kSeqModulus);
  CanFrame again;
  EncodeError e = EncodeError::None;
  if (const auto* m = std::get_if<AppMessage>(&d.body)) {
    RIG_FUZZ_CHECK(type_of(*m) == d.type && allowed_direction(d.type, d.direction));
    if (const auto* c = std::get_if<CancelConfirmMsg>(m)) RIG_FUZZ_CHECK(c->cancelled <= c->count);
    if (const auto* a = std::get_if<ActionAssignMsg>(m)) RIG_FUZZ_CHECK(a->action_id < kActionIdModulus);
    e = encode_app(*m, d.direction, d.node, d.header, again);
  } else if (const auto* a = std::get_if<AckMsg>(&d.body)) {
    e = encode_ack(*a, d.direction, d.node, again);
  } else if (const auto* h = std::get_if<HeartbeatMsg>(&d.body)) {
    RIG_FUZZ_CHECK(h->epoch != 0);
    e = encode_heartbeat(*h, d.direction, d.node, again);
  } else if (const auto* s = std::get_if<SegmentMsg>(&d.body)) {
    RIG_FUZZ_CHECK(s->total_len <= kMaxLargeMessage && s->end == (s->total_len == 0));
    e = encode_segment(*s, d.direction, d.node, d.header, again);
  } else if (const auto* sd = std::get_if<SegmentDataMsg>(&d.body)) {
    RIG_FUZZ_CHECK(sd->len >= 1 && sd->len <= kDataPayload && sd->index < kBlockFrames);
    e = encode_segment_data(*sd, d.direction, d.node, again);
  } else if (const auto* ba = std::get_if<BlockAckMsg>(&d.body)) {
    RIG_FUZZ_CHECK(ba->block < kMaxBlocks && ba->have <= kFullBlock);
    e = encode_block_ack(*ba, d.direction, d.node, again);
  } else if (const auto* au = std::get_if<AuthMsg>(&d.body)) {
    // The Auth frame (PROTOCOL.md §11) carries no session header of its own.
    RIG_FUZZ_CHECK(au->for_low3 <= 7 && au->for_code != static_cast<std::uint8_t>(MsgType::Auth));
    e = encode_auth(*au, d.direction, d.node, again);
  } else {
    rig::fuzz::violated("a decoded frame has a body the harness does not re-encode");
  }
  RIG_FUZZ_CHECK(e == EncodeError::None);
  RIG_FUZZ_CHECK(again.id == f.id && again.len == f.len);
  for (std::uint8_t i = 0; i < f.len; ++i) RIG_FUZZ_CHECK(again.data[i] == f.data[i]);
  return 0;
}
