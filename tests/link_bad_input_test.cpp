// Malformed and hostile frames injected with can-utils into a live session on a private vcan (rigbad0)
// (label can). cansend and canplayer inject one frame of each kind — unknown type, wrong
// length, bad CRC, out-of-window sequence, another node's id, wrong direction, reserved
// node, stale session tag — and cangen floods bad-CRC frames at full rate. The control
// host endpoint must stay up, count each kind exactly, deliver only the planner's real
// messages (all of them, in order, unchanged), and its own candump log, decoded by
// tools/candecode, must show the malformed frames as MALFORMED with the reason.
#include <gtest/gtest.h>

#include <cstdio>

#include "link/messages.hpp"
#include "link/session.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 3;
constexpr int kFlood = 10000;  // bad-CRC frames from cangen -g 0

struct Collector final : LinkListener {
  std::vector<AppMessage> messages;
  int link_events_after_up = 0;
  bool up = false;
  void on_message(const AppMessage& m) override { messages.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {
    ADD_FAILURE() << "no large message was sent, yet one was delivered";
  }
  // The endpoint's log of what it dropped and why (LinkListener::on_frame_dropped).
  std::array<std::uint64_t, kFrameErrorCount> dropped_logged{};
  void on_frame_dropped(const CanFrame&, FrameError why) override {
    ++dropped_logged[static_cast<std::size_t>(why)];
  }
  void on_link_event(const LinkEvent& e) override {
    if (up) ++link_events_after_up;
    if (e.kind == LinkEvent::Kind::LinkUp) up = true;
  }
};

std::uint64_t errors(const LinkEndpoint& ep, FrameError e) {
  return ep.counters().frame_errors[static_cast<std::size_t>(e)];
}

CanFrame reseal(CanFrame f) {
  f.data[f.len - 1] = frame_crc8(f);
  return f;
}

TEST(LinkBadInput, EndpointCountsEachKindStaysUpAndDeliversNothingCorrupted) {
  RIG_REQUIRE_CAN("vcan0");
  // A private vcan, so the flood cannot disturb other `can` tests running beside this one.
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigbad0"));
  const std::string record_path = test::scratch_path("rig-bad-input.log");
  std::FILE* record_file = std::fopen(record_path.c_str(), "w");
  ASSERT_NE(record_file, nullptr);

  SocketCanTransport planner_can(SocketCanOptions{
      .interface = "rigbad0", .filters = {to_id_filter(kPlannerRxFilter)}});
  // The whole rig range (not just node 3's Down frames), so that another node's frames
  // reach the session and are counted rather than filtered out in the kernel.
  SocketCanTransport host_can(SocketCanOptions{
      .interface = "rigbad0", .filters = {to_id_filter(kRigRxFilter)},
      .receive_buffer_bytes = 1 << 20});
  CandumpRecorder recorder(record_file, "rigbad0");
  RecordingTransport host_recorded(host_can, recorder);

  Collector planner_rx, host_rx;
  LinkConfig pc{.role = Role::Planner, .control_host_node = kNode, .local_epoch = 1000,
                .link_timeout_us = 5'000'000};  // generous: the VM is slow under a flood
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  hc.local_epoch = 2000;
  LinkEndpoint planner(planner_can, planner_rx, pc);
  LinkEndpoint host(host_recorded, host_rx, hc);
  EndpointLoop loop;
  loop.add(planner, planner_can);
  loop.add(host, host_recorded);
  ASSERT_TRUE(loop.run_until([&] { return planner.is_up() && host.is_up(); }, 30'000'000));

  std::vector<AppMessage> sent;
  auto send_actions = [&](int first, int count) {
    for (int i = first; i < first + count; ++i) {
      const ActionAssignMsg m{.action_id = static_cast<ActionId>(i),
                              .action = route::Action::TurnLeft,
                              .state = {i, 7, route::Dir::S}};
      ASSERT_EQ(planner.send(m, monotonic_now_us()), SendStatus::Accepted);
      sent.push_back(m);
    }
    ASSERT_TRUE(loop.run_until(
        [&] { return host_rx.messages.size() == sent.size() && planner.tx_free_slots() == kTxWindow; },
        30'000'000));
  };
  send_actions(0, 5);  // the host now expects seq 5

  // --- the malformed frames --------------------------------------------------------------
  const std::uint8_t tag = session_tag(planner.local_epoch(), host.local_epoch());
  auto assign = [&](std::uint8_t seq, std::uint8_t node = kNode, std::uint8_t t = 0xFF) {
    CanFrame f;
    const ActionAssignMsg m{.action_id = 999, .action = route::Action::GoAhead, .state = {9, 9, route::Dir::N}};
    EXPECT_EQ(encode_app(m, Direction::Down, node, SeqHeader{t == 0xFF ? tag : t, seq}, f),
              EncodeError::None);
    return f;
  };
  CanFrame unknown_type;
  unknown_type.id = (0x05u << 5) | kNode;  // code 5: a free slot in the type table
  unknown_type.len = 8;
  unknown_type = reseal(unknown_type);
  CanFrame wrong_length = assign(5);
  wrong_length.len = 7;
  wrong_length = reseal(wrong_length);
  CanFrame bad_crc = assign(5);
  bad_crc.data[7] ^= 0xA5;
  const CanFrame out_of_window = assign((5 + 24) % kSeqModulus);
  const CanFrame other_node = assign(5, 5);
  CanFrame wrong_direction = assign(5);
  wrong_direction.id = make_can_id(MsgType::ActionAssign, Direction::Up, kNode);
  wrong_direction = reseal(wrong_direction);
  CanFrame reserved_node = assign(5);
  reserved_node.id = make_can_id(MsgType::ActionAssign, Direction::Down, 0);
  reserved_node = reseal(reserved_node);
  const CanFrame stale = assign(5, kNode, static_cast<std::uint8_t>((tag + 1) & 3));
  CanFrame flood_frame = assign(5);
  flood_frame.data[7] ^= 0x3C;  // bad CRC, different from bad_crc's

  const LinkCounters before = host.counters();
  const auto logged_before = host_rx.dropped_logged;
  const std::uint64_t dropped_before = host_can.counters().dropped_by_kernel;

  // cansend: one frame each.
  for (const CanFrame& f : {unknown_type, wrong_length, bad_crc}) {
    ASSERT_EQ(test::run_while_pumping(loop, "cansend rigbad0 " + test::cansend_arg(f)), 0);
  }
  // canplayer: the rest, from a candump log written with the rig's own writer.
  const std::string play_path = test::scratch_path("rig-bad-input-play.log");
  {
    std::FILE* play = std::fopen(play_path.c_str(), "w");
    ASSERT_NE(play, nullptr);
    CandumpRecorder player_log(play, "rigbad0", /*write_direction=*/false);
    std::uint64_t ts = 1'700'000'000'000'000;
    for (CanFrame f : {out_of_window, other_node, wrong_direction, reserved_node, stale}) {
      f.timestamp_us = ts += 1000;
      player_log.record(f, FrameDirection::Sent);
    }
    std::fclose(play);
  }
  ASSERT_EQ(test::run_while_pumping(loop, "canplayer -t -I " + play_path), 0);
  std::remove(play_path.c_str());
  // cangen: a flood of bad-CRC ActionAssign frames at full rate.
  std::string hex = test::cansend_arg(flood_frame).substr(4);
  ASSERT_EQ(test::run_while_pumping(loop, "cangen rigbad0 -g 0 -I 103 -L 8 -D " + hex + " -n " +
                                              std::to_string(kFlood)),
            0);
  loop.run_for(1'000'000);  // drain what is queued

  const LinkCounters& after = host.counters();
  auto delta = [&](FrameError e) {
    return after.frame_errors[static_cast<std::size_t>(e)] - before.frame_errors[static_cast<std::size_t>(e)];
  };
  for (std::size_t i = 1; i < kFrameErrorCount; ++i) {
    EXPECT_EQ(host_rx.dropped_logged[i] - logged_before[i], delta(static_cast<FrameError>(i)))
        << "logged vs counted drops: " << frame_error_name(static_cast<FrameError>(i));
  }
  EXPECT_EQ(delta(FrameError::UnknownType), 1u);
  EXPECT_EQ(delta(FrameError::WrongLength), 1u);
  EXPECT_EQ(delta(FrameError::OutOfWindow), 1u);
  EXPECT_EQ(delta(FrameError::NotForMe), 1u);
  EXPECT_EQ(delta(FrameError::WrongDirection), 1u);
  EXPECT_EQ(delta(FrameError::ReservedNode), 1u);
  EXPECT_EQ(delta(FrameError::StaleSession), 1u);
  // Every flood frame was either counted as bad CRC or dropped by the kernel because the
  // socket's receive buffer was full (SO_RXQ_OVFL) — never accepted.
  const std::uint64_t flood_counted = delta(FrameError::BadCrc) - 1;
  const std::uint64_t kernel_dropped = host_can.counters().dropped_by_kernel - dropped_before;
  std::printf("flood of %d: %llu counted bad-crc, %llu dropped by the kernel (receive buffer)\n",
              kFlood, static_cast<unsigned long long>(flood_counted),
              static_cast<unsigned long long>(kernel_dropped));
  EXPECT_GT(flood_counted, 0u);
  EXPECT_LE(flood_counted, static_cast<std::uint64_t>(kFlood));
  EXPECT_GE(flood_counted + kernel_dropped, static_cast<std::uint64_t>(kFlood))
      << "counted " << flood_counted << ", kernel dropped " << kernel_dropped;
  EXPECT_EQ(errors(host, FrameError::BadField), before.frame_errors[static_cast<std::size_t>(FrameError::BadField)]);

  // Still up, and the real stream goes on where it was.
  EXPECT_TRUE(host.is_up());
  EXPECT_EQ(host_rx.link_events_after_up, 0) << "the session went down or reset";
  send_actions(5, 5);
  EXPECT_EQ(host_rx.messages, sent) << "delivered messages differ from the ones sent";
  EXPECT_EQ(host.counters().messages_delivered, sent.size());

  // The host's own log, decoded, names each malformed frame.
  recorder.flush();
  std::fclose(record_file);
  int status = 0;
  std::string decoded;
  {
    std::FILE* p = ::popen((std::string(RIG_CANDECODE) + " " + record_path).c_str(), "r");
    ASSERT_NE(p, nullptr);
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) decoded += buf;
    status = ::pclose(p);
  }
  std::remove(record_path.c_str());
  EXPECT_EQ(status, 0) << "candecode could not read the recorder's log";
  for (const char* what : {"MALFORMED unknown-type", "MALFORMED wrong-length", "MALFORMED bad-crc",
                           "MALFORMED wrong-direction", "MALFORMED reserved-node"}) {
    EXPECT_NE(decoded.find(what), std::string::npos) << what << " missing from candecode output";
  }
  EXPECT_NE(decoded.find("down n5 action-assign"), std::string::npos) << "other node's frame";
}

}  // namespace
}  // namespace rig::link
