// The authenticated link on real SocketCAN (label can), attacked with can-utils on a
// private vcan: frames forged with cansend (valid CRC, the live tag and the next sequence
// number; a wrong MAC, or none), a captured genuine frame altered and replayed with
// canplayer, and the candump capture of a whole authenticated run replayed with canplayer
// into a new run. Each attack must be rejected, counted by kind, and deliver nothing;
// the genuine stream goes on. Epochs come from the key's counter files, as on the hosts.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>

#include "link/auth.hpp"
#include "link/messages.hpp"
#include "link/session.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 3;

struct Collector final : LinkListener {
  std::vector<AppMessage> messages;
  void on_message(const AppMessage& m) override { messages.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent&) override {}
};

std::uint64_t errors(const LinkEndpoint& ep, FrameError e) {
  return ep.counters().frame_errors[static_cast<std::size_t>(e)];
}

// A key file (mode 0600) in the test's scratch directory, and its counter files' base.
std::string make_key(const std::string& name, std::uint8_t seed) {
  const std::string path = test::scratch_path(name);
  std::remove((path + ".planner.epoch").c_str());
  std::remove((path + ".node3.epoch").c_str());
  std::ofstream out(path, std::ios::binary);
  for (int i = 0; i < 16; ++i) out.put(static_cast<char>(seed * 17 + i));
  out.close();
  ::chmod(path.c_str(), 0600);
  return path;
}

// Both ends of one session on `iface`, each taking its epoch from the key's counter file.
struct Pair {
  SocketCanTransport planner_can, host_can;
  Collector planner_rx, host_rx;
  std::unique_ptr<LinkEndpoint> planner, host;
  EndpointLoop loop;

  Pair(const std::string& iface, const std::string& key_path)
      : planner_can(SocketCanOptions{.interface = iface, .filters = {to_id_filter(kPlannerRxFilter)}}),
        host_can(SocketCanOptions{.interface = iface, .filters = {to_id_filter(control_host_rx_filter(kNode))}}) {
    AuthKey key;
    EXPECT_EQ(load_auth_key(key_path, key), std::nullopt);
    LinkConfig pc{.role = Role::Planner, .control_host_node = kNode, .local_epoch = 1,
                  .link_timeout_us = 5'000'000};  // generous: the VM is slow
    pc.auth = key;
    LinkConfig hc = pc;
    hc.role = Role::ControlHost;
    EXPECT_EQ(next_auth_epoch(auth_epoch_path(key_path, true, kNode), pc.local_epoch), std::nullopt);
    EXPECT_EQ(next_auth_epoch(auth_epoch_path(key_path, false, kNode), hc.local_epoch), std::nullopt);
    planner = std::make_unique<LinkEndpoint>(planner_can, planner_rx, pc);
    host = std::make_unique<LinkEndpoint>(host_can, host_rx, hc);
    loop.add(*planner, planner_can);
    loop.add(*host, host_can);
  }
  bool come_up() {
    return loop.run_until([&] { return planner->is_up() && host->is_up(); }, 30'000'000);
  }
  // n ActionAssigns down (ids first..), each answered by an ExecReport up; waits for all.
  bool exchange(int first, int n) {
    const std::size_t want_host = host_rx.messages.size() + static_cast<std::size_t>(n);
    const std::size_t want_planner = planner_rx.messages.size() + static_cast<std::size_t>(n);
    for (int i = first; i < first + n; ++i) {
      const ActionAssignMsg a{.action_id = static_cast<ActionId>(i), .action = route::Action::TurnLeft,
                              .state = {i, 7, route::Dir::S}};
      ExecReportMsg r;
      r.action_id = static_cast<ActionId>(i);
      if (planner->send(a, monotonic_now_us()) != SendStatus::Accepted) return false;
      if (host->send(r, monotonic_now_us()) != SendStatus::Accepted) return false;
      if (!loop.run_until([&] { return planner->tx_free_slots() == kTxWindow && host->tx_free_slots() == kTxWindow; },
                          30'000'000))
        return false;
    }
    return loop.run_until([&] {
      return host_rx.messages.size() == want_host && planner_rx.messages.size() == want_planner;
    }, 30'000'000);
  }
};

TEST(LinkAuthCan, ForgedAndAlteredFramesAreRejectedCountedAndNotDelivered) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigauth0"));
  const std::string key = make_key("rig-auth-forge.key", 1);
  const std::string dump_path = test::scratch_path("rig-auth-forge.log");
  test::CandumpCapture dump({"rigauth0"}, dump_path);
  ASSERT_TRUE(dump.started());
  Pair p("rigauth0", key);
  ASSERT_TRUE(p.planner_can.is_open()) << p.planner_can.open_error();
  ASSERT_TRUE(p.come_up());
  ASSERT_TRUE(p.exchange(0, 5));  // the host now expects seq 5

  // The forgery: an ActionAssign the attacker made with the rig's codec from what it read
  // on the bus — the live tag, the next sequence number, a valid CRC.
  const std::uint8_t tag = session_tag(p.planner->local_epoch(), p.host->local_epoch());
  CanFrame forged;
  ASSERT_EQ(encode_app(ActionAssignMsg{.action_id = 999, .action = route::Action::TurnAround,
                                       .state = {9, 9, route::Dir::N}},
                       Direction::Down, kNode, SeqHeader{tag, 5}, forged), EncodeError::None);
  AuthMsg guess;
  guess.for_code = static_cast<std::uint8_t>(MsgType::ActionAssign);
  guess.for_low3 = forged.data[0] & 7;
  guess.mac = {0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01};
  CanFrame guess_frame;
  ASSERT_EQ(encode_auth(guess, Direction::Down, kNode, guess_frame), EncodeError::None);

  const std::uint64_t bad_before = errors(*p.host, FrameError::BadMac);
  const std::uint64_t missing_before = errors(*p.host, FrameError::MissingMac);
  // While frames are injected only the host is pumped: the planner sends nothing (it sends
  // only when polled), so no genuine frame can fall between a forged frame and its Auth frame.
  EndpointLoop host_only;
  host_only.add(*p.host, p.host_can);
  // With a wrong MAC (canplayer puts both frames back to back, as a sender does)...
  const std::string forged_path = test::scratch_path("rig-auth-forged.log");
  {
    std::ofstream play(forged_path);
    play << "(0.000000) rigauth0 " << test::cansend_arg(forged) << "\n"
         << "(0.000000) rigauth0 " << test::cansend_arg(guess_frame) << "\n";
  }
  ASSERT_EQ(test::run_while_pumping(host_only, "canplayer -t -I " + forged_path), 0);
  ASSERT_TRUE(host_only.run_until([&] { return errors(*p.host, FrameError::BadMac) > bad_before; }, 10'000'000));
  // Both wait on for their own partners (PROTOCOL.md §11.3) until their wait ends, then
  // leave uncounted: the failed check counted them.
  ASSERT_TRUE(host_only.run_until([&] { return p.host->auth_waiting() == 0; }, 10'000'000));
  // ... and with none (cansend): dropped as missing-mac when its wait ends.
  ASSERT_EQ(test::run_while_pumping(host_only, "cansend rigauth0 " + test::cansend_arg(forged)), 0);
  ASSERT_TRUE(p.loop.run_until([&] { return errors(*p.host, FrameError::MissingMac) > missing_before; }, 10'000'000));

  // Altered in flight: the genuine ActionAssign #4 and its Auth frame from the capture,
  // replayed with canplayer after changing the action and fixing the CRC-8.
  std::string text = dump.stop();
  std::vector<std::string> storage;
  const auto records = test::parse_log(text, storage);
  std::optional<CanFrame> genuine, genuine_auth;
  for (std::size_t i = 0; i + 1 < records.size(); ++i) {
    DecodedFrame d;
    if (decode_frame(records[i].frame, d) != FrameError::None || d.type != MsgType::ActionAssign) continue;
    const auto& m = std::get<ActionAssignMsg>(std::get<AppMessage>(d.body));
    if (m.action_id == 4 && records[i + 1].frame.id == make_can_id(MsgType::Auth, Direction::Down, kNode)) {
      genuine = records[i].frame;
      genuine_auth = records[i + 1].frame;
      break;
    }
  }
  ASSERT_TRUE(genuine && genuine_auth) << "no ActionAssign #4 followed by its Auth frame in the capture:\n" << text;
  CanFrame altered = *genuine;
  altered.data[2] ^= 0x08;  // turn-left -> another action, same id
  altered.data[0] = static_cast<std::uint8_t>((tag << 6) | 5);  // the next sequence number
  altered.data[7] = frame_crc8(altered);
  CanFrame altered_auth = *genuine_auth;
  altered_auth.data[0] = static_cast<std::uint8_t>((5 & 7) << 5 | static_cast<unsigned>(MsgType::ActionAssign));
  altered_auth.data[7] = frame_crc8(altered_auth);
  const std::string play_path = test::scratch_path("rig-auth-altered.log");
  {
    std::ofstream play(play_path);
    play << "(0.000000) rigauth0 " << test::cansend_arg(altered) << "\n"
         << "(0.000000) rigauth0 " << test::cansend_arg(altered_auth) << "\n";
  }
  const std::uint64_t bad_mid = errors(*p.host, FrameError::BadMac);
  ASSERT_EQ(test::run_while_pumping(host_only, "canplayer -t -I " + play_path), 0);
  ASSERT_TRUE(host_only.run_until([&] { return errors(*p.host, FrameError::BadMac) > bad_mid; }, 10'000'000));

  EXPECT_EQ(errors(*p.host, FrameError::BadMac), bad_before + 2);
  EXPECT_GE(errors(*p.host, FrameError::MissingMac), missing_before + 1);
  ASSERT_EQ(p.host_rx.messages.size(), 5u);  // nothing forged or altered was delivered
  // The genuine #5 still gets through as seq 5: the forgeries took nothing from the stream.
  ASSERT_TRUE(p.exchange(5, 1));
  ASSERT_EQ(p.host_rx.messages.size(), 6u);
  EXPECT_EQ(std::get<ActionAssignMsg>(p.host_rx.messages[5]).action_id, 5);
  for (const AppMessage& m : p.host_rx.messages)
    EXPECT_NE(std::get<ActionAssignMsg>(m).action_id, 999);
  EXPECT_TRUE(p.planner->is_up() && p.host->is_up());
  std::remove(dump_path.c_str());
  std::remove(play_path.c_str());
  std::remove(forged_path.c_str());
}

TEST(LinkAuthCan, ReplayOfAWholeAuthenticatedRunIntoANewRunDeliversNothing) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigauth1"));
  const std::string key = make_key("rig-auth-replay.key", 2);
  const std::string dump_path = test::scratch_path("rig-auth-replay.log");
  std::string capture;
  {
    test::CandumpCapture dump({"rigauth1"}, dump_path);
    ASSERT_TRUE(dump.started());
    Pair first("rigauth1", key);
    ASSERT_TRUE(first.come_up());
    ASSERT_TRUE(first.exchange(0, 20));
    ASSERT_EQ(first.host_rx.messages.size(), 20u);
    capture = dump.stop();
  }
  std::vector<std::string> storage;
  const auto records = test::parse_log(capture, storage);
  std::size_t assigns = 0;
  for (const auto& r : records) assigns += (r.frame.id >> 5) == static_cast<std::uint32_t>(MsgType::ActionAssign);
  ASSERT_GE(assigns, 20u) << "the capture must hold the whole run";

  // Both ends restarted twice (once without speaking): their counters hand out epochs 3
  // and 3, whose session tag is the old one's (1 + 1 and 3 + 3 are both 2 mod 4), so
  // only the MAC can tell the replayed frames from new ones.
  std::uint16_t skipped = 0;
  ASSERT_EQ(next_auth_epoch(auth_epoch_path(key, true, kNode), skipped), std::nullopt);
  ASSERT_EQ(next_auth_epoch(auth_epoch_path(key, false, kNode), skipped), std::nullopt);
  Pair second("rigauth1", key);
  ASSERT_EQ(second.planner->local_epoch(), 3);
  ASSERT_EQ(second.host->local_epoch(), 3);
  ASSERT_TRUE(second.come_up());
  ASSERT_EQ(test::run_while_pumping(second.loop, "canplayer -I " + dump_path), 0);
  second.loop.run_for(500'000);
  EXPECT_TRUE(second.host_rx.messages.empty()) << second.host_rx.messages.size() << " replayed commands delivered";
  EXPECT_TRUE(second.planner_rx.messages.empty());
  EXPECT_GE(errors(*second.host, FrameError::BadMac), 20u);  // the replayed ActionAssigns at least
  EXPECT_EQ(second.host->counters().peer_restarts, 0u);  // old heartbeats reset nothing
  EXPECT_EQ(second.planner->counters().peer_restarts, 0u);
  // And the new session works.
  ASSERT_TRUE(second.exchange(100, 3));
  ASSERT_EQ(second.host_rx.messages.size(), 3u);
  std::remove(dump_path.c_str());
}

// Different keys on the two ends: within one link timeout both have counted bad MACs and
// neither came up; nothing was delivered.
TEST(LinkAuthCan, DifferentKeysFailWithinTheHeartbeatTimeout) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigauth2"));
  SocketCanTransport pcan(SocketCanOptions{.interface = "rigauth2", .filters = {to_id_filter(kPlannerRxFilter)}});
  SocketCanTransport hcan(SocketCanOptions{.interface = "rigauth2", .filters = {to_id_filter(control_host_rx_filter(kNode))}});
  Collector prx, hrx;
  LinkConfig pc{.role = Role::Planner, .control_host_node = kNode, .local_epoch = 1};
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  pc.auth = AuthKey{};
  hc.auth = AuthKey{};
  hc.auth->bytes[0] = 1;
  LinkEndpoint planner(pcan, prx, pc), host(hcan, hrx, hc);
  EndpointLoop loop;
  loop.add(planner, pcan);
  loop.add(host, hcan);
  planner.send(ActionAssignMsg{.action_id = 1, .action = route::Action::GoAhead, .state = {1, 1, route::Dir::N}},
               monotonic_now_us());
  ASSERT_TRUE(loop.run_until([&] {
    return errors(planner, FrameError::BadMac) > 0 && errors(host, FrameError::BadMac) > 0;
  }, pc.link_timeout_us * 8));  // the VM is slow; on a plain kernel this is one heartbeat
  loop.run_for(pc.link_timeout_us);
  EXPECT_FALSE(planner.is_up());
  EXPECT_FALSE(host.is_up());
  EXPECT_TRUE(hrx.messages.empty());
}

}  // namespace
}  // namespace rig::link
