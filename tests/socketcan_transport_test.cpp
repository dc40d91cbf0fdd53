// SocketCanTransport on real SocketCAN (label can): vcan0 exchange, kernel filters,
// kernel timestamps, error frames, own-frame echo, missing and down interfaces, and
// ENOBUFS back-off without losing an accepted frame.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <chrono>
#include <thread>

#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

using test::kReceiveTimeout_ms;

CanFrame data_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes,
                    bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  for (std::uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

// Receives one frame, waiting up to the generous timeout.
bool receive_within(SocketCanTransport& t, CanFrame& out, int timeout_ms = kReceiveTimeout_ms) {
  if (t.receive(out)) return true;
  return t.wait_readable(timeout_ms) && t.receive(out);
}

TEST(SocketCanTransport, MissingInterfaceIsAClearError) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport t("rignosuch0");
  EXPECT_FALSE(t.is_open()) << "opened an interface that does not exist";
  const std::string what = t.open_error();
  EXPECT_NE(what.find("rignosuch0"), std::string::npos) << what;
  EXPECT_NE(what.find("not found"), std::string::npos) << what;
  EXPECT_NE(what.find("No such device"), std::string::npos) << what;
  // A transport that did not open refuses to send, with the same reason, and hears nothing.
  CanFrame f;
  EXPECT_EQ(t.send(f), SendResult::Failed);
  EXPECT_EQ(t.last_error(), what);
  EXPECT_FALSE(t.receive(f));
  for (const char* bad : {"", "a-name-of-sixteen"}) {
    SocketCanTransport b(bad);
    EXPECT_FALSE(b.is_open()) << "'" << bad << "'";
    EXPECT_NE(b.open_error().find("empty or longer than 15"), std::string::npos) << b.open_error();
  }
}

// Each test's receivers filter on that test's own ids, so the tests may run in parallel
// on the shared vcan0 (ctest -j) without seeing each other's frames.
TEST(SocketCanTransport, TwoSocketsOnVcan0ExchangeFramesWithKernelTimestamps) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport a("vcan0");
  SocketCanTransport b(SocketCanOptions{
      .interface = "vcan0",
      .filters = {{0x623, 0x7FF, false}, {0x1ABCDEF0, 0x1FFFFFFF, true}, {0x7FE, 0x7FF, false}}});
  ASSERT_GE(a.fd(), 0);
  CanFrame none;
  EXPECT_FALSE(b.receive(none));  // non-blocking: nothing there, returns at once

  const std::uint64_t before_us = realtime_now_us();
  ASSERT_EQ(a.send(data_frame(0x623, {0xDE, 0xAD, 0xBE, 0xEF})), SendResult::Sent);
  CanFrame ext = data_frame(0x1ABCDEF0, {1, 2, 3, 4, 5, 6, 7, 8}, true);
  ASSERT_EQ(a.send(ext), SendResult::Sent);
  CanFrame rtr;
  rtr.id = 0x7FE;
  rtr.remote = true;
  rtr.len = 2;
  ASSERT_EQ(a.send(rtr), SendResult::Sent);

  CanFrame got;
  ASSERT_TRUE(receive_within(b, got));
  const std::uint64_t after_us = realtime_now_us();
  EXPECT_EQ(got.id, 0x623u);
  EXPECT_FALSE(got.extended);
  EXPECT_FALSE(got.error);
  ASSERT_EQ(got.len, 4);
  EXPECT_EQ(got.data[0], 0xDE);
  EXPECT_EQ(got.data[3], 0xEF);
  // The kernel stamps the frame (CLOCK_REALTIME) between our send and our receive.
  EXPECT_GE(got.timestamp_us, before_us);
  EXPECT_LE(got.timestamp_us, after_us);

  ASSERT_TRUE(receive_within(b, got));
  EXPECT_TRUE(got.extended);
  EXPECT_EQ(got.id, 0x1ABCDEF0u);
  EXPECT_EQ(got.len, 8);
  EXPECT_EQ(got.data[7], 8);
  EXPECT_NE(got.timestamp_us, 0u);

  ASSERT_TRUE(receive_within(b, got));
  EXPECT_TRUE(got.remote);
  EXPECT_EQ(got.id, 0x7FEu);
  EXPECT_EQ(got.len, 2);

  EXPECT_EQ(a.counters().frames_sent, 3u);
  EXPECT_EQ(b.counters().frames_received, 3u);
  // Without CAN_RAW_RECV_OWN_MSGS the sender does not see its own frames.
  EXPECT_FALSE(a.receive(got));
}

TEST(SocketCanTransport, OwnFramesOnlyWhenAsked) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport a(SocketCanOptions{
      .interface = "vcan0", .filters = {{0x42, 0x7FF, false}}, .receive_own_frames = true});
  ASSERT_EQ(a.send(data_frame(0x42, {7})), SendResult::Sent);
  CanFrame got;
  ASSERT_TRUE(receive_within(a, got));
  EXPECT_EQ(got.id, 0x42u);
}

TEST(SocketCanTransport, KernelFiltersKeepForeignIdsOut) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport sender("vcan0");
  // Accept 0x100..0x1FF (11-bit) only.
  SocketCanTransport filtered(SocketCanOptions{.interface = "vcan0",
                                               .filters = {IdFilter{.id = 0x100, .mask = 0x700}},
                                               .receive_error_frames = false});
  const std::uint32_t sent_ids[] = {0x0FF, 0x1FF, 0x200, 0x150, 0x7FD};
  for (std::uint32_t id : sent_ids) ASSERT_EQ(sender.send(data_frame(id, {1})), SendResult::Sent);
  // Same low bits, but 29-bit: an 11-bit filter must not match it.
  ASSERT_EQ(sender.send(data_frame(0x150, {2}, true)), SendResult::Sent);
  // The sentinel: frames on vcan0 arrive in order, so anything the filter let through
  // by mistake would show up before it.
  ASSERT_EQ(sender.send(data_frame(0x1EE, {3})), SendResult::Sent);

  std::vector<std::uint32_t> got_ids;
  CanFrame got;
  while (got_ids.size() < 8 && receive_within(filtered, got)) {
    EXPECT_FALSE(got.extended) << std::hex << got.id;
    got_ids.push_back(got.id);
    if (got.id == 0x1EE) break;
  }
  EXPECT_EQ(got_ids, (std::vector<std::uint32_t>{0x1FF, 0x150, 0x1EE}));
}

TEST(SocketCanTransport, ErrorFramesAreSurfacedUnlessDisabled) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport injector("vcan0");
  SocketCanTransport listener(
      SocketCanOptions{.interface = "vcan0", .filters = {{0x321, 0x7FF, false}}});
  SocketCanTransport deaf(SocketCanOptions{.interface = "vcan0",
                                           .filters = {{0x321, 0x7FF, false}},
                                           .receive_error_frames = false});
  // A CAN_ERR_BUSERROR frame as a controller would report it; on vcan a raw socket may
  // inject it, and the kernel routes it by the error mask.
  CanFrame err = data_frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0});
  err.error = true;
  ASSERT_EQ(injector.send(err), SendResult::Sent);
  ASSERT_EQ(injector.send(data_frame(0x321, {9})), SendResult::Sent);

  CanFrame got;
  ASSERT_TRUE(receive_within(listener, got));
  EXPECT_TRUE(got.error);
  EXPECT_EQ(got.id, 0x080u);
  EXPECT_EQ(listener.counters().error_frames_received, 1u);
  ASSERT_TRUE(receive_within(listener, got));
  EXPECT_FALSE(got.error);
  EXPECT_EQ(got.id, 0x321u);

  ASSERT_TRUE(receive_within(deaf, got));
  EXPECT_FALSE(got.error);  // the error frame never reached it
  EXPECT_EQ(got.id, 0x321u);
  EXPECT_EQ(deaf.counters().error_frames_received, 0u);
}

TEST(SocketCanTransport, ErrorFramesAreCountedByClassAndDescribed) {
  RIG_REQUIRE_CAN("vcan0");
  SocketCanTransport injector("vcan0");
  SocketCanTransport listener(
      SocketCanOptions{.interface = "vcan0", .filters = {{0x7FE, 0x7FF, false}}});
  // As a controller reports them (linux/can/error.h): bus-off, then restarted; a receive
  // FIFO overflow (controller class, data[1]); a bus error with no acknowledgement.
  CanFrame bus_off = data_frame(CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
  CanFrame restarted = data_frame(CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
  CanFrame overflow = data_frame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_OVERFLOW, 0, 0, 0, 0, 0, 0});
  CanFrame no_ack = data_frame(CAN_ERR_ACK | CAN_ERR_BUSERROR, {0, 0, 0, 0, 0, 0, 0, 0});
  for (CanFrame* f : {&bus_off, &restarted, &overflow, &no_ack}) {
    f->error = true;
    ASSERT_EQ(injector.send(*f), SendResult::Sent);
  }
  CanFrame got;
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(receive_within(listener, got)) << "error frame " << i;
  const SocketCanCounters& c = listener.counters();
  EXPECT_EQ(c.error_frames_received, 4u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::BusOff)], 1u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::Restarted)], 1u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::Controller)], 1u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::NoAck)], 1u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::BusError)], 1u);
  EXPECT_EQ(c.error_classes[static_cast<int>(CanErrorClass::TxTimeout)], 0u);
  EXPECT_EQ(c.controller_rx_overflows, 1u);
  const std::string text = describe_socketcan_counters(c);
  EXPECT_NE(text.find("error-frames=4 (controller=1 no-ack=1 bus-off=1 bus-error=1 restarted=1)"),
            std::string::npos) << text;
  EXPECT_NE(text.find("controller-rx-overflows=1"), std::string::npos) << text;
}

TEST(SocketCanTransport, SendOnADownInterfaceFailsWithTheReason) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigdown0", /*up=*/false));
  SocketCanTransport t("rigdown0");
  EXPECT_EQ(t.send(data_frame(0x1, {1})), SendResult::Failed);
  EXPECT_NE(t.last_error().find("rigdown0"), std::string::npos) << t.last_error();
  EXPECT_NE(t.last_error().find("Network is down"), std::string::npos) << t.last_error();
  EXPECT_EQ(t.counters().send_failed, 1u);
}

// netem with a 4-frame queue and a 1 s delay fills at once: the kernel answers ENOBUFS,
// which is WouldBlock. The sender keeps each refused frame and retries it; the receiver
// must get every frame exactly once, in order (the CAN core loops a frame back to local
// sockets only when the driver queue took it).
TEST(SocketCanTransport, QueueFullIsWouldBlockAndRetryLosesNothing) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigfull0"));
  ASSERT_EQ(test::sh("tc qdisc add dev rigfull0 root netem delay 300ms limit 4"), 0);
  SocketCanTransport sender("rigfull0");
  SocketCanTransport receiver(SocketCanOptions{.interface = "rigfull0",
                                               .receive_buffer_bytes = 1 << 20});
  constexpr int kFrames = 24;
  int would_block = 0;
  for (int i = 0; i < kFrames; ++i) {
    const CanFrame f = data_frame(0x300, {static_cast<std::uint8_t>(i)});
    for (int attempt = 0;; ++attempt) {
      const SendResult r = sender.send(f);
      if (r == SendResult::Sent) break;
      ASSERT_EQ(r, SendResult::WouldBlock) << sender.last_error();
      ++would_block;
      ASSERT_LT(attempt, 1000) << "queue never drained";
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  EXPECT_GT(would_block, 0) << "the 4-frame netem queue should have refused some frames";
  EXPECT_EQ(sender.counters().send_would_block, static_cast<std::uint64_t>(would_block));
  EXPECT_EQ(sender.counters().frames_sent, static_cast<std::uint64_t>(kFrames));

  CanFrame got;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(receive_within(receiver, got)) << "frame " << i << " missing";
    EXPECT_EQ(got.data[0], i);
  }
  EXPECT_FALSE(receiver.wait_readable(500) && receiver.receive(got)) << "duplicate frame";
}

}  // namespace
}  // namespace rig::link
