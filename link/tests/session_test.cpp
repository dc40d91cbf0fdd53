// LinkEndpoint over the in-process bus with a fake clock: handshake, exactly-once in-order
// delivery under seeded faults (1000 seeds), window and transport back-pressure, peer restart,
// heartbeat link-down/link-up, and counted rejection of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "link/tests/protocol_doc.hpp"
#include "link/describe.hpp"
#include "link/inproc_bus.hpp"
#include "link/session.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 3;

struct Recorder final : LinkListener {
  // Delivery log: an AppMessage, or a large message (kind + bytes), in delivery order.
  struct Item {
    std::optional<AppMessage> msg;
    LargeKind kind = LargeKind::MapUpdate;
    std::vector<std::uint8_t> bytes;
    friend bool operator==(const Item&, const Item&) = default;
  };
  std::vector<Item> log;
  std::vector<LinkEvent> events;
  std::vector<std::uint64_t> event_times_us;
  std::vector<FrameError> dropped;
  const std::uint64_t* now_us = nullptr;

  void on_message(const AppMessage& m) override { log.push_back({m, {}, {}}); }
  void on_large_message(LargeKind k, std::span<const std::uint8_t> b) override {
    log.push_back({std::nullopt, k, {b.begin(), b.end()}});
  }
  void on_link_event(const LinkEvent& e) override {
    events.push_back(e);
    event_times_us.push_back(now_us ? *now_us : 0);
  }
  void on_frame_dropped(const CanFrame&, FrameError why) override { dropped.push_back(why); }
  int count(LinkEvent::Kind k) const {
    int n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
};

struct Side {
  FrameTransport* port = nullptr;
  Recorder rec;
  std::unique_ptr<LinkEndpoint> ep;
};

LinkConfig config(Role role, std::uint16_t epoch) {
  LinkConfig c;
  c.role = role;
  c.control_host_node = kNode;
  c.local_epoch = epoch;
  return c;
}

struct Rig {
  InprocBus bus;
  Side planner, host;
  FrameTransport* observer = nullptr;  // sees every frame, like candump
  std::vector<CanFrame> observed;
  std::uint64_t now_us = 0;

  Rig(std::uint64_t seed, const BusFaults& faults, std::uint16_t planner_epoch = 100,
      std::uint16_t host_epoch = 200)
      : bus(seed, faults) {
    planner.port = &bus.add_port();
    host.port = &bus.add_port();
    observer = &bus.add_port();
    planner.rec.now_us = host.rec.now_us = &now_us;
    planner.ep = std::make_unique<LinkEndpoint>(*planner.port, planner.rec,
                                                config(Role::Planner, planner_epoch));
    host.ep = std::make_unique<LinkEndpoint>(*host.port, host.rec,
                                             config(Role::ControlHost, host_epoch));
  }
  void restart_host(std::uint16_t epoch) {
    host.rec = Recorder{};
    host.rec.now_us = &now_us;
    host.ep = std::make_unique<LinkEndpoint>(*host.port, host.rec, config(Role::ControlHost, epoch));
  }
  void pump(Side& s) {
    CanFrame f;
    while (s.port->receive(f)) s.ep->on_frame(f, now_us);
    s.ep->poll(now_us);
  }
  void step(std::uint64_t dt_us = 1000) {
    now_us += dt_us;
    bus.advance_to(now_us);
    pump(planner);
    pump(host);
    CanFrame f;
    while (observer->receive(f)) observed.push_back(f);
  }
  bool run_until_up(std::uint64_t limit_us = 5'000'000) {
    const std::uint64_t end = now_us + limit_us;
    while (now_us < end && !(planner.ep->is_up() && host.ep->is_up())) step();
    return planner.ep->is_up() && host.ep->is_up();
  }
};

// Message i of generation g, distinct in every field so any mix-up shows.
AppMessage assign(int i, int g = 0) {
  return ActionAssignMsg{static_cast<ActionId>(i % kActionIdModulus),
                         static_cast<route::Action>(i % route::kActionCount),
                         {(i * 37 + g * 20000) % 65536, (i * 101 + 7) % 65536,
                          static_cast<route::Dir>(i % 4)}};
}
AppMessage report(int i, int g = 0) {
  return ExecReportMsg{static_cast<ActionId>((i + 500 * g) % kActionIdModulus),
                       static_cast<route::FailReason>(i % 6),
                       static_cast<std::int8_t>(i % 100 - 50),
                       static_cast<std::int8_t>(g), static_cast<route::Dir>(i % 4),
                       static_cast<std::int16_t>(i * 977 % 16384)};
}
std::vector<std::uint8_t> blob(std::size_t n, std::uint32_t seed) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>((i * 131 + seed * 7919) >> 3);
  return v;
}

// A sender that pushes a fixed script (messages with one large message in the middle) as
// fast as the window allows, and logs what the session accepted, in order.
struct Script {
  std::vector<AppMessage> messages;
  std::size_t large_at = 0;
  LargeKind large_kind = LargeKind::PlanUpdate;
  std::vector<std::uint8_t> large;
  std::size_t next = 0;
  bool large_sent = false;
  std::vector<Recorder::Item> accepted;

  bool done() const { return next == messages.size() && (large.empty() || large_sent); }
  void push(LinkEndpoint& ep, std::uint64_t now_us) {
    while (!done()) {
      if (!large.empty() && !large_sent && next == large_at) {
        if (ep.send_large(large_kind, large, now_us) != SendStatus::Accepted) return;
        large_sent = true;
        accepted.push_back({std::nullopt, large_kind, large});
        continue;
      }
      if (ep.send(messages[next], now_us) != SendStatus::Accepted) return;
      accepted.push_back({messages[next], {}, {}});
      ++next;
    }
  }
};

// Control messages and large messages share one sequence stream but a large message is
// delivered at its LAST segment, so control messages sent after send_large() may overtake
// it. Each kind on its own must come out exactly as accepted; and a large message may never
// be delivered before a control message accepted ahead of it.
bool same_streams(const std::vector<Recorder::Item>& got, const std::vector<Recorder::Item>& sent,
                  bool allow_prefix) {
  auto only = [](const std::vector<Recorder::Item>& v, bool large) {
    std::vector<Recorder::Item> out;
    for (const auto& i : v)
      if (i.msg.has_value() != large) out.push_back(i);
    return out;
  };
  for (bool large : {false, true}) {
    const auto g = only(got, large), w = only(sent, large);
    if (allow_prefix ? g.size() > w.size() : g.size() != w.size()) return false;
    if (!std::equal(g.begin(), g.end(), w.begin())) return false;
  }
  // Control messages ahead of each large one (in accept order) are delivered before it.
  std::size_t got_controls = 0, sent_controls = 0, large_seen = 0;
  std::vector<std::size_t> controls_before_large;
  for (const auto& i : sent) {
    if (i.msg) ++sent_controls;
    else controls_before_large.push_back(sent_controls);
  }
  for (const auto& i : got) {
    if (i.msg) ++got_controls;
    else if (got_controls < controls_before_large[large_seen++]) return false;
  }
  return true;
}

TEST(LinkSession, EpochFromClockIsNeverZeroAndAdvancesPer100ms) {
  EXPECT_EQ(epoch_from_clock(0), 1);
  EXPECT_EQ(epoch_from_clock(99'999), 1);
  EXPECT_EQ(epoch_from_clock(100'000), 2);
  EXPECT_EQ(epoch_from_clock(65534ull * 100'000), 65535);
  EXPECT_EQ(epoch_from_clock(65535ull * 100'000), 1);  // wraps past 0
  const std::uint64_t t = 1'765'000'000'000'000ull;  // some Unix time [us]
  EXPECT_GT(static_cast<std::int16_t>(epoch_from_clock(t + 5'000'000) - epoch_from_clock(t)), 0);
}

TEST(LinkSession, BadConfigIsRefusedNamingTheField) {
  InprocBus bus(1, {});
  Recorder rec;
  // The error a config gets, from the endpoint itself (it never throws), and that such an
  // endpoint is inert: it accepts nothing and sends nothing.
  auto error_of = [&](LinkConfig c) {
    LinkEndpoint ep(bus.add_port(), rec, c);
    EXPECT_EQ(ep.config_error(), LinkEndpoint::check_config(c));
    if (!ep.config_error().empty()) {
      EXPECT_EQ(ep.send(ActionRequestMsg{1, 1}, 0), SendStatus::Invalid);
      ep.poll(1'000'000);
      EXPECT_EQ(ep.counters().frames_sent, 0u);
    }
    return ep.config_error();
  };
  LinkConfig c = config(Role::Planner, 1);
  c.control_host_node = 0;
  EXPECT_NE(error_of(c).find("control_host_node must be 1..15"), std::string::npos);
  c.control_host_node = 16;
  EXPECT_NE(error_of(c).find("control_host_node"), std::string::npos);
  EXPECT_NE(error_of(config(Role::Planner, 0)).find("local_epoch"), std::string::npos);
  c = config(Role::Planner, 1);
  c.rto_max_us = c.rto_initial_us - 1;
  EXPECT_NE(error_of(c).find("back-off cap"), std::string::npos);
  c = config(Role::Planner, 1);
  c.heartbeat_interval_us = 0;
  EXPECT_NE(error_of(c).find("must be > 0"), std::string::npos);
  EXPECT_EQ(error_of(config(Role::ControlHost, 7)), "");
}

TEST(LinkSession, HandshakeBringsBothSidesUp) {
  Rig rig(1, {});
  EXPECT_EQ(rig.planner.ep->state(), LinkState::Down);
  ASSERT_TRUE(rig.run_until_up());
  EXPECT_LE(rig.now_us, 5'000u);  // immediate heartbeat replies: a few steps, not periods
  EXPECT_EQ(rig.planner.ep->peer_epoch(), 200);
  EXPECT_EQ(rig.host.ep->peer_epoch(), 100);
  EXPECT_EQ(rig.planner.rec.count(LinkEvent::Kind::LinkUp), 1);
  EXPECT_EQ(rig.host.rec.count(LinkEvent::Kind::LinkUp), 1);
}

TEST(LinkSession, DeliversInOrderBothWaysWithLargeMessages) {
  Rig rig(1, {});
  Script down, up;
  for (int i = 0; i < 100; ++i) down.messages.push_back(assign(i));
  for (int i = 0; i < 100; ++i) up.messages.push_back(report(i));
  down.large_at = 40;
  down.large = blob(4096, 1);
  down.large_kind = LargeKind::MapUpdate;
  up.large_at = 10;
  up.large = blob(777, 2);
  up.large_kind = LargeKind::OperatorText;
  for (int t = 0; t < 20'000 && !(down.done() && up.done() &&
                                  rig.host.rec.log.size() == down.accepted.size() &&
                                  rig.planner.rec.log.size() == up.accepted.size());
       ++t) {
    down.push(*rig.planner.ep, rig.now_us);
    up.push(*rig.host.ep, rig.now_us);
    rig.step();
  }
  EXPECT_TRUE(same_streams(rig.host.rec.log, down.accepted, false));
  EXPECT_TRUE(same_streams(rig.planner.rec.log, up.accepted, false));
  EXPECT_EQ(rig.host.rec.log.size(), 101u);
  EXPECT_EQ(rig.planner.rec.log.size(), 101u);
  EXPECT_EQ(rig.planner.ep->counters().frames_retransmitted, 0u);  // no faults, no timeouts
  EXPECT_EQ(rig.host.ep->counters().frame_errors_total(), 0u);
  EXPECT_EQ(rig.host.ep->counters().large_delivered, 1u);
}

TEST(LinkSession, FullWindowIsReportedNotGrown) {
  Rig rig(1, {});  // never stepped: the link is down, nothing leaves
  for (std::size_t i = 0; i < kTxWindow; ++i)
    EXPECT_EQ(rig.planner.ep->send(assign(static_cast<int>(i)), 0), SendStatus::Accepted);
  EXPECT_EQ(rig.planner.ep->tx_free_slots(), 0u);
  EXPECT_EQ(rig.planner.ep->send(assign(99), 0), SendStatus::WindowFull);
  EXPECT_EQ(rig.planner.ep->counters().window_full, 1u);
  // Wrong direction for the role is refused outright.
  EXPECT_EQ(rig.host.ep->send(assign(1), 0), SendStatus::Invalid);
  EXPECT_EQ(rig.planner.ep->send(report(1), 0), SendStatus::Invalid);
  // Once up, the 16 queued messages are delivered in order.
  ASSERT_TRUE(rig.run_until_up());
  for (int i = 0; i < 50; ++i) rig.step();
  ASSERT_EQ(rig.host.rec.log.size(), kTxWindow);
  for (std::size_t i = 0; i < kTxWindow; ++i)
    EXPECT_EQ(rig.host.rec.log[i].msg, assign(static_cast<int>(i)));
}

// A transport that refuses every other frame, then everything for a while: the session must
// keep each accepted message and retry it with back-off.
struct StubbornTransport final : FrameTransport {
  FrameTransport& inner;
  int calls = 0;
  int refuse_from = 0, refuse_until = 0;
  explicit StubbornTransport(FrameTransport& t) : inner(t) {}
  SendResult send(const CanFrame& f) override {
    ++calls;
    if (calls % 2 == 0 || (calls >= refuse_from && calls < refuse_until)) return SendResult::WouldBlock;
    return inner.send(f);
  }
  bool receive(CanFrame& out) override { return inner.receive(out); }
};

TEST(LinkSession, WouldBlockFramesAreKeptAndRetried) {
  InprocBus bus(3, {});
  StubbornTransport stubborn(bus.add_port());
  stubborn.refuse_from = 20;
  stubborn.refuse_until = 60;
  FrameTransport& host_port = bus.add_port();
  Recorder prec, hrec;
  LinkEndpoint planner(stubborn, prec, config(Role::Planner, 1));
  LinkEndpoint host(host_port, hrec, config(Role::ControlHost, 2));
  Script down;
  for (int i = 0; i < 60; ++i) down.messages.push_back(assign(i));
  std::uint64_t now = 0;
  for (int t = 0; t < 30'000 && hrec.log.size() < down.messages.size(); ++t) {
    now += 500;
    bus.advance_to(now);
    down.push(planner, now);
    CanFrame f;
    while (stubborn.receive(f)) planner.on_frame(f, now);
    planner.poll(now);
    while (host_port.receive(f)) host.on_frame(f, now);
    host.poll(now);
  }
  EXPECT_EQ(hrec.log, down.accepted);
  EXPECT_EQ(down.accepted.size(), 60u);
  EXPECT_GT(planner.counters().tx_would_block, 40u);
  // Back-off: far fewer send attempts than polls while the transport refused everything.
  EXPECT_LT(stubborn.calls, 2000);
}

struct SoakResult {
  bool complete = false;
  std::uint64_t fake_time_us = 0;
  std::uint64_t bad_crc = 0, retransmitted = 0, duplicates = 0, link_downs = 0;
};

SoakResult soak(std::uint64_t seed) {
  BusFaults f;
  f.drop = 0.30;
  f.duplicate = 0.10;
  f.reorder = 0.10;
  f.corrupt = 0.01;
  f.would_block = 0.02;
  Rig rig(seed, f);
  // A quarter of the seeds also lose the bus completely for 0.2..1.1 s mid-stream (longer
  // than link_timeout from 0.5 s on: the link goes down and must come back and finish).
  if (seed % 4 == 0) rig.bus.partition(200'000, 200'000 + 150'000 * (1 + seed % 7));
  Script down, up;
  for (int i = 0; i < 100; ++i) down.messages.push_back(assign(i + static_cast<int>(seed)));
  for (int i = 0; i < 100; ++i) up.messages.push_back(report(i + static_cast<int>(seed)));
  down.large_at = 13;
  down.large = blob(300 + seed % 400, static_cast<std::uint32_t>(seed));  // 61..141 segments
  up.large_at = 57;
  up.large = blob(200, static_cast<std::uint32_t>(seed) + 1);
  up.large_kind = LargeKind::OperatorText;
  auto complete = [&] {
    return down.done() && up.done() && rig.host.rec.log.size() == down.accepted.size() &&
           rig.planner.rec.log.size() == up.accepted.size();
  };
  while (!complete() && rig.now_us < 120'000'000) {
    down.push(*rig.planner.ep, rig.now_us);
    up.push(*rig.host.ep, rig.now_us);
    rig.step();
  }
  // Exactly once and in order, payload by payload: the delivered log must be a prefix of
  // what the other side accepted (and, below, all of it).
  EXPECT_TRUE(same_streams(rig.host.rec.log, down.accepted, true)) << "seed " << seed;
  EXPECT_TRUE(same_streams(rig.planner.rec.log, up.accepted, true)) << "seed " << seed;
  SoakResult r;
  r.complete = complete();
  r.fake_time_us = rig.now_us;
  for (const Side* s : {&rig.planner, &rig.host}) {
    const auto& c = s->ep->counters();
    r.bad_crc += c.frame_errors[static_cast<std::size_t>(FrameError::BadCrc)];
    r.retransmitted += c.frames_retransmitted;
    r.duplicates += c.duplicates_dropped;
    r.link_downs += c.link_down;
    // The peer never restarted: no session reset may have happened.
    EXPECT_EQ(c.peer_restarts, 0u) << "seed " << seed;
  }
  return r;
}

// 30 % loss, 10 % duplication, 10 % reordering, 1 % corruption (1-3 bit flips), 2 %
// WouldBlock, and for every fourth seed a partition; 100 messages each way plus one large
// message each way per seed.
TEST(LinkSession, ExactlyOnceInOrderUnderSeededFaults_1000Seeds) {
  SoakResult total;
  int incomplete = 0;
  std::uint64_t max_time = 0;
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    const SoakResult r = soak(seed);
    if (!r.complete) {
      ++incomplete;
      // Allowed only if the link was declared down (the spec's escape); report it anyway.
      EXPECT_GT(r.link_downs, 0u) << "seed " << seed << " stalled with the link up";
    }
    total.bad_crc += r.bad_crc;
    total.retransmitted += r.retransmitted;
    total.duplicates += r.duplicates;
    total.link_downs += r.link_downs;
    max_time = std::max(max_time, r.fake_time_us);
  }
  EXPECT_EQ(incomplete, 0);
  // The faults really happened and were handled by the mechanisms meant for them.
  EXPECT_GT(total.bad_crc, 100u);
  EXPECT_GT(total.retransmitted, 10'000u);
  EXPECT_GT(total.duplicates, 1'000u);
  EXPECT_GT(total.link_downs, 200u);  // the partitioned seeds (about 140 of them, both sides)
  RecordProperty("link_downs", static_cast<int>(total.link_downs));
  RecordProperty("max_fake_time_ms", static_cast<int>(max_time / 1000));
  std::printf("1000 seeds: %d incomplete, %llu bad-crc frames dropped, %llu retransmissions, "
              "%llu duplicates dropped, %llu link-down events, slowest seed %.1f s fake time\n",
              incomplete, static_cast<unsigned long long>(total.bad_crc),
              static_cast<unsigned long long>(total.retransmitted),
              static_cast<unsigned long long>(total.duplicates),
              static_cast<unsigned long long>(total.link_downs), max_time / 1e6);
}

TEST(LinkSession, PeerRestartMidStreamResetsBothStreams) {
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    BusFaults f;
    f.drop = 0.2;
    f.duplicate = 0.1;
    f.reorder = 0.1;
    f.corrupt = 0.01;
    Rig rig(seed, f);
    Script down1, up1;
    for (int i = 0; i < 300; ++i) down1.messages.push_back(assign(i, 0));
    for (int i = 0; i < 300; ++i) up1.messages.push_back(report(i, 0));
    ASSERT_TRUE(rig.run_until_up());
    // Part of the stream flows, then the host dies with frames in flight both ways.
    while (rig.host.rec.log.size() < 40 && rig.planner.rec.log.size() < 40) {
      down1.push(*rig.planner.ep, rig.now_us);
      up1.push(*rig.host.ep, rig.now_us);
      rig.step();
    }
    const std::size_t planner_got_before = rig.planner.rec.log.size();
    const auto host_log_before = rig.host.rec.log;
    ASSERT_LT(host_log_before.size(), down1.messages.size())
        << "restart must be mid-stream; seed " << seed << " t=" << rig.now_us << " planner got "
        << planner_got_before << "\nplanner: " << describe_counters(rig.planner.ep->counters())
        << "\nhost: " << describe_counters(rig.host.ep->counters());
    const std::vector<CanFrame> old_session_frames = rig.observed;
    rig.restart_host(201);  // new incarnation, newer epoch; its queue still holds old frames

    // Generation 1 after the restart: the planner starts a new script when told.
    Script down2, up2;
    for (int i = 0; i < 30; ++i) down2.messages.push_back(assign(i, 1));
    for (int i = 0; i < 30; ++i) up2.messages.push_back(report(i, 1));
    std::size_t planner_log_at_restart = 0;
    bool planner_told = false;
    for (int t = 0; t < 60'000; ++t) {
      if (!planner_told && rig.planner.rec.count(LinkEvent::Kind::PeerRestarted) == 1) {
        planner_told = true;
        planner_log_at_restart = rig.planner.rec.log.size();
      }
      if (planner_told) down2.push(*rig.planner.ep, rig.now_us);
      up2.push(*rig.host.ep, rig.now_us);
      rig.step();
      if (down2.done() && up2.done() && rig.host.rec.log.size() == down2.accepted.size() &&
          rig.planner.rec.log.size() == planner_log_at_restart + up2.accepted.size())
        break;
    }
    ASSERT_TRUE(planner_told) << "seed " << seed;
    EXPECT_EQ(rig.planner.rec.count(LinkEvent::Kind::PeerRestarted), 1) << "seed " << seed;
    EXPECT_EQ(rig.planner.rec.events.back().kind, LinkEvent::Kind::LinkUp) << "seed " << seed;
    EXPECT_EQ(rig.planner.rec.events.back().peer_epoch, 201);
    // The new host incarnation got exactly the new stream: nothing of the old session.
    EXPECT_EQ(rig.host.rec.log, down2.accepted) << "seed " << seed;
    EXPECT_EQ(rig.host.rec.count(LinkEvent::Kind::PeerRestarted), 0);
    // The planner got a prefix of the old host's stream, then exactly the new one.
    const auto& plog = rig.planner.rec.log;
    ASSERT_GE(plog.size(), planner_got_before);
    ASSERT_EQ(plog.size(), planner_log_at_restart + up2.accepted.size()) << "seed " << seed;
    for (std::size_t i = 0; i < planner_log_at_restart; ++i)
      EXPECT_EQ(plog[i], up1.accepted[i]) << "seed " << seed << " old item " << i;
    for (std::size_t i = 0; i < up2.accepted.size(); ++i)
      EXPECT_EQ(plog[planner_log_at_restart + i], up2.accepted[i]) << "seed " << seed;
    // A frame of the old session replayed now, given exactly the sequence number the new
    // host expects next (as if the old stream had got that far), must be refused by its
    // session tag, not delivered.
    const auto host_expects = static_cast<std::uint8_t>(down2.accepted.size() % kSeqModulus);
    bool replayed = false;
    for (CanFrame old : old_session_frames) {
      DecodedFrame d;
      if (decode_frame(old, d) != FrameError::None || d.type != MsgType::ActionAssign) continue;
      old.data[0] = static_cast<std::uint8_t>((old.data[0] & 0xC0) | host_expects);
      old.data[old.len - 1] = frame_crc8(old);
      const auto stale_before = rig.host.ep->counters().frame_errors[static_cast<std::size_t>(FrameError::StaleSession)];
      const auto log_before = rig.host.rec.log.size();
      rig.bus.inject(old, rig.planner.port);
      rig.step();
      EXPECT_EQ(rig.host.rec.log.size(), log_before) << "seed " << seed;
      EXPECT_EQ(rig.host.ep->counters().frame_errors[static_cast<std::size_t>(FrameError::StaleSession)],
                stale_before + 1);
      replayed = true;
      break;
    }
    EXPECT_TRUE(replayed) << "seed " << seed;
    // What the planner had accepted but not seen acknowledged is reported as discarded: at
    // least everything the old host never got, at most that plus acks lost in flight.
    const std::size_t undelivered = down1.accepted.size() - host_log_before.size();
    for (const auto& e : rig.planner.rec.events) {
      if (e.kind != LinkEvent::Kind::PeerRestarted) continue;
      EXPECT_GE(e.discarded_messages, undelivered) << "seed " << seed;
      EXPECT_LE(e.discarded_messages, undelivered + kTxWindow) << "seed " << seed;
    }
  }
}

TEST(LinkSession, HeartbeatSilenceTakesTheLinkDownAndBackUp) {
  Rig rig(1, {});
  ASSERT_TRUE(rig.run_until_up());
  const std::uint64_t cut = 1'000'000, heal = 2'000'000;
  rig.bus.partition(cut, heal);
  Script down;
  for (int i = 0; i < 10; ++i) down.messages.push_back(assign(i));
  while (rig.now_us < 3'000'000) {
    if (rig.now_us > 1'200'000) down.push(*rig.planner.ep, rig.now_us);  // during the cut
    rig.step();
  }
  const LinkConfig c = rig.planner.ep->config();
  for (Side* s : {&rig.planner, &rig.host}) {
    const auto& ev = s->rec.events;
    ASSERT_EQ(ev.size(), 3u);
    EXPECT_EQ(ev[1].kind, LinkEvent::Kind::LinkDown);
    // Last frame heard just before the cut (a heartbeat period at most): down at
    // cut + timeout - period .. cut + timeout (+1 step).
    EXPECT_GE(s->rec.event_times_us[1], cut + c.link_timeout_us - c.heartbeat_interval_us);
    EXPECT_LE(s->rec.event_times_us[1], cut + c.link_timeout_us + 1000);
    EXPECT_EQ(ev[2].kind, LinkEvent::Kind::LinkUp);
    // Up again within one heartbeat period after the heal.
    EXPECT_GE(s->rec.event_times_us[2], heal);
    EXPECT_LE(s->rec.event_times_us[2], heal + c.heartbeat_interval_us + 2000);
    // Heartbeat cadence: ~10/s over 3 s (plus the few immediate handshake replies).
    EXPECT_GE(s->ep->counters().heartbeats_sent, 29u);
    EXPECT_LE(s->ep->counters().heartbeats_sent, 36u);
  }
  EXPECT_EQ(rig.host.rec.log, down.accepted);  // sent while down, delivered after the heal
  EXPECT_EQ(rig.planner.ep->counters().peer_restarts, 0u);
}

TEST(LinkSession, MalformedAndStaleFramesAreCountedAndDropped) {
  Rig rig(1, {});
  ASSERT_TRUE(rig.run_until_up());
  for (int i = 0; i < 5; ++i) ASSERT_EQ(rig.planner.ep->send(assign(i), rig.now_us), SendStatus::Accepted);
  for (int i = 0; i < 20; ++i) rig.step();
  ASSERT_EQ(rig.host.rec.log.size(), 5u);
  const std::uint8_t tag = session_tag(100, 200);
  auto inject = [&](CanFrame f, bool reseal = true) {
    if (reseal) f.data[f.len - 1] = frame_crc8(f);
    rig.bus.inject(f, rig.planner.port);
    rig.step();
  };
  CanFrame good;
  ASSERT_EQ(encode_app(assign(5), Direction::Down, kNode, {tag, 5}, good), EncodeError::None);
  CanFrame f = good;
  f.id = 0x0A3;  // unknown type (code 0x05)
  inject(f);
  f = good;
  f.len = 6;
  inject(f);  // wrong length
  f = good;
  f.data[7] ^= 0x5A;
  inject(f, false);  // bad crc
  f = good;
  f.id = (f.id & ~0x0Fu) | 4;  // another control host's id
  inject(f);
  f = good;
  f.id |= 0x10;  // an Up frame: the host's own direction
  f.id = make_can_id(MsgType::ExecReport, Direction::Up, kNode);
  f.data[2] &= 0x07;  // keep the reason field valid
  inject(f);
  ASSERT_EQ(encode_app(assign(77), Direction::Down, kNode, {tag, 40}, f), EncodeError::None);
  inject(f);  // seq 40 while 5 is expected: out of window
  ASSERT_EQ(encode_app(assign(78), Direction::Down, kNode, {static_cast<std::uint8_t>(tag ^ 1), 5}, f),
            EncodeError::None);
  inject(f);  // a previous session's tag
  f = CanFrame{};
  f.id = 0x123;
  f.extended = true;
  inject(f, false);
  for (int i = 0; i < 30; ++i) {  // a flood of garbage at every step
    f = good;
    f.data[1 + i % 6] ^= static_cast<std::uint8_t>(1 + i);
    rig.bus.inject(f, rig.planner.port);
  }
  rig.step();
  const auto& c = rig.host.ep->counters();
  auto n = [&](FrameError e) { return c.frame_errors[static_cast<std::size_t>(e)]; };
  EXPECT_EQ(n(FrameError::UnknownType), 1u);
  EXPECT_EQ(n(FrameError::WrongLength), 1u);
  EXPECT_EQ(n(FrameError::BadCrc), 31u);
  EXPECT_EQ(n(FrameError::NotForMe), 2u);
  EXPECT_EQ(n(FrameError::OutOfWindow), 1u);
  EXPECT_EQ(n(FrameError::StaleSession), 1u);
  EXPECT_EQ(n(FrameError::NotRigFrame), 1u);
  EXPECT_EQ(rig.host.rec.log.size(), 5u);  // nothing delivered from all that
  // Each drop was also reported to the listener, in arrival order, for logging.
  ASSERT_GE(rig.host.rec.dropped.size(), 8u);
  const std::vector<FrameError> first_eight(rig.host.rec.dropped.begin(), rig.host.rec.dropped.begin() + 8);
  EXPECT_EQ(first_eight, (std::vector<FrameError>{
                             FrameError::UnknownType, FrameError::WrongLength, FrameError::BadCrc,
                             FrameError::NotForMe, FrameError::NotForMe, FrameError::OutOfWindow,
                             FrameError::StaleSession, FrameError::NotRigFrame}));
  EXPECT_NE(describe_counters(c).find("bad-crc=31"), std::string::npos) << describe_counters(c);
  // And the session still works.
  ASSERT_EQ(rig.planner.ep->send(assign(5), rig.now_us), SendStatus::Accepted);
  for (int i = 0; i < 20; ++i) rig.step();
  ASSERT_EQ(rig.host.rec.log.size(), 6u);
  EXPECT_EQ(rig.host.rec.log[5].msg, assign(5));
  EXPECT_TRUE(rig.host.ep->is_up());
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// Random frames at an up endpoint: it must count every one (dropped with a reason, or used
// as a heartbeat, ack or sequenced frame), never crash, and keep working afterwards. Frames
// that are well-formed AND carry the current tag and an in-window sequence number are
// indistinguishable from the peer's (there is no authentication), so they may be delivered;
// everything else must not be.
TEST(LinkSession, RandomFramesAreCountedAndNeverBreakTheSession) {
  Rig rig(5, {});
  ASSERT_TRUE(rig.run_until_up());
  std::mt19937_64 rng(99);
  const std::uint8_t tag = session_tag(100, 200);
  std::uint64_t wellformed_current = 0;
  const std::size_t n = 50'000;
  for (std::size_t i = 0; i < n; ++i) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(rng() % 0x800);
    if (i % 3 == 0) f.id = (f.id & ~0x1Fu) | kNode;  // often addressed to us, Down
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    if (i % 2 == 0 && f.len > 0) f.data[f.len - 1] = frame_crc8(f);  // half with a valid crc8
    DecodedFrame d;
    if (decode_frame(f, d) == FrameError::None && d.node == kNode && d.direction == Direction::Down &&
        d.type != MsgType::Heartbeat && d.header.tag == tag)
      ++wellformed_current;
    rig.host.ep->on_frame(f, rig.now_us);
  }
  const auto& c = rig.host.ep->counters();
  // Every random frame was either dropped with a reason or was a well-formed frame of ours.
  EXPECT_GE(c.frame_errors_total(), n - wellformed_current - c.heartbeats_received);
  std::printf("random frames: %s (well-formed and current: %llu)\n", describe_counters(c).c_str(),
              static_cast<unsigned long long>(wellformed_current));
  for (FrameError e : {FrameError::NotRigFrame, FrameError::UnknownType, FrameError::WrongLength,
                       FrameError::BadCrc, FrameError::NotForMe, FrameError::WrongDirection})
    EXPECT_GT(c.frame_errors[static_cast<std::size_t>(e)], 100u) << frame_error_name(e);
  EXPECT_LE(c.messages_delivered, wellformed_current);
  // The session keeps working (the random heartbeats may have reset or stalled it: a
  // random epoch newer than ours is a "restart"; the link must come back up either way).
  for (int i = 0; i < 3000 && !(rig.planner.ep->is_up() && rig.host.ep->is_up()); ++i) rig.step();
  ASSERT_TRUE(rig.planner.ep->is_up() && rig.host.ep->is_up());
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// PROTOCOL.md §8 prints this exchange frame by frame: handshake, one action, its report,
// both acks. The test regenerates it from a fake-clock run and compares.
TEST(LinkSession, TranscriptMatchesProtocolMd) {
  Rig rig(1, {}, 101, 202);
  std::vector<std::string> lines;
  auto record = [&] {
    for (const CanFrame& f : rig.observed) {
      char head[32];
      std::snprintf(head, sizeof head, "(%.6f) %03X#", f.timestamp_us / 1e6, f.id);
      std::string line = head;
      for (int i = 0; i < f.len; ++i) {
        char b[4];
        std::snprintf(b, sizeof b, "%02X", f.data[i]);
        line += b;
      }
      lines.push_back(line + "  " + describe_frame(f));
    }
    rig.observed.clear();
  };
  ASSERT_TRUE(rig.run_until_up());
  record();
  ASSERT_EQ(rig.planner.ep->send(ActionAssignMsg{17, route::Action::GoAhead, {3, 3, route::Dir::S}},
                                 rig.now_us),
            SendStatus::Accepted);
  rig.step();
  ASSERT_EQ(rig.host.ep->send(ExecReportMsg{17, route::FailReason::None, 0, 2, route::Dir::S, 0},
                              rig.now_us),
            SendStatus::Accepted);
  // The delayed Acks (ack_delay 4 ms, PROTOCOL.md §12.4) follow.
  for (int i = 0; i < 6; ++i) rig.step();
  record();
  // PROTOCOL.md §8 is the oracle: its transcript, line for line (blank lines aside).
  std::vector<std::string> expected;
  for (const std::string& line : testdoc::fenced_block("## 8. A session on the wire"))
    if (!line.empty()) expected.push_back(line);
  ASSERT_EQ(expected.size(), 8u) << "PROTOCOL.md §8 has no transcript block";
  EXPECT_EQ(lines, expected);
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// Two control hosts (nodes 2 and 5) and the planner's two sessions on one bus, with faults.
// Each session sees the other's frames (no kernel filters here) and must ignore them.
TEST(LinkSession, TwoControlHostsShareOneBus) {
  BusFaults f;
  f.drop = 0.1;
  f.duplicate = 0.05;
  f.reorder = 0.05;
  InprocBus bus(11, f);
  struct Session {
    Recorder planner_rec, host_rec;
    std::unique_ptr<LinkEndpoint> planner, host;
    FrameTransport *planner_port, *host_port;
    Script down, up;
  };
  Session s[2];
  const std::uint8_t nodes[2] = {2, 5};
  for (int k = 0; k < 2; ++k) {
    s[k].planner_port = &bus.add_port();
    s[k].host_port = &bus.add_port();
    LinkConfig pc{.role = Role::Planner, .control_host_node = nodes[k], .local_epoch = 40};
    LinkConfig hc{.role = Role::ControlHost, .control_host_node = nodes[k],
                  .local_epoch = static_cast<std::uint16_t>(70 + k)};
    s[k].planner = std::make_unique<LinkEndpoint>(*s[k].planner_port, s[k].planner_rec, pc);
    s[k].host = std::make_unique<LinkEndpoint>(*s[k].host_port, s[k].host_rec, hc);
    for (int i = 0; i < 80; ++i) s[k].down.messages.push_back(assign(i, k));
    for (int i = 0; i < 80; ++i) s[k].up.messages.push_back(report(i, k));
  }
  std::uint64_t now = 0;
  auto pump = [&](LinkEndpoint& ep, FrameTransport& port) {
    CanFrame fr;
    while (port.receive(fr)) ep.on_frame(fr, now);
    ep.poll(now);
  };
  for (int t = 0; t < 20'000; ++t) {
    now += 1000;
    bus.advance_to(now);
    bool all = true;
    for (auto& x : s) {
      x.down.push(*x.planner, now);
      x.up.push(*x.host, now);
      pump(*x.planner, *x.planner_port);
      pump(*x.host, *x.host_port);
      all = all && x.host_rec.log.size() == 80 && x.planner_rec.log.size() == 80;
    }
    if (all) break;
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(s[k].host_rec.log, s[k].down.accepted) << "node " << int(nodes[k]);
    EXPECT_EQ(s[k].planner_rec.log, s[k].up.accepted) << "node " << int(nodes[k]);
    // It heard the other session's traffic and set it aside.
    EXPECT_GT(s[k].planner->counters().frame_errors[static_cast<std::size_t>(FrameError::NotForMe)], 100u);
    EXPECT_EQ(s[k].planner->counters().peer_restarts, 0u);
  }
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// A restart with an OLDER epoch (a clock-derived epoch that wrapped, say) is not believed
// while the link is up — it could be a stray frame — but once the old incarnation has been
// silent for link_timeout the planner accepts it, and the session comes back.
// The planning host's listener blocks on every message it is handed (a journal write and a
// plan search: 25 ms in a loaded VM), during which its loop neither reads nor polls. Without
// ack_before_delivery the delayed Ack waits for that work, the control host's RTO (10 ms
// floor) fires and it retransmits frames the planner had: what e2e_section31 showed. With
// it, the Ack leaves before the work: no retransmission, every report once, in order.
struct BlockingRun {
  std::uint64_t host_retransmissions = 0, planner_acks = 0;
  std::vector<Recorder::Item> delivered;
};
BlockingRun run_with_blocking_planner(bool ack_before_delivery, bool auth) {
  Rig rig(1, {});
  LinkConfig pc = config(Role::Planner, 100), hc = config(Role::ControlHost, 200);
  pc.ack_before_delivery = ack_before_delivery;
  if (auth) pc.auth = hc.auth = AuthKey{};
  rig.planner.ep = std::make_unique<LinkEndpoint>(*rig.planner.port, rig.planner.rec, pc);
  rig.host.ep = std::make_unique<LinkEndpoint>(*rig.host.port, rig.host.rec, hc);
  EXPECT_TRUE(rig.run_until_up());
  constexpr std::uint64_t kWork_us = 25'000, kReportEvery_us = 60'000;
  constexpr int kReports = 30;
  std::uint64_t busy_until = 0, next_report = rig.now_us;
  int sent = 0;
  const std::uint64_t end = rig.now_us + kReports * kReportEvery_us + 500'000;
  while (rig.now_us < end) {
    rig.now_us += 500;
    rig.bus.advance_to(rig.now_us);
    if (sent < kReports && rig.now_us >= next_report) {
      EXPECT_EQ(rig.host.ep->send(report(sent), rig.now_us), SendStatus::Accepted);
      ++sent;
      next_report += kReportEvery_us;
    }
    rig.pump(rig.host);
    if (rig.now_us < busy_until) continue;  // the planner is working: nothing read or sent
    const std::size_t before = rig.planner.rec.log.size();
    rig.pump(rig.planner);
    if (rig.planner.rec.log.size() > before) busy_until = rig.now_us + kWork_us;
  }
  return {rig.host.ep->counters().frames_retransmitted, rig.planner.ep->counters().acks_sent,
          rig.planner.rec.log};
}

TEST(LinkSession, AckBeforeDeliveryKeepsABlockingListenerFromCausingRetransmissions) {
  std::vector<Recorder::Item> want;
  for (int i = 0; i < 30; ++i) want.push_back({report(i), {}, {}});
  for (const bool auth : {false, true}) {
    SCOPED_TRACE(auth ? "authenticated" : "plain");
    const BlockingRun late = run_with_blocking_planner(false, auth);
    EXPECT_GE(late.host_retransmissions, 25u);  // the cause, reproduced
    EXPECT_EQ(late.delivered, want);
    const BlockingRun first = run_with_blocking_planner(true, auth);
    EXPECT_EQ(first.host_retransmissions, 0u);
    EXPECT_EQ(first.delivered, want);
    EXPECT_GE(first.planner_acks, 30u);  // one per report at least
  }
}

TEST(LinkSession, OlderEpochRestartIsAcceptedAfterTheLinkTimesOut) {
  Rig rig(1, {});
  ASSERT_TRUE(rig.run_until_up());
  for (int i = 0; i < 50; ++i) rig.step();
  const std::uint64_t restart_at = rig.now_us;
  rig.restart_host(150);  // 150 < 200
  std::uint64_t restarted_at = 0;
  while (rig.now_us < restart_at + 2'000'000 && !(rig.planner.ep->is_up() && rig.host.ep->is_up() &&
                                                  rig.planner.ep->peer_epoch() == 150)) {
    rig.step();
    if (!restarted_at && rig.planner.rec.count(LinkEvent::Kind::PeerRestarted) == 1)
      restarted_at = rig.now_us;
  }
  ASSERT_TRUE(rig.planner.ep->is_up() && rig.host.ep->is_up());
  EXPECT_EQ(rig.planner.ep->peer_epoch(), 150);
  const LinkConfig c = rig.planner.ep->config();
  EXPECT_GE(restarted_at, restart_at + c.link_timeout_us - c.heartbeat_interval_us);
  EXPECT_LE(restarted_at, restart_at + c.link_timeout_us + c.heartbeat_interval_us + 2000);
  EXPECT_GT(rig.planner.ep->counters().frame_errors[static_cast<std::size_t>(FrameError::StaleSession)], 0u);
  // And data flows in the new session.
  ASSERT_EQ(rig.planner.ep->send(assign(1), rig.now_us), SendStatus::Accepted);
  for (int i = 0; i < 10; ++i) rig.step();
  ASSERT_EQ(rig.host.rec.log.size(), 1u);
  EXPECT_EQ(rig.host.rec.log[0].msg, assign(1));
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// The benchmark's loss phase in simulated time: round trips (the host answers each
// ActionAssign with an ExecReport at once) and then 4 KiB messages over a bus that drops
// `drop` of the frames, every 100 us a step. Returns the simulated time it took.
struct LossRun {
  std::uint64_t round_trips_us = 0, transfers_us = 0;
  std::uint32_t rto_after_us = 0;
  std::uint64_t retransmitted = 0;
  double rto_mean_us = 0;
  std::uint32_t rto_max_us = 0;
};
LossRun run_under_loss(LinkConfig::RtoMode mode, double drop, std::uint64_t seed, int rounds, int transfers) {
  BusFaults faults;
  faults.drop = drop;
  InprocBus bus(seed, faults);
  Side planner, host;
  planner.port = &bus.add_port();
  host.port = &bus.add_port();
  LinkConfig pc = config(Role::Planner, 100), hc = config(Role::ControlHost, 200);
  pc.rto_mode = hc.rto_mode = mode;
  planner.ep = std::make_unique<LinkEndpoint>(*planner.port, planner.rec, pc);
  host.ep = std::make_unique<LinkEndpoint>(*host.port, host.rec, hc);
  std::uint64_t now = 0;
  std::size_t answered = 0;
  auto step = [&] {
    now += 100;
    bus.advance_to(now);
    for (Side* s : {&planner, &host}) {
      CanFrame f;
      while (s->port->receive(f)) s->ep->on_frame(f, now);
      s->ep->poll(now);
    }
    for (; answered < host.rec.log.size(); ++answered)
      if (host.rec.log[answered].msg) host.ep->send(report(static_cast<int>(answered)), now);
  };
  while (!(planner.ep->is_up() && host.ep->is_up())) step();
  LossRun out;
  const std::uint64_t t0 = now;
  for (int i = 0; i < rounds; ++i) {
    while (planner.ep->send(assign(i), now) != SendStatus::Accepted) step();
    const std::size_t want = static_cast<std::size_t>(i) + 1;
    while (planner.rec.log.size() < want) step();
    out.rto_mean_us += planner.ep->current_rto_us() / double(rounds);
    out.rto_max_us = std::max(out.rto_max_us, planner.ep->current_rto_us());
  }
  out.round_trips_us = now - t0;
  const std::uint64_t t1 = now;
  const auto bytes = blob(4096, 7);
  for (int i = 0; i < transfers; ++i) {
    while (planner.ep->send_large(LargeKind::MapUpdate, bytes, now) != SendStatus::Accepted) step();
    while (planner.ep->large_in_progress()) step();
  }
  out.transfers_us = now - t1;
  out.rto_after_us = planner.ep->current_rto_us();
  out.retransmitted = planner.ep->counters().frames_retransmitted + host.ep->counters().frames_retransmitted;
  return out;
}

// Requirement 3 of issue 12: under 20 % loss the adaptive RTO recovers faster than the
// fixed 20 ms one, in simulated time (no machine speed in it), and stays near its floor: with
// the RTT sample taken from the longest wait among the newly acked frames, a lost Ack made
// samples as long as the RTO itself and seed 3 ratcheted it to 60 ms on average (163 ms at
// most), slower than the fixed RTO.
TEST(LinkRtoUnderLoss, AdaptiveRecoversFasterThanFixedAndStaysNearItsFloor) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const LossRun a = run_under_loss(LinkConfig::RtoMode::Adaptive, 0.2, seed, 200, 3);
    const LossRun f = run_under_loss(LinkConfig::RtoMode::Fixed, 0.2, seed, 200, 3);
    EXPECT_LT(a.round_trips_us, f.round_trips_us);
    EXPECT_LT(a.transfers_us, f.transfers_us);
    EXPECT_LT(a.rto_mean_us, 12'000.0);  // the floor is 10 ms; the fixed RTO 20 ms
    EXPECT_GT(a.retransmitted, 0u);      // the loss was there
  }
}

}  // namespace
}  // namespace rig::link

namespace rig::link {
namespace {

// CAN FD (PROTOCOL.md §15) through two sessions over the in-process bus, authenticated or
// not, with loss and duplication: control messages and 4 KiB messages both ways arrive once
// and unaltered (the oracle: what was sent); every frame on the bus is a CAN FD frame; a
// message takes 66 SegmentData frames where classic CAN takes 586.
void fd_session_run(bool auth, std::uint64_t seed) {
  BusFaults faults;
  faults.drop = 0.1;
  faults.duplicate = 0.05;
  InprocBus bus(seed, faults);
  Side planner, host;
  planner.port = &bus.add_port();
  host.port = &bus.add_port();
  FrameTransport& observer = bus.add_port();
  LinkConfig pc = config(Role::Planner, 100), hc = config(Role::ControlHost, 200);
  pc.fd = hc.fd = true;
  if (auth) {
    AuthKey key;
    for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 29 + 3);
    pc.auth = hc.auth = key;
  }
  planner.ep = std::make_unique<LinkEndpoint>(*planner.port, planner.rec, pc);
  host.ep = std::make_unique<LinkEndpoint>(*host.port, host.rec, hc);
  std::uint64_t now = 0;
  std::size_t frames = 0, fd_frames = 0, long_frames = 0;
  auto step = [&] {
    now += 200;
    bus.advance_to(now);
    for (Side* s : {&planner, &host}) {
      CanFrame f;
      while (s->port->receive(f)) s->ep->on_frame(f, now);
      s->ep->poll(now);
    }
    CanFrame f;
    while (observer.receive(f)) {
      ++frames;
      fd_frames += f.fd;
      long_frames += f.len > 8;
    }
  };
  while (!(planner.ep->is_up() && host.ep->is_up())) step();
  const auto down = blob(4096, 11), up = blob(4096, 12);
  std::vector<Recorder::Item> want_host, want_planner;
  for (int i = 0; i < 20; ++i) {
    while (planner.ep->send(assign(i), now) != SendStatus::Accepted) step();
    want_host.push_back({assign(i), {}, {}});
    while (host.ep->send(report(i), now) != SendStatus::Accepted) step();
    want_planner.push_back({report(i), {}, {}});
    if (i % 10 == 5) {
      while (planner.ep->send_large(LargeKind::MapUpdate, down, now) != SendStatus::Accepted) step();
      want_host.push_back({std::nullopt, LargeKind::MapUpdate, down});
      while (host.ep->send_large(LargeKind::OperatorText, up, now) != SendStatus::Accepted) step();
      want_planner.push_back({std::nullopt, LargeKind::OperatorText, up});
    }
  }
  for (int i = 0; i < 200'000 && (host.rec.log.size() < want_host.size() ||
                                  planner.rec.log.size() < want_planner.size() ||
                                  planner.ep->large_in_progress() || host.ep->large_in_progress());
       ++i)
    step();
  EXPECT_TRUE(same_streams(host.rec.log, want_host, false));
  EXPECT_TRUE(same_streams(planner.rec.log, want_planner, false));
  EXPECT_EQ(fd_frames, frames);  // every frame on the bus
  EXPECT_GT(long_frames, 0u);
  // 2 messages each way, 66 SegmentData frames each sent at least once (and only the lost
  // ones again: far below classic CAN's 586 a message).
  EXPECT_GE(planner.ep->counters().data_frames_sent, 2u * 66u);
  EXPECT_LT(planner.ep->counters().data_frames_sent, 2u * 66u * 2u);
  EXPECT_EQ(planner.ep->counters().large_delivered, 2u);
  EXPECT_EQ(host.ep->counters().large_delivered, 2u);
}

TEST(LinkSessionFd, ExactlyOnceOverCanFdPlainAndAuthenticatedUnderLoss) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    fd_session_run(false, seed);
    fd_session_run(true, seed);
  }
}

}  // namespace
}  // namespace rig::link
