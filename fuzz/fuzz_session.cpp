// fuzz_session: the whole receive path of two LinkEndpoints (planner and control host),
// joined by a channel the input drives: deliver, drop, duplicate, reorder, flip 1..3 bits
// (what virtual CAN lets through), inject arbitrary frames, refuse sends (WouldBlock),
// advance time, send, and hold delivery back (LinkListener::ready_for_message).
// Invariants (abort on violation):
//   - each side receives exactly the other's accepted messages, in order, unchanged:
//     nothing twice, nothing corrupted, nothing while its listener said it was not ready;
//   - counters add up: frames_received = on_frame() calls, messages_delivered = the
//     listener's count <= the peer's messages_accepted, frame errors <= frames received;
//   - no peer restart (epochs are fixed; a forged heartbeat is not injected, see below);
//   - after the input, a clean channel delivers everything accepted (liveness).
// Injected frames are those the session must refuse: frames that fail decode_frame, or are
// for another node or the other direction. A well-formed frame of the session is a forgery
// the link does not claim to detect (its CRC guards against noise, not an adversary).
#include <deque>

#include "fuzz/fuzz_input.hpp"
#include "link/session.hpp"

using namespace rig::link;

namespace {

// Message i of a side: distinct, derived from i, in a type that travels that way.
AppMessage planner_message(std::uint32_t i) {
  return ActionAssignMsg{.action_id = static_cast<ActionId>(i % kActionIdModulus),
                         .action = static_cast<rig::route::Action>(i % 5),
                         .state = {static_cast<int>(i * 7 % 65536), static_cast<int>(i % 300),
                                   static_cast<rig::route::Dir>(i % 4)}};
}
AppMessage control_message(std::uint32_t i) {
  return ActionRequestMsg{.want = static_cast<std::uint8_t>(i), .free_slots = static_cast<std::uint8_t>(i >> 8)};
}

struct Channel final : FrameTransport {
  std::deque<CanFrame>* out = nullptr;  // frames this side sent, in flight
  bool would_block = false;
  SendResult send(const CanFrame& f) override {
    if (would_block) return SendResult::WouldBlock;
    if (out->size() >= 64) out->pop_front();  // a full bus queue loses the oldest
    out->push_back(f);
    return SendResult::Sent;
  }
  bool receive(CanFrame&) override { return false; }  // the harness delivers
};

struct Side final : LinkListener {
  AppMessage (*expected)(std::uint32_t) = nullptr;
  std::uint32_t delivered = 0;
  bool ready = true;
  void on_message(const AppMessage& m) override {
    RIG_FUZZ_CHECK(ready);
    RIG_FUZZ_CHECK(m == expected(delivered));
    ++delivered;
  }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {
    rig::fuzz::violated("large message delivered, none was sent");
  }
  void on_link_event(const LinkEvent& e) override {
    RIG_FUZZ_CHECK(e.kind != LinkEvent::Kind::PeerRestarted);
  }
  bool ready_for_message() const override { return ready; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  std::deque<CanFrame> down, up;  // planner -> control host, control host -> planner
  Channel plan_tx, ctrl_tx;
  plan_tx.out = &down;
  ctrl_tx.out = &up;
  Side plan_side, ctrl_side;
  plan_side.expected = control_message;
  ctrl_side.expected = planner_message;
  LinkConfig pc, cc;
  pc.role = Role::Planner;
  pc.local_epoch = 100;
  cc.role = Role::ControlHost;
  cc.local_epoch = 7;
  LinkEndpoint plan(plan_tx, plan_side, pc), ctrl(ctrl_tx, ctrl_side, cc);
  std::uint64_t now = 1000;
  std::uint32_t plan_sent = 0, ctrl_sent = 0;
  std::uint64_t plan_frames = 0, ctrl_frames = 0;

  auto to_ctrl = [&](const CanFrame& f) { ++ctrl_frames; ctrl.on_frame(f, now); };
  auto to_plan = [&](const CanFrame& f) { ++plan_frames; plan.on_frame(f, now); };

  for (int op = 0; op < 4000 && !in.empty(); ++op) {
    const std::uint8_t b = in.u8();
    const bool dir_up = b & 0x80;  // which channel
    std::deque<CanFrame>& ch = dir_up ? up : down;
    auto receive = [&](const CanFrame& f) { dir_up ? to_plan(f) : to_ctrl(f); };
    switch (b & 0x0F) {
      case 0: case 1:  // time passes
        now += (in.u8() + 1) * 250u;
        plan.poll(now);
        ctrl.poll(now);
        break;
      case 2: case 3: case 4:  // deliver
        if (!ch.empty()) { const CanFrame f = ch.front(); ch.pop_front(); receive(f); }
        break;
      case 5:  // lost
        if (!ch.empty()) ch.pop_front();
        break;
      case 6:  // duplicated
        if (!ch.empty()) receive(ch.front());
        break;
      case 7:  // overtaken: to the back
        if (!ch.empty()) { ch.push_back(ch.front()); ch.pop_front(); }
        break;
      case 8: {  // 1..3 distinct bits flipped among the id and data bits
        if (ch.empty()) break;
        CanFrame f = ch.front();
        ch.pop_front();
        const unsigned nbits = 11u + 8u * f.len;
        unsigned used[3] = {~0u, ~0u, ~0u};
        const unsigned flips = 1 + in.u8() % 3;
        for (unsigned k = 0; k < flips; ++k) {
          unsigned bit = in.u16() % nbits;
          while (bit == used[0] || bit == used[1] || bit == used[2]) bit = (bit + 1) % nbits;
          used[k] = bit;
          if (bit < 11) f.id ^= 1u << bit;
          else f.data[(bit - 11) / 8] ^= static_cast<std::uint8_t>(1u << ((bit - 11) % 8));
        }
        receive(f);
        break;
      }
      case 9: {  // an arbitrary frame the session must refuse
        CanFrame f;
        const std::uint8_t flags = in.u8();
        f.extended = flags & 1;
        f.remote = flags & 2;
        f.id = in.u16() & 0x7FF;
        f.len = static_cast<std::uint8_t>(in.u8() % 9);
        for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = in.u8();
        if ((flags & 4) && f.len > 0) f.data[f.len - 1] = frame_crc8(f);
        DecodedFrame d;
        const Direction rx = dir_up ? Direction::Up : Direction::Down;
        if (decode_frame(f, d) == FrameError::None && d.node == 1 && d.direction == rx) break;
        receive(f);
        break;
      }
      case 10: case 11:
        if (plan.send(planner_message(plan_sent), now) == SendStatus::Accepted) ++plan_sent;
        break;
      case 12: case 13:
        if (ctrl.send(control_message(ctrl_sent), now) == SendStatus::Accepted) ++ctrl_sent;
        break;
      case 14:  // a listener holds delivery back / takes again
        (dir_up ? plan_side : ctrl_side).ready = !(dir_up ? plan_side : ctrl_side).ready;
        break;
      case 15:  // a transport refuses sends / takes again
        (dir_up ? ctrl_tx : plan_tx).would_block = !(dir_up ? ctrl_tx : plan_tx).would_block;
        break;
    }
  }

  auto check_counters = [&] {
    RIG_FUZZ_CHECK(plan.counters().frames_received == plan_frames);
    RIG_FUZZ_CHECK(ctrl.counters().frames_received == ctrl_frames);
    RIG_FUZZ_CHECK(plan.counters().messages_accepted == plan_sent);
    RIG_FUZZ_CHECK(ctrl.counters().messages_accepted == ctrl_sent);
    RIG_FUZZ_CHECK(ctrl.counters().messages_delivered == ctrl_side.delivered);
    RIG_FUZZ_CHECK(plan.counters().messages_delivered == plan_side.delivered);
    RIG_FUZZ_CHECK(ctrl_side.delivered <= plan_sent && plan_side.delivered <= ctrl_sent);
    RIG_FUZZ_CHECK(plan.counters().frame_errors_total() <= plan_frames);
    RIG_FUZZ_CHECK(ctrl.counters().frame_errors_total() <= ctrl_frames);
  };
  check_counters();

  // Heal: a clean channel, both listeners ready, 10 ms rounds; everything must arrive.
  plan_side.ready = ctrl_side.ready = true;
  plan_tx.would_block = ctrl_tx.would_block = false;
  for (int round = 0; round < 3000; ++round) {
    if (ctrl_side.delivered == plan_sent && plan_side.delivered == ctrl_sent && down.empty() &&
        up.empty() && plan.is_up() && ctrl.is_up())
      break;
    now += 10'000;
    plan.poll(now);
    ctrl.poll(now);
    while (!down.empty()) { const CanFrame f = down.front(); down.pop_front(); to_ctrl(f); }
    while (!up.empty()) { const CanFrame f = up.front(); up.pop_front(); to_plan(f); }
  }
  check_counters();
  RIG_FUZZ_CHECK(ctrl_side.delivered == plan_sent);
  RIG_FUZZ_CHECK(plan_side.delivered == ctrl_sent);
  return 0;
}
