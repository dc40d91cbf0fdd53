// FleetLink over the in-process bus: one planner port serving three control hosts, each
// its own node, session and epoch, on one lossy bus, plain or authenticated (one key for
// all, PROTOCOL.md §11 and §14). The oracle is per node and per incarnation: the message
// numbers each side sent, and what the other side's listener got.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "link/fleet_link.hpp"
#include "link/tests/fleet_link_support.hpp"
#include "link/inproc_bus.hpp"

namespace rig::link {
namespace {

using fleet_test::range;
using fleet_test::Recorder;

// Message k, read back by its number (the action id carries it).
AppMessage assign(int k) {
  return ActionAssignMsg{static_cast<ActionId>(k), route::Action::GoAhead, {k % 20, 3, route::Dir::E}};
}
AppMessage report(int k) { return ExecReportMsg{.action_id = static_cast<ActionId>(k)}; }

// One control host incarnation on its bus port; its messages are numbered from `first`.
struct Host {
  Host(FrameTransport& p, std::uint8_t node, std::uint16_t epoch, int first, const std::optional<AuthKey>& key)
      : port(p),
        ep(p, rx, LinkConfig{.role = Role::ControlHost, .control_host_node = node, .local_epoch = epoch, .auth = key}),
        first_number(first) {}
  FrameTransport& port;
  Recorder rx;
  LinkEndpoint ep;
  int first_number;
  int sent = 0;
};

constexpr int kMessages = 150;  // each way, per node (and per host incarnation)
constexpr std::uint64_t kSendEvery_us = 4'000;

// The fleet's key when authenticated (any 16 bytes: every host of the test has it).
AuthKey test_key() {
  AuthKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0xA0 + i);
  return k;
}

constexpr std::uint16_t kPlannerEpoch = 100;

class Rig {
 public:
  Rig(std::uint64_t seed, const BusFaults& faults, std::optional<AuthKey> key = std::nullopt)
      : key_(key), bus_(seed, faults), planner_port_(bus_.add_port()), observer_(bus_.add_port()),
        forger_(bus_.add_port()) {
    fleet = std::make_unique<FleetLink>(planner_port_);
    fleet->set_conflict_handler([this](std::uint8_t node, const std::string& m) { conflicts[node] = m; });
    for (std::uint8_t n = 1; n <= 3; ++n) {
      EXPECT_EQ(fleet->add_node(n, planner_rx[n], LinkConfig{.local_epoch = kPlannerEpoch, .auth = key_}), "");
      start_host(n, static_cast<std::uint16_t>(200 + n), 0);
    }
  }
  // A control host for `node` on a port of its own (a new process on the bus); the one it
  // replaces, if any, is kept (dead: never stepped again) for the assertions.
  Host& start_host(std::uint8_t node, std::uint16_t epoch, int first_number) {
    if (hosts[node]) retired.push_back(std::move(hosts[node]));
    hosts[node] = std::make_unique<Host>(bus_.add_port(), node, epoch, first_number, key_);
    return *hosts[node];
  }
  // A genuine second host (with the key, when the fleet has one).
  Host& add_twin(std::uint8_t node, std::uint16_t epoch, int first_number) {
    twins.push_back(std::make_unique<Host>(bus_.add_port(), node, epoch, first_number, key_));
    return *twins.back();
  }
  // From now on, something on the bus without the key sends a heartbeat for `node` every
  // 100 ms with the made-up `epoch` (and the planner's, seen on the bus, as its peer's);
  // with_mac: each followed by an Auth frame for it whose MAC is made up too.
  void forge_heartbeats(std::uint8_t node, std::uint16_t epoch, bool with_mac) { forgery_ = {node, epoch, with_mac}; }
  void run_for(std::uint64_t us) {
    for (const std::uint64_t end = now_us + us; now_us < end;) step();
  }

  std::unique_ptr<FleetLink> fleet;
  std::array<Recorder, 4> planner_rx;
  std::array<int, 4> planner_sent{};
  std::array<std::unique_ptr<Host>, 4> hosts;
  std::vector<std::unique_ptr<Host>> retired;
  std::vector<std::unique_ptr<Host>> twins;  // extra hosts claiming a node already taken
  std::map<int, std::string> conflicts;
  std::array<std::uint64_t, 16> down_frames{};  // Down frames on the bus, by node
  std::uint64_t now_us = 0;
  std::uint64_t forged_frames = 0;

 private:
  struct Forgery {
    std::uint8_t node;
    std::uint16_t epoch;
    bool with_mac;
  };
  void forge() {
    CanFrame hb, auth;
    ASSERT_EQ(encode_heartbeat({.epoch = forgery_->epoch, .peer_epoch = kPlannerEpoch, .status = NodeStatus::Ready},
                               Direction::Up, forgery_->node, hb),
              EncodeError::None);
    forger_.send(hb);
    ++forged_frames;
    if (!forgery_->with_mac) return;
    const AuthMsg a{.for_code = static_cast<std::uint8_t>(MsgType::Heartbeat),
                    .for_low3 = static_cast<std::uint8_t>(hb.data[0] & 7),
                    .mac = {0x13, 0x57, 0x9B, 0xDF, 0x24, 0x68}};
    ASSERT_EQ(encode_auth(a, Direction::Up, forgery_->node, auth), EncodeError::None);
    forger_.send(auth);
    ++forged_frames;
  }
  template <class F>
  void each_live_host(F&& f) {
    for (std::uint8_t n = 1; n <= 3; ++n) f(*hosts[n]);
    for (auto& t : twins) f(*t);
  }
  void step() {
    now_us += 1'000;
    bus_.advance_to(now_us);
    CanFrame f;
    while (planner_port_.receive(f)) fleet->on_frame(f, now_us);
    while (observer_.receive(f))
      if (const auto id = decode_can_id(f.id); id && id->direction == Direction::Down) ++down_frames[id->node];
    while (forger_.receive(f)) {
    }
    each_live_host([&](Host& h) {
      while (h.port.receive(f)) h.ep.on_frame(f, now_us);
    });
    if (now_us % kSendEvery_us == 0) send_round();
    if (forgery_ && now_us % 100'000 == 50'000) forge();
    fleet->poll(now_us);
    each_live_host([&](Host& h) { h.ep.poll(now_us); });
  }
  void send_round() {
    for (std::uint8_t n = 1; n <= 3; ++n)
      if (planner_sent[n] < kMessages && !fleet->in_conflict(n) &&
          fleet->endpoint(n)->send(assign(planner_sent[n]), now_us) == SendStatus::Accepted)
        ++planner_sent[n];
    each_live_host([&](Host& h) {
      if (h.sent < kMessages && h.ep.send(report(h.first_number + h.sent), now_us) == SendStatus::Accepted) ++h.sent;
    });
  }
  std::optional<AuthKey> key_;
  InprocBus bus_;
  FrameTransport& planner_port_;
  FrameTransport& observer_;  // sees every frame, as candump would
  FrameTransport& forger_;    // a node without the key
  std::optional<Forgery> forgery_;
};

BusFaults lossy() {
  BusFaults f;
  f.drop = 0.10;
  f.duplicate = 0.02;
  f.reorder = 0.02;
  return f;
}

// 3 nodes, 10% loss plus duplicates and reordering; node 2's control host restarts at
// 300 ms (a new incarnation, a new epoch, on a new port). Every message of nodes 1 and 3
// arrives exactly once, in order, both ways, and neither side of their sessions sees any
// event but the first LinkUp: they never notice. Node 2: its planner session sees the
// restart; every planner message went to exactly one incarnation or was reported
// discarded, none twice; the new incarnation gets every one sent after it came, and all of
// its own reports arrive once. No restart is taken for two hosts on one node.
// Authenticated (one key, one planner epoch for every node): the same, and every node's
// session verified MACs of its own.
TEST(FleetLink, ThreeNodesOneBusLossAndARestartEachMessageOncePerNodeOthersNeverNotice) {
  for (const bool auth : {false, true})
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(std::string(auth ? "authenticated" : "plain") + ", seed " + std::to_string(seed));
    Rig rig(seed, lossy(), auth ? std::optional(test_key()) : std::nullopt);
    rig.run_for(300'000);
    const int old_reports = rig.hosts[2]->sent;
    ASSERT_GT(old_reports, 10);
    rig.start_host(2, 250, 500);  // numbers 500.. for the new incarnation's reports
    rig.run_for(3'000'000);

    for (std::uint8_t n : {1, 3}) {
      SCOPED_TRACE("node " + std::to_string(n));
      EXPECT_EQ(rig.planner_rx[n].got, range(0, kMessages));
      EXPECT_EQ(rig.hosts[n]->rx.got, range(0, kMessages));
      ASSERT_EQ(rig.planner_rx[n].events.size(), 1u);
      EXPECT_EQ(rig.planner_rx[n].events[0].kind, LinkEvent::Kind::LinkUp);
      ASSERT_EQ(rig.hosts[n]->rx.events.size(), 1u);
      EXPECT_EQ(rig.hosts[n]->rx.events[0].kind, LinkEvent::Kind::LinkUp);
    }
    // Node 2, up: the old incarnation's reports, a prefix, each once (the rest were lost
    // with it), then every report of the new one, once, in order.
    const auto& up = rig.planner_rx[2].got;
    std::size_t split = 0;
    while (split < up.size() && up[split] < 500) ++split;
    EXPECT_EQ(std::vector<int>(up.begin(), up.begin() + static_cast<long>(split)), range(0, static_cast<int>(split)));
    EXPECT_LE(split, static_cast<std::size_t>(old_reports));
    EXPECT_EQ(std::vector<int>(up.begin() + static_cast<long>(split), up.end()), range(500, kMessages));
    // Node 2, down: the two incarnations got disjoint, consecutive runs of the numbers, and
    // every number neither got was reported discarded.
    EXPECT_EQ(rig.planner_rx[2].count(LinkEvent::Kind::PeerRestarted), 1u);
    std::uint32_t discarded = 0;
    for (const auto& e : rig.planner_rx[2].events) discarded += e.discarded_messages;
    const auto& old_got = rig.retired.at(0)->rx.got;
    const auto& new_got = rig.hosts[2]->rx.got;
    EXPECT_EQ(old_got, range(0, static_cast<int>(old_got.size())));
    ASSERT_FALSE(new_got.empty());
    EXPECT_EQ(new_got, range(new_got.front(), static_cast<int>(new_got.size())));
    // The discarded are the unacknowledged at the restart: some may have reached the old
    // incarnation (its ack was lost with it), none the new one.
    EXPECT_LE(new_got.front() - static_cast<int>(discarded), static_cast<int>(old_got.size()));
    EXPECT_LE(static_cast<int>(old_got.size()), new_got.front());
    EXPECT_EQ(new_got.back(), kMessages - 1);
    EXPECT_EQ(rig.fleet->counters().conflicts, 0u);
    EXPECT_TRUE(rig.conflicts.empty());
    for (std::uint8_t n = 1; n <= 3; ++n) {
      const LinkCounters& c = rig.fleet->endpoint(n)->counters();
      if (auth) {
        EXPECT_GT(c.auth_verified, std::uint64_t{kMessages}) << "node " << int{n};  // reports, acks, heartbeats
        EXPECT_GT(c.auth_sent, std::uint64_t{kMessages}) << "node " << int{n};
      } else {
        EXPECT_EQ(c.auth_verified + c.auth_sent, 0u);
      }
    }
  }
}

// A second control host started with node 2 while the first lives: the planner names the
// node and both epochs, stops that session (nothing more goes out to node 2), and nodes 1
// and 3 go on as if nothing happened.
// Authenticated, both hosts with the key: their heartbeats verify, so the same.
void two_hosts_claim_node_2(bool auth) {
  Rig rig(7, lossy(), auth ? std::optional(test_key()) : std::nullopt);
  rig.run_for(200'000);
  rig.add_twin(2, 0x0777, 900);
  rig.run_for(600'000);
  ASSERT_EQ(rig.conflicts.size(), 1u);
  const std::string& m = rig.conflicts.at(2);
  EXPECT_NE(m.find("node 2 is claimed by two control hosts"), std::string::npos) << m;
  EXPECT_NE(m.find("0x00ca"), std::string::npos) << m;  // 202, the first host's epoch
  EXPECT_NE(m.find("0x0777"), std::string::npos) << m;
  EXPECT_TRUE(rig.fleet->in_conflict(2));
  rig.run_for(10'000);  // the bus holds a reordered frame for up to 5 ms
  const auto down_before = rig.down_frames[2];
  ASSERT_GT(down_before, 10u);
  rig.run_for(2'500'000);
  EXPECT_EQ(rig.down_frames[2], down_before);  // nothing more went out to node 2
  EXPECT_GT(rig.down_frames[1], down_before);
  EXPECT_GT(rig.fleet->counters().frames_conflicted_node, 20u);
  for (std::uint8_t n : {1, 3}) {
    EXPECT_EQ(rig.planner_rx[n].got, range(0, kMessages));
    EXPECT_EQ(rig.hosts[n]->rx.got, range(0, kMessages));
    EXPECT_EQ(rig.planner_rx[n].events.size(), 1u);
  }
  EXPECT_EQ(rig.fleet->counters().conflicts, 1u);
}

TEST(FleetLink, TwoControlHostsClaimingOneNodeAreAClearErrorAndTheOthersGoOn) {
  for (const bool auth : {false, true}) {
    SCOPED_TRACE(auth ? "authenticated" : "plain");
    two_hosts_claim_node_2(auth);
  }
}

// Something on the bus without the key sends heartbeats for node 2 with a made-up epoch,
// every 100 ms for 3 s, alone or each with a made-up Auth frame. On a plain fleet that
// is two hosts on node 2 (the genuine host's epoch keeps returning while the made-up one
// lives): node 2 is stopped for good. On an authenticated fleet those heartbeats never
// verify, so they never count: no conflict, no restart, every message of node 2 arrives
// once both ways, and the forgeries are counted as dropped (bad-mac, missing-mac).
TEST(FleetLink, ForgedHeartbeatsWithAMadeUpEpochStopNoNodeOfAnAuthenticatedFleet) {
  {
    Rig plain(11, lossy());
    plain.run_for(200'000);
    plain.forge_heartbeats(2, 0x0999, false);
    plain.run_for(1'000'000);
    EXPECT_TRUE(plain.fleet->in_conflict(2)) << "the attack works where nothing is authenticated";
  }
  for (const bool with_mac : {false, true}) {
    SCOPED_TRACE(with_mac ? "each with a made-up MAC" : "without MACs");
    Rig rig(11, lossy(), test_key());
    rig.run_for(200'000);
    rig.forge_heartbeats(2, 0x0999, with_mac);
    rig.run_for(3'000'000);
    EXPECT_GE(rig.forged_frames, 29u);
    EXPECT_FALSE(rig.fleet->in_conflict(2));
    EXPECT_EQ(rig.fleet->counters().conflicts, 0u);
    EXPECT_TRUE(rig.conflicts.empty());
    for (std::uint8_t n = 1; n <= 3; ++n) {
      SCOPED_TRACE("node " + std::to_string(n));
      EXPECT_EQ(rig.planner_rx[n].got, range(0, kMessages));
      EXPECT_EQ(rig.hosts[n]->rx.got, range(0, kMessages));
      EXPECT_TRUE(rig.planner_rx[n].only_link_up());
      EXPECT_EQ(rig.fleet->endpoint(n)->peer_epoch(), 200 + n);
    }
    const LinkCounters& c = rig.fleet->endpoint(2)->counters();
    const auto dropped = [&c](FrameError e) { return c.frame_errors[static_cast<std::size_t>(e)]; };
    if (with_mac) EXPECT_GE(dropped(FrameError::BadMac), 20u);
    else EXPECT_GE(dropped(FrameError::MissingMac), 20u);
  }
}

// The hook the conflict check stands on (session.hpp): LinkListener::on_heartbeat sees every
// heartbeat the endpoint acts on, and on an authenticated link none that failed or lacks
// its MAC. A planner endpoint and a control host (epoch 202) on a clean bus, and a forger
// sending heartbeats with epoch 0x0999 every 50 ms, every other one with a made-up Auth
// frame, for 1 s.
TEST(FleetLink, OnHeartbeatSeesOnlyHeartbeatsWhoseMacVerified) {
  struct Heard final : LinkListener {
    std::vector<std::uint16_t> epochs;
    void on_message(const AppMessage&) override {}
    void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
    void on_link_event(const LinkEvent&) override {}
    void on_heartbeat(const HeartbeatMsg& hb, std::uint64_t) override { epochs.push_back(hb.epoch); }
  };
  for (const bool auth : {false, true}) {
    SCOPED_TRACE(auth ? "authenticated" : "plain");
    const std::optional<AuthKey> key = auth ? std::optional(test_key()) : std::nullopt;
    InprocBus bus(3, {});
    FrameTransport& planner_port = bus.add_port();
    FrameTransport& host_port = bus.add_port();
    FrameTransport& forger = bus.add_port();
    Heard heard;
    Recorder host_rx;
    LinkEndpoint planner(planner_port, heard,
                         LinkConfig{.control_host_node = 2, .local_epoch = kPlannerEpoch, .auth = key});
    LinkEndpoint host(host_port, host_rx,
                      LinkConfig{.role = Role::ControlHost, .control_host_node = 2, .local_epoch = 202, .auth = key});
    CanFrame f;
    for (std::uint64_t now = 1'000; now <= 1'000'000; now += 1'000) {
      if (now % 50'000 == 0) {
        ASSERT_EQ(encode_heartbeat({.epoch = 0x0999, .peer_epoch = kPlannerEpoch}, Direction::Up, 2, f),
                  EncodeError::None);
        forger.send(f);
        if (now % 100'000 == 0) {
          CanFrame a;
          ASSERT_EQ(encode_auth({.for_code = static_cast<std::uint8_t>(MsgType::Heartbeat),
                                 .for_low3 = static_cast<std::uint8_t>(f.data[0] & 7), .mac = {1, 2, 3, 4, 5, 6}},
                                Direction::Up, 2, a),
                    EncodeError::None);
          forger.send(a);
        }
      }
      bus.advance_to(now);
      while (planner_port.receive(f)) planner.on_frame(f, now);
      while (host_port.receive(f)) host.on_frame(f, now);
      while (forger.receive(f)) {
      }
      planner.poll(now);
      host.poll(now);
    }
    EXPECT_EQ(heard.epochs.size(), planner.counters().heartbeats_received);
    const auto forged = std::count(heard.epochs.begin(), heard.epochs.end(), std::uint16_t{0x0999});
    const auto genuine = std::count(heard.epochs.begin(), heard.epochs.end(), std::uint16_t{202});
    EXPECT_GE(genuine, 9);
    EXPECT_EQ(forged + genuine, static_cast<long>(heard.epochs.size()));
    if (auth) {
      EXPECT_EQ(forged, 0);
      EXPECT_GE(planner.counters().frame_errors[static_cast<std::size_t>(FrameError::BadMac)], 9u);
    } else {
      EXPECT_EQ(forged, 20);  // a plain link cannot tell them from the host's
    }
  }
}

TEST(FleetLink, RefusesBadNodesAndCountsFramesOfNodesItDoesNotServe) {
  InprocBus bus(1, {});
  FrameTransport& port = bus.add_port();
  FleetLink fleet(port);
  Recorder r;
  EXPECT_NE(fleet.add_node(0, r, {}).find("1..15"), std::string::npos);
  EXPECT_NE(fleet.add_node(16, r, {}).find("1..15"), std::string::npos);
  EXPECT_EQ(fleet.add_node(4, r, {}), "");
  EXPECT_NE(fleet.add_node(4, r, {}).find("already open"), std::string::npos);
  EXPECT_NE(fleet.add_node(5, r, LinkConfig{.local_epoch = 0}), "");
  EXPECT_EQ(fleet.endpoint(5), nullptr);
  CanFrame hb;
  ASSERT_EQ(encode_heartbeat(HeartbeatMsg{.epoch = 9}, Direction::Up, 6, hb), EncodeError::None);
  fleet.on_frame(hb, 0);  // node 6: no session here
  ASSERT_EQ(encode_heartbeat(HeartbeatMsg{.epoch = 9}, Direction::Down, 4, hb), EncodeError::None);
  fleet.on_frame(hb, 0);  // a Down frame: another planner's, not ours
  EXPECT_EQ(fleet.counters().frames_unknown_node, 1u);
  EXPECT_EQ(fleet.counters().frames_not_rig, 1u);
  EXPECT_EQ(fleet.endpoint(4)->counters().frames_received, 0u);
}

// Each session's heartbeats say "ready", as a HostLink's do (they said "starting" for the
// whole run: the fleet's candump logs showed the planner starting for ever).
TEST(FleetLink, ItsSessionsSayReadyInTheirHeartbeats) {
  InprocBus bus(1, {});
  FrameTransport& port = bus.add_port();
  FrameTransport& other = bus.add_port();
  FleetLink fleet(port);
  Recorder r;
  ASSERT_EQ(fleet.add_node(4, r, LinkConfig{.local_epoch = 7}), "");
  fleet.poll(1000);
  bus.advance_to(2000);
  int heartbeats = 0;
  CanFrame f;
  while (other.receive(f)) {
    DecodedFrame d;
    ASSERT_EQ(decode_frame(f, d), FrameError::None);
    if (const auto* hb = std::get_if<HeartbeatMsg>(&d.body)) {
      EXPECT_EQ(hb->status, NodeStatus::Ready);
      EXPECT_EQ(d.node, 4);
      ++heartbeats;
    }
  }
  EXPECT_EQ(heartbeats, 1);
}

}  // namespace
}  // namespace rig::link
