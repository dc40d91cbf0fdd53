// The authenticated link (PROTOCOL.md §11). The oracle for every MAC is libsodium's
// crypto_shorthash called here on the byte string written out from §11.2 by hand, never
// mac_input()/frame_mac(). Then sessions with keys over the in-process bus (fake clock):
// every frame followed by its Auth frame; forged, MAC-less, replayed and wrapped-around
// frames rejected, counted by kind and not delivered; a whole captured run replayed into a
// new one delivers nothing; different keys never come up; exactly-once under faults. And
// the key file and epoch counter: bad ones refused with the file's name.
#include <gtest/gtest.h>
#include <sodium.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "link/auth.hpp"
#include "link/describe.hpp"
#include "link/host_link.hpp"
#include "link/inproc_bus.hpp"
#include "link/session.hpp"
#include "link/tests/protocol_doc.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 3;

AuthKey key_from(std::uint8_t first) {
  AuthKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(first + i);
  return k;
}

// §11.2 by hand: id (2, LE), len, data without the crc8 (SegmentData, id code 0x1F, has
// none: all of it), planner epoch (2), host epoch (2), counter (8), SipHash-2-4, first 6 bytes.
Mac oracle_mac(const AuthKey& key, const CanFrame& f, std::uint16_t pe, std::uint16_t he,
               std::uint64_t counter) {
  std::vector<std::uint8_t> m{static_cast<std::uint8_t>(f.id & 0xFF),
                              static_cast<std::uint8_t>(f.id >> 8), f.len};
  const bool segment_data = ((f.id >> 5) & 0x1F) == 0x1F;
  for (int i = 0; i + (segment_data ? 0 : 1) < f.len; ++i) m.push_back(f.data[i]);
  for (std::uint16_t e : {pe, he}) {
    m.push_back(static_cast<std::uint8_t>(e & 0xFF));
    m.push_back(static_cast<std::uint8_t>(e >> 8));
  }
  for (int i = 0; i < 8; ++i) m.push_back(static_cast<std::uint8_t>(counter >> (8 * i)));
  unsigned char out[crypto_shorthash_BYTES];
  crypto_shorthash(out, m.data(), m.size(), key.bytes.data());
  Mac mac;
  std::copy_n(out, kMacBytes, mac.begin());
  return mac;
}

CanFrame frame(const std::string& candump) {
  std::string err;
  const auto f = testdoc::frame_of(candump, &err);
  EXPECT_TRUE(f) << err;
  return f.value_or(CanFrame{});
}

TEST(LinkAuth, MacIsTruncatedSipHashOfTheDocumentedBytes) {
  ASSERT_GE(sodium_init(), 0);
  const AuthKey key = key_from(0);
  const CanFrame f = frame("103#A9D2D4FFFFFF0329");
  EXPECT_EQ(frame_mac(key, f, 101, 202, 169), oracle_mac(key, f, 101, 202, 169));
  // Every covered input changes it: id, a data byte, either epoch, the counter's high bits.
  const Mac base = frame_mac(key, f, 101, 202, 169);
  CanFrame other = f;
  other.id = 0x104;
  EXPECT_NE(frame_mac(key, other, 101, 202, 169), base);
  other = f;
  other.data[4] ^= 1;
  EXPECT_NE(frame_mac(key, other, 101, 202, 169), base);
  EXPECT_NE(frame_mac(key, f, 102, 202, 169), base);
  EXPECT_NE(frame_mac(key, f, 101, 203, 169), base);
  EXPECT_NE(frame_mac(key, f, 101, 202, 169 + 64), base);
  EXPECT_NE(frame_mac(key_from(1), f, 101, 202, 169), base);
  // The crc8 byte is not covered (it is a function of the rest).
  other = f;
  other.data[7] ^= 0xFF;
  EXPECT_EQ(frame_mac(key, other, 101, 202, 169), base);
}

// SegmentData has no crc8 (§12.1): its last payload byte is covered like the rest, else a
// forger could change the last byte of frames and fix the block and message CRC-16s up.
TEST(LinkAuth, SegmentDataIsCoveredWholeItHasNoCrc8) {
  ASSERT_GE(sodium_init(), 0);
  const AuthKey key = key_from(0);
  for (const char* text : {"3E1#0011223344556677", "3F2#4142", "3E1#80"}) {
    const CanFrame f = frame(text);
    const Mac base = frame_mac(key, f, 101, 202, 7);
    EXPECT_EQ(base, oracle_mac(key, f, 101, 202, 7)) << text;
    CanFrame other = f;
    other.data[f.len - 1] ^= 0x01;
    EXPECT_NE(frame_mac(key, other, 101, 202, 7), base) << text << ": the last byte is not covered";
  }
}

// PROTOCOL.md §11.4's example, byte for byte: the key, the frame, its freshness, and the
// Auth frame that must follow it.
TEST(LinkAuth, ProtocolMdExampleIsByteExact) {
  const auto lines = testdoc::fenced_block("```auth-example");
  ASSERT_EQ(lines.size(), 5u) << "PROTOCOL.md: no ```auth-example block of 5 lines";
  auto value = [&](std::size_t i, const std::string& name) {
    EXPECT_EQ(lines[i].rfind(name, 0), 0u) << lines[i];
    const auto at = lines[i].find_first_not_of(' ', name.size());
    return lines[i].substr(at, lines[i].find("  ", at) - at);
  };
  const std::string hex = value(0, "key");
  ASSERT_EQ(hex.size(), 32u);
  AuthKey key;
  for (std::size_t i = 0; i < 16; ++i) key.bytes[i] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
  const CanFrame f = frame(value(1, "frame"));
  unsigned pe = 0, he = 0;
  ASSERT_EQ(std::sscanf(value(2, "epochs").c_str(), "planner=%u host=%u", &pe, &he), 2);
  const std::uint64_t counter = std::stoull(value(3, "counter"));
  const CanFrame want = frame(value(4, "auth"));

  AuthMsg a;
  a.for_code = static_cast<std::uint8_t>(f.id >> 5);
  a.for_low3 = f.data[0] & 7;
  a.mac = oracle_mac(key, f, static_cast<std::uint16_t>(pe), static_cast<std::uint16_t>(he), counter);
  EXPECT_EQ(frame_mac(key, f, static_cast<std::uint16_t>(pe), static_cast<std::uint16_t>(he), counter), a.mac);
  CanFrame got;
  ASSERT_EQ(encode_auth(a, Direction::Down, kNode, got), EncodeError::None);
  EXPECT_EQ(got.id, want.id);
  ASSERT_EQ(got.len, want.len);
  EXPECT_TRUE(std::equal(got.data.begin(), got.data.begin() + got.len, want.data.begin()))
      << "encoded " << describe_frame(got) << "\nPROTOCOL.md " << describe_frame(want);
  DecodedFrame d;
  ASSERT_EQ(decode_frame(want, d), FrameError::None);
  EXPECT_EQ(std::get<AuthMsg>(d.body), a);
}

TEST(LinkAuth, AuthFrameCodecRefusesWhatIsNotAnAuthFrame) {
  AuthMsg a;
  a.for_code = 0x04;  // an Auth frame cannot authenticate an Auth frame
  CanFrame f;
  EXPECT_EQ(encode_auth(a, Direction::Up, kNode, f), EncodeError::OutOfRange);
  a.for_code = 0x08;
  ASSERT_EQ(encode_auth(a, Direction::Up, kNode, f), EncodeError::None);
  EXPECT_EQ(f.id, 0x093u);
  EXPECT_EQ(f.data[0], 0x08);
  f.data[0] = 0x1E;  // a free code
  f.data[7] = frame_crc8(f);
  DecodedFrame d;
  EXPECT_EQ(decode_frame(f, d), FrameError::BadField);
}

// ---- sessions -----------------------------------------------------------------------------

struct Log final : LinkListener {
  std::vector<AppMessage> got;
  std::vector<LinkEvent> events;
  void on_message(const AppMessage& m) override { got.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent& e) override { events.push_back(e); }
};

struct End {
  FrameTransport* port = nullptr;
  Log log;
  std::unique_ptr<LinkEndpoint> ep;
  std::size_t errors(FrameError e) const { return ep->counters().frame_errors[static_cast<std::size_t>(e)]; }
};

LinkConfig config(Role role, std::uint16_t epoch, std::optional<AuthKey> key) {
  LinkConfig c;
  c.role = role;
  c.control_host_node = kNode;
  c.local_epoch = epoch;
  c.auth = key;
  return c;
}

struct Rig {
  InprocBus bus;
  End planner, host;
  FrameTransport* observer;
  std::vector<CanFrame> seen;  // every frame on the bus, like candump
  std::uint64_t now_us = 0;

  Rig(std::uint16_t pe, std::uint16_t he, std::optional<AuthKey> pkey, std::optional<AuthKey> hkey,
      std::uint64_t seed = 1, const BusFaults& faults = {})
      : bus(seed, faults) {
    planner.port = &bus.add_port();
    host.port = &bus.add_port();
    observer = &bus.add_port();
    planner.ep = std::make_unique<LinkEndpoint>(*planner.port, planner.log, config(Role::Planner, pe, pkey));
    host.ep = std::make_unique<LinkEndpoint>(*host.port, host.log, config(Role::ControlHost, he, hkey));
  }
  void step(std::uint64_t dt_us = 1000) {
    now_us += dt_us;
    bus.advance_to(now_us);
    for (End* e : {&planner, &host}) {
      CanFrame f;
      while (e->port->receive(f)) e->ep->on_frame(f, now_us);
      e->ep->poll(now_us);
    }
    CanFrame f;
    while (observer->receive(f)) seen.push_back(f);
  }
  void run(std::uint64_t us) {
    for (std::uint64_t t = 0; t < us; t += 1000) step();
  }
  bool up() const { return planner.ep->is_up() && host.ep->is_up(); }
  bool run_until_up() {
    for (int i = 0; i < 5000 && !up(); ++i) step();
    return up();
  }
};

AppMessage assign(int i) {
  return ActionAssignMsg{static_cast<ActionId>(i), route::Action::GoAhead, {i, 2 * i, route::Dir::E}};
}
AppMessage report(int i) {
  ExecReportMsg r;
  r.action_id = static_cast<ActionId>(i);
  r.dp_dx = static_cast<std::int8_t>(i % 100);
  return r;
}

// Sends n messages each way (one per step while the window has room) and waits for them.
void exchange(Rig& rig, int n, int first = 0) {
  int down = 0, up = 0;
  const std::size_t want_host = rig.host.log.got.size() + static_cast<std::size_t>(n);
  const std::size_t want_planner = rig.planner.log.got.size() + static_cast<std::size_t>(n);
  for (int i = 0; i < 200'000 && (rig.host.log.got.size() < want_host ||
                                  rig.planner.log.got.size() < want_planner); ++i) {
    if (down < n && rig.planner.ep->send(assign(first + down), rig.now_us) == SendStatus::Accepted) ++down;
    if (up < n && rig.host.ep->send(report(first + up), rig.now_us) == SendStatus::Accepted) ++up;
    rig.step();
  }
}

TEST(LinkAuth, EveryFrameIsFollowedByItsAuthFrameWithTheOracleMac) {
  const AuthKey key = key_from(7);
  Rig rig(101, 202, key, key);
  ASSERT_TRUE(rig.run_until_up());
  exchange(rig, 20);
  ASSERT_EQ(rig.host.log.got.size(), 20u);
  ASSERT_EQ(rig.planner.log.got.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(rig.host.log.got[static_cast<std::size_t>(i)], assign(i));
    EXPECT_EQ(rig.planner.log.got[static_cast<std::size_t>(i)], report(i));
  }
  // The wire: data frame, then its Auth frame, with the MAC the oracle computes from the
  // documented freshness (fewer than 64 frames: the counter is the 6-bit field itself).
  std::size_t checked = 0;
  std::uint64_t heartbeats[2] = {0, 0};  // sent down, up
  ASSERT_FALSE(rig.seen.empty());
  for (std::size_t i = 0; i + 1 < rig.seen.size(); i += 2) {
    DecodedFrame d, a;
    ASSERT_EQ(decode_frame(rig.seen[i], d), FrameError::None) << describe_frame(rig.seen[i]);
    ASSERT_EQ(decode_frame(rig.seen[i + 1], a), FrameError::None);
    ASSERT_EQ(a.type, MsgType::Auth) << "frame " << i + 1 << ": " << describe_frame(rig.seen[i + 1]);
    ASSERT_EQ(a.direction, d.direction);
    const auto& auth = std::get<AuthMsg>(a.body);
    EXPECT_EQ(auth.for_code, static_cast<std::uint8_t>(d.type));
    std::uint16_t pe = 101, he = 202;
    std::uint64_t counter = d.header.seq;
    if (const auto* hb = std::get_if<HeartbeatMsg>(&d.body)) {
      pe = d.direction == Direction::Down ? hb->epoch : hb->peer_epoch;
      he = d.direction == Direction::Down ? hb->peer_epoch : hb->epoch;
      counter = 0;
      // §11.3: a heartbeat's pairing bits are keyed over the sender's heartbeat count.
      const std::uint64_t n = ++heartbeats[d.direction == Direction::Down ? 0 : 1];
      EXPECT_EQ(auth.for_low3, oracle_mac(key, rig.seen[i], pe, he, (1ull << 61) | n)[0] & 7)
          << "heartbeat " << n << ": " << describe_frame(rig.seen[i]);
    } else {
      EXPECT_EQ(auth.for_low3, rig.seen[i].data[0] & 7);
    }
    EXPECT_EQ(auth.mac, oracle_mac(key, rig.seen[i], pe, he, counter)) << describe_frame(rig.seen[i]);
    ++checked;
  }
  // 40 messages, and at least two heartbeats and one (delayed, coalesced) Ack each way.
  EXPECT_GE(checked, 46u);
  EXPECT_EQ(rig.planner.ep->counters().frame_errors_total(), 0u);
  EXPECT_EQ(rig.host.ep->counters().frame_errors_total(), 0u);
  EXPECT_EQ(rig.host.ep->counters().auth_verified, rig.planner.ep->counters().auth_sent);
}

// The attacker knows the protocol and reads the bus: its frame has a valid CRC, the live
// tag and the next sequence number; only the MAC is wrong, or missing.
TEST(LinkAuth, ForgedFramesAreRejectedCountedByKindAndNotDelivered) {
  const AuthKey key = key_from(9);
  Rig rig(101, 202, key, key);
  ASSERT_TRUE(rig.run_until_up());
  exchange(rig, 3);
  ASSERT_EQ(rig.host.log.got.size(), 3u);
  const std::uint8_t tag = session_tag(101, 202);
  CanFrame forged;
  ASSERT_EQ(encode_app(ActionAssignMsg{500, route::Action::TurnAround, {9, 9, route::Dir::N}},
                       Direction::Down, kNode, {tag, 3}, forged), EncodeError::None);
  AuthMsg wrong;
  wrong.for_code = static_cast<std::uint8_t>(MsgType::ActionAssign);
  wrong.for_low3 = forged.data[0] & 7;
  wrong.mac = oracle_mac(key_from(10), forged, 101, 202, 3);  // a MAC under another key
  CanFrame wrong_auth;
  ASSERT_EQ(encode_auth(wrong, Direction::Down, kNode, wrong_auth), EncodeError::None);
  rig.bus.inject(forged);
  rig.bus.inject(wrong_auth);
  rig.step();
  EXPECT_EQ(rig.host.errors(FrameError::BadMac), 1u);
  // Both wait on (either may still meet its own partner, §11.3) until kAuthWait_us, then
  // leave without another count: the failed check counted them.
  EXPECT_EQ(rig.host.ep->auth_waiting(), 2u);
  rig.run(kAuthWait_us + 10'000);
  EXPECT_EQ(rig.host.ep->auth_waiting(), 0u);
  EXPECT_EQ(rig.host.errors(FrameError::BadMac), 1u);
  EXPECT_EQ(rig.host.errors(FrameError::MissingMac), 0u);
  EXPECT_EQ(rig.host.errors(FrameError::UnexpectedMac), 0u);
  rig.bus.inject(forged);  // no MAC at all: dropped when its wait ends
  rig.run(kAuthWait_us - 10'000);
  EXPECT_EQ(rig.host.errors(FrameError::MissingMac), 0u);
  rig.run(20'000);
  EXPECT_EQ(rig.host.errors(FrameError::MissingMac), 1u);
  // An Auth frame alone: it waits for a frame it belongs to, and expires as well.
  rig.bus.inject(wrong_auth);
  rig.run(kAuthWait_us - 10'000);
  EXPECT_EQ(rig.host.errors(FrameError::UnexpectedMac), 0u);
  rig.run(20'000);
  EXPECT_EQ(rig.host.errors(FrameError::UnexpectedMac), 1u);
  EXPECT_EQ(rig.host.log.got.size(), 3u);
  // The genuine seq 3 still gets through: the forgeries took nothing from the stream.
  exchange(rig, 1, 3);
  ASSERT_EQ(rig.host.log.got.size(), 4u);
  EXPECT_EQ(rig.host.log.got[3], assign(3));
  EXPECT_TRUE(rig.up());
}

// A frame captured early in a session and replayed after the 6-bit sequence number has come
// round again (the unauthenticated protocol's stated limit, §10) aliases into the window;
// its MAC was made over the old 64-bit counter, so it fails.
TEST(LinkAuth, ReplayAfterTheSequenceNumberWrapsFailsTheMac) {
  const AuthKey key = key_from(11);
  Rig rig(101, 202, key, key);
  ASSERT_TRUE(rig.run_until_up());
  const std::size_t mark = rig.seen.size();
  exchange(rig, 1);
  std::vector<CanFrame> pair;  // the ActionAssign seq 0 and its Auth frame
  for (std::size_t i = mark; i + 1 < rig.seen.size() && pair.empty(); ++i)
    if ((rig.seen[i].id >> 5) == static_cast<std::uint32_t>(MsgType::ActionAssign))
      pair = {rig.seen[i], rig.seen[i + 1]};
  ASSERT_EQ(pair.size(), 2u);
  exchange(rig, 63, 1);  // the host's next expected is 64: seq 0 is new again in 6 bits
  ASSERT_EQ(rig.host.log.got.size(), 64u);
  rig.bus.inject(pair[0]);
  rig.bus.inject(pair[1]);
  rig.step();
  EXPECT_EQ(rig.host.errors(FrameError::BadMac), 1u);
  EXPECT_EQ(rig.host.log.got.size(), 64u);
}

// The whole bus traffic of one authenticated run, replayed in order into a new run (both
// ends restarted with new epochs from their counters), delivers none of its messages —
// before the new session is up, and again once it is.
TEST(LinkAuth, ReplayOfAWholeRunIntoANewRunDeliversNothing) {
  const AuthKey key = key_from(13);
  std::vector<CanFrame> capture;
  {
    Rig first(5, 7, key, key);
    ASSERT_TRUE(first.run_until_up());
    exchange(first, 30);
    ASSERT_EQ(first.host.log.got.size(), 30u);
    capture = first.seen;
  }
  // Both ends restarted twice: epochs 7 and 9 give the same session tag as 5 and 7 (0),
  // so only the MAC can tell the old frames from new ones.
  Rig second(7, 9, key, key);
  ASSERT_EQ(session_tag(7, 9), session_tag(5, 7));
  for (const CanFrame& f : capture) {  // the new ends have not heard each other yet
    second.bus.inject(f);
    second.step(100);
  }
  EXPECT_TRUE(second.run_until_up());
  for (const CanFrame& f : capture) {
    second.bus.inject(f);
    second.step(100);
  }
  second.run(100'000);
  EXPECT_TRUE(second.up());
  EXPECT_TRUE(second.host.log.got.empty());
  EXPECT_TRUE(second.planner.log.got.empty());
  for (const End* e : {&second.planner, &second.host}) {
    EXPECT_GT(e->errors(FrameError::StaleSession) + e->errors(FrameError::NotUp) + e->errors(FrameError::BadMac), 0u);
    // The replayed heartbeats of the old epochs (5, 7) never counted as a restart after
    // the new peer was known (at most one at the very start, before the real peer spoke).
    EXPECT_LE(e->ep->counters().peer_restarts, 1u);
  }
  EXPECT_EQ(second.planner.ep->peer_epoch(), 9);
  EXPECT_EQ(second.host.ep->peer_epoch(), 7);
  EXPECT_GT(second.host.errors(FrameError::BadMac), 10u);  // the old ActionAssigns
}

TEST(LinkAuth, DifferentKeysNeverComeUp) {
  Rig rig(101, 202, key_from(1), key_from(2));
  rig.planner.ep->send(assign(1), 0);
  rig.run(2'000'000);
  EXPECT_FALSE(rig.planner.ep->is_up());
  EXPECT_FALSE(rig.host.ep->is_up());
  EXPECT_GT(rig.planner.errors(FrameError::BadMac), 10u);
  EXPECT_GT(rig.host.errors(FrameError::BadMac), 10u);
  EXPECT_TRUE(rig.host.log.got.empty());
}

TEST(LinkAuth, AKeylessPeerNeverComesUp) {
  Rig rig(101, 202, key_from(1), std::nullopt);
  rig.run(1'000'000);
  EXPECT_FALSE(rig.up());
  EXPECT_GT(rig.planner.errors(FrameError::MissingMac), 5u);  // its frames carry no MAC
  EXPECT_GT(rig.host.errors(FrameError::UnexpectedMac), 5u);  // our Auth frames mean nothing to it
}

// Loss, duplication, reordering (which separates frames from their Auth frames) and
// corruption: still exactly once, in order, and the session never reset.
TEST(LinkAuth, ExactlyOnceUnderSeededFaults_200Seeds) {
  BusFaults f;
  f.drop = 0.2;
  f.duplicate = 0.1;
  f.reorder = 0.1;
  f.corrupt = 0.01;
  f.would_block = 0.02;
  std::uint64_t missing = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    Rig rig(101, 202, key_from(3), key_from(3), seed, f);
    exchange(rig, 40);
    ASSERT_EQ(rig.host.log.got.size(), 40u) << "seed " << seed;
    ASSERT_EQ(rig.planner.log.got.size(), 40u) << "seed " << seed;
    for (int i = 0; i < 40; ++i) {
      EXPECT_EQ(rig.host.log.got[static_cast<std::size_t>(i)], assign(i)) << "seed " << seed;
      EXPECT_EQ(rig.planner.log.got[static_cast<std::size_t>(i)], report(i)) << "seed " << seed;
    }
    EXPECT_EQ(rig.host.ep->counters().peer_restarts + rig.planner.ep->counters().peer_restarts, 0u);
    missing += rig.host.errors(FrameError::MissingMac) + rig.planner.errors(FrameError::MissingMac);
  }
  EXPECT_GT(missing, 100u);  // the reordering really separated pairs
}

// A transport that puts the attacker's frame on the bus right after each genuine frame
// of one type its owner sends, before that frame's Auth frame (displacement, §11.7).
struct Interposer final : FrameTransport {
  FrameTransport& inner;
  InprocBus& bus;
  MsgType type;
  std::function<CanFrame(const CanFrame&)> forge;
  std::size_t forged = 0;
  Interposer(FrameTransport& i, InprocBus& b, MsgType t, std::function<CanFrame(const CanFrame&)> f)
      : inner(i), bus(b), type(t), forge(std::move(f)) {}
  SendResult send(const CanFrame& f) override {
    const SendResult r = inner.send(f);
    if (r == SendResult::Sent && (f.id >> 5) == static_cast<std::uint32_t>(type)) {
      bus.inject(forge(f), &inner);
      ++forged;
    }
    return r;
  }
  bool receive(CanFrame& out) override { return inner.receive(out); }
};

// Issue 26: one forged Auth frame right after each genuine one, aimed at the next frame of
// the same type and low bits (for a heartbeat: the epoch, constant for the session). It
// used to be checked against that next genuine frame first, fail, and take the frame with
// it: every heartbeat was lost and the link never came up. Now a failed check takes
// nothing: the link comes up, every message arrives once, and each forgery is counted.
TEST(LinkAuth, AForgedAuthAfterEachGenuineOneDisplacesNothing) {
  const AuthKey key = key_from(21);
  Rig rig(101, 202, key, key);
  std::size_t forged = 0, done = 0;
  std::uint64_t x = 0x9E3779B97F4A7C15ull;
  auto forge_after_auths = [&] {
    // Every Auth frame the observer saw since the last call gets its forged twin, delivered
    // to both ends: same id, same byte 0, a made-up MAC, a valid crc8.
    for (; done < rig.seen.size(); ++done) {
      const CanFrame& g = rig.seen[done];
      if ((g.id >> 5) != static_cast<std::uint32_t>(MsgType::Auth)) continue;
      CanFrame f = g;
      for (int i = 1; i <= 6; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>((x = x * 6364136223846793005ull + 1) >> 56);
      f.data[7] = frame_crc8(f);
      if (f.data == g.data) continue;
      rig.bus.inject(f, rig.observer);
      ++forged;
    }
  };
  for (int i = 0; i < 3000 && !rig.up(); ++i) {
    rig.step();
    forge_after_auths();
  }
  ASSERT_TRUE(rig.up()) << "the link did not come up under " << forged << " forged Auth frames";
  int down = 0, up = 0;
  for (int i = 0; i < 20'000 && (rig.host.log.got.size() < 30 || rig.planner.log.got.size() < 30); ++i) {
    if (down < 30 && rig.planner.ep->send(assign(down), rig.now_us) == SendStatus::Accepted) ++down;
    if (up < 30 && rig.host.ep->send(report(up), rig.now_us) == SendStatus::Accepted) ++up;
    rig.step();
    forge_after_auths();
  }
  ASSERT_EQ(rig.host.log.got.size(), 30u);
  ASSERT_EQ(rig.planner.log.got.size(), 30u);
  for (int i = 0; i < 30; ++i) {
    EXPECT_EQ(rig.host.log.got[static_cast<std::size_t>(i)], assign(i));
    EXPECT_EQ(rig.planner.log.got[static_cast<std::size_t>(i)], report(i));
  }
  rig.run(kAuthWait_us + 10'000);
  // Each forgery was either checked against a genuine frame and failed (bad-mac) or met
  // none and expired (unexpected-mac); none verified.
  std::size_t counted = 0;
  for (const End* e : {&rig.planner, &rig.host})
    counted += e->errors(FrameError::BadMac) + e->errors(FrameError::UnexpectedMac);
  EXPECT_GE(counted, forged) << forged << " forged";
  EXPECT_GT(rig.host.errors(FrameError::BadMac), 0u);
  EXPECT_EQ(rig.host.ep->counters().auth_verified, rig.planner.ep->counters().auth_sent);
  EXPECT_EQ(rig.host.ep->counters().peer_restarts + rig.planner.ep->counters().peer_restarts, 0u);
}

// A forged frame between a genuine frame and its Auth frame (same type, same byte 0, other
// content): both wait, the genuine Auth frame verifies the genuine one, the forgery expires.
TEST(LinkAuth, AForgedFrameBetweenAFrameAndItsAuthFrameDisplacesNothing) {
  const AuthKey key = key_from(23);
  Rig rig(101, 202, key, key);
  Interposer attacker(*rig.planner.port, rig.bus, MsgType::ActionAssign, [](const CanFrame& g) {
    CanFrame f = g;
    f.data[2] ^= 0x08;  // another action, same sequence number and tag
    f.data[7] = frame_crc8(f);
    return f;
  });
  rig.planner.ep = std::make_unique<LinkEndpoint>(attacker, rig.planner.log, config(Role::Planner, 101, key));
  ASSERT_TRUE(rig.run_until_up());
  exchange(rig, 20);
  ASSERT_EQ(rig.host.log.got.size(), 20u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(rig.host.log.got[static_cast<std::size_t>(i)], assign(i));
  EXPECT_GE(attacker.forged, 20u);
  rig.run(kAuthWait_us + 10'000);
  EXPECT_EQ(rig.host.ep->auth_waiting(), 0u);
  // Every forgery was counted: checked against the genuine Auth frame (bad-mac) or left
  // unmet (missing-mac); the genuine frames were never resent for it.
  EXPECT_GE(rig.host.errors(FrameError::BadMac) + rig.host.errors(FrameError::MissingMac), attacker.forged);
  EXPECT_EQ(rig.planner.ep->counters().frames_retransmitted, 0u);
}

// §11.3: a heartbeat's pairing bits are not the epoch's, and they change from one heartbeat
// to the next (keyed: 30 heartbeats with one value would happen by chance with 8^-29).
TEST(LinkAuth, AHeartbeatsPairingBitsCannotBePredictedFromTheSession) {
  const AuthKey key = key_from(25);
  Rig rig(101, 202, key, key);
  rig.run(3'000'000);
  ASSERT_TRUE(rig.up());
  std::set<unsigned> values;
  std::size_t heartbeats = 0;
  for (std::size_t i = 0; i + 1 < rig.seen.size(); ++i) {
    if ((rig.seen[i].id >> 5) != static_cast<std::uint32_t>(MsgType::Heartbeat)) continue;
    DecodedFrame a;
    ASSERT_EQ(decode_frame(rig.seen[i + 1], a), FrameError::None);
    values.insert(std::get<AuthMsg>(a.body).for_low3);
    ++heartbeats;
  }
  EXPECT_GE(heartbeats, 30u);
  EXPECT_GE(values.size(), 2u);
}

// The waits are bounded however many forgeries come: kAuthWaitSlots of each, the oldest
// unmet one pushed out (and counted) first; a genuine pair still verifies right after.
TEST(LinkAuth, WaitingIsBoundedAndAGenuinePairStillVerifiesAfterAForgedBurst) {
  const AuthKey key = key_from(27);
  Rig rig(101, 202, key, key);
  ASSERT_TRUE(rig.run_until_up());
  exchange(rig, 2);
  const std::uint8_t tag = session_tag(101, 202);
  for (int i = 0; i < 10; ++i) {
    CanFrame forged, auth_frame;
    ASSERT_EQ(encode_app(ActionAssignMsg{static_cast<ActionId>(700 + i), route::Action::TurnAround, {1, 1, route::Dir::N}},
                         Direction::Down, kNode, {tag, static_cast<std::uint8_t>(10 + i)}, forged), EncodeError::None);
    AuthMsg a;
    a.for_code = static_cast<std::uint8_t>(MsgType::Ack);
    a.for_low3 = static_cast<std::uint8_t>(i & 7);
    ASSERT_EQ(encode_auth(a, Direction::Down, kNode, auth_frame), EncodeError::None);
    rig.bus.inject(forged);
    rig.bus.inject(auth_frame);
  }
  rig.step();
  EXPECT_LE(rig.host.ep->auth_waiting(), 2 * kAuthWaitSlots);
  EXPECT_GE(rig.host.errors(FrameError::MissingMac), 10u - kAuthWaitSlots);
  exchange(rig, 3, 2);
  ASSERT_EQ(rig.host.log.got.size(), 5u);
  EXPECT_EQ(rig.host.log.got[4], assign(4));
}

// ---- key file and epoch counter -------------------------------------------------------------

struct TempDir {
  std::filesystem::path dir;
  TempDir() {
    char tmpl[] = "/tmp/rig-auth-test-XXXXXX";
    dir = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const std::string& bytes, ::mode_t mode) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    ::chmod(p.c_str(), mode);
    return p;
  }
};

TEST(LinkAuth, KeyFileIsRefusedWithItsNameWhenWrong) {
  TempDir t;
  AuthKey k;
  const std::string good = t.write("good.key", std::string(16, '\x5A'), 0600);
  EXPECT_EQ(load_auth_key(good, k), std::nullopt);
  EXPECT_EQ(k.bytes[15], 0x5A);
  auto fails_with = [&](const std::string& path, const std::string& what) {
    const auto err = load_auth_key(path, k);
    ASSERT_TRUE(err.has_value()) << path;
    EXPECT_EQ(err->rfind(path + ": ", 0), 0u) << *err;
    EXPECT_NE(err->find(what), std::string::npos) << *err;
    EXPECT_EQ(err->find("ZZZZ"), std::string::npos) << "the key is never printed";
  };
  fails_with(t.write("short.key", std::string(15, 'Z'), 0600), "exactly 16 raw bytes, it holds 15");
  fails_with(t.write("long.key", std::string(17, 'Z') , 0600), "it holds 17");
  fails_with(t.write("open.key", std::string(16, 'Z'), 0644), "accessible by group or others (mode 0644)");
  fails_with(t.write("group.key", std::string(16, 'Z'), 0640), "mode 0640");
  fails_with((t.dir / "missing.key").string(), "cannot open the key file");
  fails_with(t.dir.string(), "not a regular file");
}

TEST(LinkAuth, EpochCounterCountsPersistsAndRefusesExhaustionOrGarbage) {
  TempDir t;
  const std::string key = (t.dir / "k").string();
  const std::string p = auth_epoch_path(key, true, 0);
  EXPECT_EQ(p, key + ".planner.epoch");
  EXPECT_EQ(auth_epoch_path(key, false, 12), key + ".node12.epoch");
  std::uint16_t e = 0;
  ASSERT_EQ(next_auth_epoch(p, e), std::nullopt);
  EXPECT_EQ(e, 1);
  ASSERT_EQ(next_auth_epoch(p, e), std::nullopt);
  EXPECT_EQ(e, 2);
  std::ifstream in(p);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "2\n");
  const std::string full = t.write("full.epoch", "65535\n", 0600);
  auto err = next_auth_epoch(full, e);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->rfind(full + ": the epoch counter is exhausted", 0), 0u) << *err;
  for (const char* bad : {"", "x\n", "0\n", "65536\n", "12 13\n", "-3\n"}) {
    const std::string b = t.write("bad.epoch", bad, 0600);
    err = next_auth_epoch(b, e);
    ASSERT_TRUE(err) << "'" << bad << "'";
    EXPECT_EQ(err->rfind(b + ": not an epoch counter", 0), 0u) << *err;
  }
}

// The commands' one --auth-key-file set-up: no file is no authentication; a bad file is
// refused naming the option and the file; a good one gives the key and the role's epoch.
TEST(LinkAuth, HostAuthSetUpOfTheCommands) {
  TempDir t;
  std::optional<HostAuth> auth = HostAuth{};
  EXPECT_EQ(prepare_host_auth("", Role::Planner, 1, auth), std::nullopt);
  EXPECT_FALSE(auth.has_value());
  const std::string open = t.write("open.key", std::string(16, 'Z'), 0644);
  const auto err = prepare_host_auth(open, Role::ControlHost, 3, auth);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->rfind("--auth-key-file " + open + ": ", 0), 0u) << *err;
  EXPECT_FALSE(auth.has_value());
  const std::string good = t.write("good.key", std::string(16, '\x5A'), 0600);
  ASSERT_EQ(prepare_host_auth(good, Role::ControlHost, 3, auth), std::nullopt);
  ASSERT_TRUE(auth.has_value());
  EXPECT_EQ(auth->key.bytes[0], 0x5A);
  EXPECT_EQ(auth->epoch, 1);
  ASSERT_EQ(prepare_host_auth(good, Role::ControlHost, 3, auth), std::nullopt);
  EXPECT_EQ(auth->epoch, 2);
  EXPECT_TRUE(std::filesystem::exists(auth_epoch_path(good, false, 3)));
  ASSERT_EQ(prepare_host_auth(good, Role::Planner, 1, auth), std::nullopt);
  EXPECT_EQ(auth->epoch, 1) << "the planner's epoch counter is its own";
}

// Issue 26: two hosts started at once on one key (and one role) both read epoch n and both
// took n + 1 — one epoch, hence one freshness space, used twice under the key. Four
// processes taking 40 epochs each at once now get 160 distinct ones.
TEST(LinkAuth, HostsStartedAtOnceNeverShareAnEpoch) {
  TempDir t;
  const std::string p = auth_epoch_path((t.dir / "k").string(), true, 0);
  constexpr int kHosts = 4, kEach = 40;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::vector<pid_t> kids;
  for (int h = 0; h < kHosts; ++h) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (int i = 0; i < kEach; ++i) {
        std::uint16_t e = 0;
        if (next_auth_epoch(p, e)) e = 0;  // 0: failed
        if (::write(fds[1], &e, sizeof e) != sizeof e) ::_exit(2);
      }
      ::_exit(0);
    }
    kids.push_back(pid);
  }
  ::close(fds[1]);
  std::set<std::uint16_t> got;
  std::size_t n = 0;
  std::uint16_t e = 0;
  while (::read(fds[0], &e, sizeof e) == sizeof e) {
    EXPECT_NE(e, 0) << "a host could not take an epoch";
    got.insert(e);
    ++n;
  }
  ::close(fds[0]);
  for (pid_t k : kids) {
    int status = 0;
    ::waitpid(k, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  EXPECT_EQ(n, static_cast<std::size_t>(kHosts * kEach));
  EXPECT_EQ(got.size(), n) << "two hosts took the same epoch";
  std::ifstream in(p);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, std::to_string(kHosts * kEach) + "\n");
}

}  // namespace
}  // namespace rig::link
