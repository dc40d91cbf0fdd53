// fuzz_session_auth: the authenticated session path (link/PROTOCOL.md §11, issue 26). Two
// LinkEndpoints with one key on SessionHarness's channel (every fault of fuzz_session),
// and an attacker on the bus who reads everything and knows the protocol but not the key:
// an op byte with bits 4-6 all set (0x70) is the attacker's, its low 4 bits pick what:
//   0-1 a forged Auth frame right after the next genuine one in flight (its id and byte 0,
//       another MAC): the attack that kept the link down before issue 26
//   2-3 a forged frame right after the next genuine one, before its Auth frame: the same
//       type and byte 0, another payload, a valid crc8 (displacement)
//   4   a forged Auth frame of any code and low bits, MAC from the input
//   5   a forged heartbeat with a made-up epoch (the peer "restarted"), with a forged Auth
//   6   a well-formed sequenced frame of the live session: ActionAssign or ExecReport with
//       any sequence number, followed by a made-up Auth frame
//   7   a replay of a frame seen on the bus earlier (kept in a ring of 64)
//   8-15 as 0-7, towards the other end
// Invariants: SessionHarness's (exactly once, in order, unchanged; no peer restart; a clean
// channel delivers everything after the input) — so no forgery is ever delivered, none
// makes either end restart, and none displaces a genuine frame for good; plus the waits
// stay bounded (kAuthWaitSlots each).
#include <sodium.h>

#include <array>

#include "fuzz/session_harness.hpp"
#include "link/auth.hpp"

using namespace rig::link;
using rig::fuzz::FuzzInput;

namespace {

AuthKey fixed_key() {
  AuthKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0xA5 ^ (i * 29));
  return k;
}

struct Seen {  // frames that were on the bus, for replays
  std::array<CanFrame, 64> ring{};
  std::size_t count = 0;
  void add(const CanFrame& f) { ring[count++ % ring.size()] = f; }
};

bool is_auth(const CanFrame& f) { return (f.id >> 5) == static_cast<std::uint32_t>(MsgType::Auth); }

// Puts `forged` on the channel right after its first frame that `which` picks (Auth frames
// or not), as a node that won arbitration there would.
template <class Pred>
void insert_after_first(std::deque<CanFrame>& ch, Pred which, CanFrame (*make)(const CanFrame&, FuzzInput&),
                        FuzzInput& in) {
  for (std::size_t i = 0; i < ch.size(); ++i)
    if (which(ch[i])) {
      const CanFrame f = make(ch[i], in);
      ch.insert(ch.begin() + static_cast<std::ptrdiff_t>(i + 1), f);
      return;
    }
}

CanFrame twin_auth(const CanFrame& genuine, FuzzInput& in) {
  CanFrame f = genuine;
  for (std::size_t i = 1; i <= kMacBytes; ++i) f.data[i] = in.u8();
  if (f.data == genuine.data) f.data[1] ^= 1;
  f.data[7] = frame_crc8(f);
  return f;
}

CanFrame twin_frame(const CanFrame& genuine, FuzzInput& in) {
  CanFrame f = genuine;
  const std::size_t covered = f.len > 1 ? f.len - 1u : 1u;
  f.data[1 + in.u8() % (covered > 1 ? covered - 1 : 1)] ^= static_cast<std::uint8_t>(1 + in.u8() % 255);
  if (f.len > 0 && f.len <= kClassicMaxLen && (f.id >> 5) != static_cast<std::uint32_t>(MsgType::SegmentData))
    f.data[f.len - 1] = frame_crc8(f);
  return f;
}

CanFrame made_up_auth(MsgType for_type, std::uint8_t low3, Direction d, FuzzInput& in) {
  AuthMsg a;
  a.for_code = static_cast<std::uint8_t>(for_type);
  a.for_low3 = static_cast<std::uint8_t>(low3 & 7);
  for (auto& b : a.mac) b = in.u8();
  CanFrame f;
  encode_auth(a, d, rig::fuzz::SessionHarness::kNode, f);
  return f;
}

void attack(rig::fuzz::SessionHarness& h, std::uint8_t what, FuzzInput& in, Seen& seen) {
  const bool to_planner = what & 8;
  const Direction d = to_planner ? Direction::Up : Direction::Down;
  std::deque<CanFrame>& ch = h.channel(to_planner);
  const std::uint8_t tag = session_tag(rig::fuzz::SessionHarness::kPlannerEpoch, rig::fuzz::SessionHarness::kHostEpoch);
  switch (what & 7) {
    case 0: case 1: insert_after_first(ch, is_auth, twin_auth, in); break;
    case 2: case 3: insert_after_first(ch, [](const CanFrame& f) { return !is_auth(f); }, twin_frame, in); break;
    case 4: {
      static constexpr MsgType kTypes[] = {MsgType::Heartbeat, MsgType::Ack, MsgType::ActionAssign,
                                           MsgType::ExecReport, MsgType::ActionRequest, MsgType::SegmentData};
      const std::uint8_t pick = in.u8();
      h.receive(to_planner, made_up_auth(kTypes[pick % std::size(kTypes)], pick >> 5, d, in));
      break;
    }
    case 5: {
      CanFrame hb;
      const std::uint16_t epoch = static_cast<std::uint16_t>(1 + in.u16() % 0xFFFE);
      const std::uint16_t known = to_planner ? rig::fuzz::SessionHarness::kPlannerEpoch : rig::fuzz::SessionHarness::kHostEpoch;
      if (encode_heartbeat({epoch, known, NodeStatus::Ready}, d, rig::fuzz::SessionHarness::kNode, hb) != EncodeError::None) break;
      h.receive(to_planner, hb);
      h.receive(to_planner, made_up_auth(MsgType::Heartbeat, in.u8(), d, in));
      break;
    }
    case 6: {
      CanFrame f;
      const SeqHeader sh{tag, static_cast<std::uint8_t>(in.u8() % kSeqModulus)};
      const EncodeError e = to_planner
          ? encode_app(ExecReportMsg{.action_id = static_cast<ActionId>(in.u16() % kActionIdModulus)}, d,
                       rig::fuzz::SessionHarness::kNode, sh, f)
          : encode_app(ActionAssignMsg{.action_id = static_cast<ActionId>(in.u16() % kActionIdModulus),
                                       .action = rig::route::Action::TurnAround, .state = {1, 2, rig::route::Dir::W}},
                       d, rig::fuzz::SessionHarness::kNode, sh, f);
      if (e != EncodeError::None) break;
      h.receive(to_planner, f);
      h.receive(to_planner, made_up_auth(to_planner ? MsgType::ExecReport : MsgType::ActionAssign, f.data[0], d, in));
      break;
    }
    case 7:
      if (seen.count > 0) {
        const CanFrame& f = seen.ring[in.u8() % std::min(seen.count, seen.ring.size())];
        DecodedFrame dec;
        if (decode_frame(f, dec) == FrameError::None) h.receive(dec.direction == Direction::Up, f);
      }
      break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (sodium_init() < 0) return 0;
  rig::fuzz::FuzzInput in(data, size);
  rig::fuzz::SessionHarness h(fixed_key());
  Seen seen;
  for (int op = 0; op < 4000 && !in.empty(); ++op) {
    for (bool up : {false, true})
      if (!h.channel(up).empty()) seen.add(h.channel(up).front());
    const std::uint8_t b = in.u8();
    if ((b & 0x70) == 0x70) attack(h, b & 0x0F, in, seen);
    else h.op(b, in);
  }
  h.heal_and_check();
  return 0;
}
