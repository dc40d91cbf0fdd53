// SessionHarness: two LinkEndpoints (planner and control host) joined by a channel that the
// fuzzer's bytes drive, shared by fuzz_session (plain link) and fuzz_session_auth (a keyed
// link with an attacker on the bus). One op byte: bit 7 picks the channel (set: control
// host -> planner), the low 4 bits the op:
//   0-1 time passes (and both poll)   2-4 deliver   5 lose   6 duplicate   7 overtake
//   8 flip 1..3 bits among id and data   9 inject a frame the session must refuse
//   10-11 the planner sends   12-13 the control host sends
//   14 a listener holds delivery back / takes again   15 a transport refuses sends / takes
// Invariants (abort on violation): each side receives exactly the other's accepted
// messages, in order, unchanged, never while it said it was not ready; counters add up; no
// peer restart (epochs are fixed); after the input a clean channel delivers everything
// accepted (heal_and_check). Allocation is fine here: this is a test harness.
#pragma once

#include <deque>
#include <optional>

#include "fuzz/fuzz_input.hpp"
#include "link/session.hpp"

namespace rig::fuzz {

using namespace rig::link;

// Message i of a side: distinct, derived from i, in a type that travels that way.
inline AppMessage planner_message(std::uint32_t i) {
  return ActionAssignMsg{.action_id = static_cast<ActionId>(i % kActionIdModulus),
                         .action = static_cast<rig::route::Action>(i % 5),
                         .state = {static_cast<int>(i * 7 % 65536), static_cast<int>(i % 300),
                                   static_cast<rig::route::Dir>(i % 4)}};
}
inline AppMessage control_message(std::uint32_t i) {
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
    violated("large message delivered, none was sent");
  }
  void on_link_event(const LinkEvent& e) override { RIG_FUZZ_CHECK(e.kind != LinkEvent::Kind::PeerRestarted); }
  bool ready_for_message() const override { return ready; }
};

class SessionHarness {
 public:
  static constexpr std::uint8_t kNode = 1;
  static constexpr std::uint16_t kPlannerEpoch = 100, kHostEpoch = 7;

  explicit SessionHarness(std::optional<AuthKey> key = std::nullopt)
      : keyed_(key.has_value()),
        plan_(plan_tx_, plan_side_, config(Role::Planner, kPlannerEpoch, key)),
        ctrl_(ctrl_tx_, ctrl_side_, config(Role::ControlHost, kHostEpoch, key)) {
    plan_tx_.out = &down_;
    ctrl_tx_.out = &up_;
    plan_side_.expected = control_message;
    ctrl_side_.expected = planner_message;
  }

  std::uint64_t now_us() const { return now_; }
  // Frames in flight towards the planner (up) or the control host (down).
  std::deque<CanFrame>& channel(bool to_planner) { return to_planner ? up_ : down_; }
  // Hands a frame to the planner (to_planner) or the control host, counted.
  void receive(bool to_planner, const CanFrame& f) {
    if (to_planner) {
      ++plan_frames_;
      plan_.on_frame(f, now_);
    } else {
      ++ctrl_frames_;
      ctrl_.on_frame(f, now_);
    }
  }
  const LinkEndpoint& planner() const { return plan_; }
  const LinkEndpoint& control_host() const { return ctrl_; }

  void op(std::uint8_t b, FuzzInput& in);
  void check_counters() const;
  void heal_and_check();

 private:
  static LinkConfig config(Role role, std::uint16_t epoch, std::optional<AuthKey> key) {
    LinkConfig c;
    c.role = role;
    c.control_host_node = kNode;
    c.local_epoch = epoch;
    c.auth = key;
    return c;
  }
  void flip_bits(bool to_planner, FuzzInput& in);
  void inject_refused(bool to_planner, FuzzInput& in);

  bool keyed_;
  std::deque<CanFrame> down_, up_;  // planner -> control host, control host -> planner
  Channel plan_tx_, ctrl_tx_;
  Side plan_side_, ctrl_side_;
  LinkEndpoint plan_, ctrl_;
  std::uint64_t now_ = 1000;
  std::uint32_t plan_sent_ = 0, ctrl_sent_ = 0;
  std::uint64_t plan_frames_ = 0, ctrl_frames_ = 0;
};

inline void SessionHarness::op(std::uint8_t b, FuzzInput& in) {
  const bool to_planner = b & 0x80;
  std::deque<CanFrame>& ch = channel(to_planner);
  switch (b & 0x0F) {
    case 0: case 1:  // time passes
      now_ += (in.u8() + 1) * 250u;
      plan_.poll(now_);
      ctrl_.poll(now_);
      break;
    case 2: case 3: case 4:  // deliver
      if (!ch.empty()) { const CanFrame f = ch.front(); ch.pop_front(); receive(to_planner, f); }
      break;
    case 5:  // lost
      if (!ch.empty()) ch.pop_front();
      break;
    case 6:  // duplicated
      if (!ch.empty()) receive(to_planner, ch.front());
      break;
    case 7:  // overtaken: to the back
      if (!ch.empty()) { ch.push_back(ch.front()); ch.pop_front(); }
      break;
    case 8: flip_bits(to_planner, in); break;
    case 9: inject_refused(to_planner, in); break;
    case 10: case 11:
      if (plan_.send(planner_message(plan_sent_), now_) == SendStatus::Accepted) ++plan_sent_;
      break;
    case 12: case 13:
      if (ctrl_.send(control_message(ctrl_sent_), now_) == SendStatus::Accepted) ++ctrl_sent_;
      break;
    case 14: {  // a listener holds delivery back / takes again
      Side& s = to_planner ? plan_side_ : ctrl_side_;
      s.ready = !s.ready;
      break;
    }
    case 15: {  // a transport refuses sends / takes again
      Channel& c = to_planner ? ctrl_tx_ : plan_tx_;
      c.would_block = !c.would_block;
      break;
    }
  }
}

// 1..3 distinct bits flipped among the id and data bits (what virtual CAN lets through).
inline void SessionHarness::flip_bits(bool to_planner, FuzzInput& in) {
  std::deque<CanFrame>& ch = channel(to_planner);
  if (ch.empty()) return;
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
  receive(to_planner, f);
}

// An arbitrary frame that fails decode_frame or is for another node or direction. (A
// well-formed frame of the session is a forgery: only an authenticated link claims to
// refuse those, fuzz_session_auth.)
inline void SessionHarness::inject_refused(bool to_planner, FuzzInput& in) {
  CanFrame f;
  const std::uint8_t flags = in.u8();
  f.extended = flags & 1;
  f.remote = flags & 2;
  f.id = in.u16() & 0x7FF;
  f.len = static_cast<std::uint8_t>(in.u8() % 9);
  for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = in.u8();
  if ((flags & 4) && f.len > 0) f.data[f.len - 1] = frame_crc8(f);
  DecodedFrame d;
  const Direction rx = to_planner ? Direction::Up : Direction::Down;
  if (decode_frame(f, d) == FrameError::None && d.node == kNode && d.direction == rx) return;
  receive(to_planner, f);
}

inline void SessionHarness::check_counters() const {
  RIG_FUZZ_CHECK(plan_.counters().frames_received == plan_frames_);
  RIG_FUZZ_CHECK(ctrl_.counters().frames_received == ctrl_frames_);
  RIG_FUZZ_CHECK(plan_.counters().messages_accepted == plan_sent_);
  RIG_FUZZ_CHECK(ctrl_.counters().messages_accepted == ctrl_sent_);
  RIG_FUZZ_CHECK(ctrl_.counters().messages_delivered == ctrl_side_.delivered);
  RIG_FUZZ_CHECK(plan_.counters().messages_delivered == plan_side_.delivered);
  RIG_FUZZ_CHECK(ctrl_side_.delivered <= plan_sent_ && plan_side_.delivered <= ctrl_sent_);
  // At most one error a frame; on a keyed link a frame may fail a MAC check against each
  // waiting partner (and leave one more count when what it pushed out goes): bounded by
  // kAuthWaitSlots + 1 a frame.
  const std::uint64_t per_frame = keyed_ ? kAuthWaitSlots + 1 : 1;
  RIG_FUZZ_CHECK(plan_.counters().frame_errors_total() <= plan_frames_ * per_frame);
  RIG_FUZZ_CHECK(ctrl_.counters().frame_errors_total() <= ctrl_frames_ * per_frame);
  RIG_FUZZ_CHECK(plan_.counters().auth_verified <= plan_frames_ && ctrl_.counters().auth_verified <= ctrl_frames_);
  RIG_FUZZ_CHECK(plan_.auth_waiting() <= 2 * kAuthWaitSlots && ctrl_.auth_waiting() <= 2 * kAuthWaitSlots);
}

// A clean channel, both listeners ready, 10 ms rounds: everything accepted must arrive.
inline void SessionHarness::heal_and_check() {
  check_counters();
  plan_side_.ready = ctrl_side_.ready = true;
  plan_tx_.would_block = ctrl_tx_.would_block = false;
  for (int round = 0; round < 3000; ++round) {
    if (ctrl_side_.delivered == plan_sent_ && plan_side_.delivered == ctrl_sent_ && down_.empty() &&
        up_.empty() && plan_.is_up() && ctrl_.is_up())
      break;
    now_ += 10'000;
    plan_.poll(now_);
    ctrl_.poll(now_);
    while (!down_.empty()) { const CanFrame f = down_.front(); down_.pop_front(); receive(false, f); }
    while (!up_.empty()) { const CanFrame f = up_.front(); up_.pop_front(); receive(true, f); }
  }
  check_counters();
  RIG_FUZZ_CHECK(ctrl_side_.delivered == plan_sent_);
  RIG_FUZZ_CHECK(plan_side_.delivered == ctrl_sent_);
}

}  // namespace rig::fuzz
