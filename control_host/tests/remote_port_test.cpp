// The hardware port across processes (port_wire.hpp): over Step, one round trip per tick,
// a lockstep run is the very run the executive makes on the simulator in-process — the
// same truth log, entry for entry — and so is a run over the single ops; a version 1
// client is still served.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include "control_host/tests/remote_rig.hpp"
#include "control_host/stream_port.hpp"
#include "hal/local_socket.hpp"

namespace rig::control {
namespace {

using route::Action;
using route::Dir;

// §3.1's first commands and back: line following, a decision point, turns, a line end.
const std::vector<Action> kActions = {Action::GoAhead, Action::TurnLeft, Action::GoAhead,
                                      Action::TurnAround, Action::GoAhead, Action::TurnRight};
constexpr route::State kStart{3, 3, Dir::S};

void expect_same_truth(const std::vector<sim::TruthEntry>& want, const std::vector<sim::TruthEntry>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    const sim::TruthEntry &a = want[i], &b = got[i];
    ASSERT_EQ(static_cast<int>(a.kind), static_cast<int>(b.kind)) << "entry " << i;
    ASSERT_EQ(a.t_s, b.t_s) << "entry " << i;
    ASSERT_EQ(a.pose.x_m, b.pose.x_m) << "entry " << i;
    ASSERT_EQ(a.pose.y_m, b.pose.y_m) << "entry " << i;
    ASSERT_EQ(a.pose.theta_rad, b.pose.theta_rad) << "entry " << i;
    ASSERT_EQ(a.action_id, b.action_id) << "entry " << i;
    ASSERT_EQ(a.ok, b.ok) << "entry " << i;
  }
}

std::vector<sim::TruthEntry> in_process_truth(std::uint64_t* ticks) {
  testing::Rig rig(kStart, kActions);
  rig.run();
  EXPECT_EQ(rig.outcomes().size(), kActions.size());
  for (const auto& o : rig.outcomes()) EXPECT_TRUE(o.report.ok) << "action " << o.id;
  *ticks = rig.exec->stats().ticks;
  return rig.sim->truth_log();
}

TEST(RemotePort, LockstepOverStepIsTheInProcessRunAtOneRoundTripPerTick) {
  std::uint64_t ticks = 0;
  const auto want = in_process_truth(&ticks);
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/true);
  testing::RemoteRig rig(robot.name, kStart, kActions);
  ASSERT_TRUE(rig.exec);
  EXPECT_TRUE(rig.port->lockstep());
  rig.exec->run(12'000);
  EXPECT_FALSE(rig.port->broken());
  EXPECT_EQ(rig.exec->stats().ticks, ticks);
  // One Step per tick, plus Hello and the clock read before the first tick.
  const RemotePortStats& st = rig.port->stats();
  EXPECT_EQ(st.steps, ticks);
  EXPECT_EQ(st.requests, ticks + 2);
  // The last tick ended the last action: its probe waits for a Step that will not come.
  rig.port->flush();
  robot.join();
  expect_same_truth(want, robot.sim->truth_log());
  EXPECT_EQ(robot.server->stats().bad_requests, 0u);
}

TEST(RemotePort, SingleOpsGiveTheSameLockstepRun) {
  std::uint64_t ticks = 0;
  const auto want = in_process_truth(&ticks);
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/false);
  testing::RemoteRig rig(robot.name, kStart, kActions);
  ASSERT_TRUE(rig.exec);
  EXPECT_FALSE(rig.port->lockstep());
  rig.exec->run(12'000);
  EXPECT_EQ(rig.port->stats().steps, 0u);
  EXPECT_GT(rig.port->stats().requests, 4 * ticks);  // wait, encoders, frame, wheels, clock
  robot.join();
  expect_same_truth(want, robot.sim->truth_log());
}

TEST(RemotePort, AVersionOneClientIsStillServed) {
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/true);
  sockaddr_un sa{};
  const socklen_t len = port_socket_address(robot.name, sa);
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&sa), len), 0);
  auto exchange = [&](PortOp op, std::uint32_t version, std::size_t bytes) {
    PortRequest req;
    req.op = op;
    req.version = version;
    EXPECT_EQ(::send(fd, &req, bytes, 0), static_cast<ssize_t>(bytes));
    PortReply reply;
    EXPECT_EQ(::recv(fd, &reply, sizeof reply, 0), static_cast<ssize_t>(sizeof reply));
    return reply;
  };
  const PortReply hello = exchange(PortOp::Hello, kPortWireVersionV1, kPortRequestBytesV1);
  EXPECT_EQ(hello.ok, 1);
  EXPECT_EQ(hello.version, kPortWireVersionV1);
  EXPECT_EQ(hello.request_size, kPortRequestBytesV1);
  EXPECT_EQ(hello.reply_size, sizeof(PortReply));
  EXPECT_EQ(exchange(PortOp::ReadEncoders, kPortWireVersionV1, kPortRequestBytesV1).ok, 1);
  // Step is version 2's; and a short request claiming version 2 is malformed.
  EXPECT_EQ(exchange(PortOp::Step, kPortWireVersionV1, kPortRequestBytesV1).ok, 0);
  EXPECT_EQ(exchange(PortOp::Now, kPortWireVersion, kPortRequestBytesV1).ok, 0);
  ::close(fd);
  robot.join();
  EXPECT_EQ(robot.server->stats().bad_requests, 2u);
}

// A source as slow as a planner over a link: it hands out one action at a time, and only
// after it was asked `delay` times since the last one ended (as a reply takes some wall
// time to come back).
class SlowSource final : public ActionSource {
 public:
  SlowSource(OfflineActionSource& inner, int delay) : inner_(inner), delay_(delay) {}
  std::size_t request_actions(std::span<ActionItem> out) override {
    if (busy_ || out.empty() || ++asked_ <= delay_) return 0;
    busy_ = inner_.request_actions(out.first(1)) == 1;
    asked_ = 0;
    return busy_ ? 1 : 0;
  }
  void on_action_started(std::uint16_t id) override { inner_.on_action_started(id); }
  void on_action_finished(std::uint16_t id, const route::ExecReport& r) override {
    busy_ = false;
    inner_.on_action_finished(id, r);
  }
  bool exhausted() const override { return inner_.exhausted(); }

 private:
  OfflineActionSource& inner_;
  int delay_;
  int asked_ = 0;
  bool busy_ = false;
};

// The control host's LinkService in lockstep, reduced to its rule: hold the clock while
// the executive is idle.
class HoldWhenIdle final : public Executive::BetweenTicks {
 public:
  HoldWhenIdle(const Executive& exec, bool hold) : exec_(exec), hold_(hold) {}
  bool between_ticks() override { return true; }
  bool hold_clock() override { return hold_ && exec_.idle(); }

 private:
  const Executive& exec_;
  bool hold_;
};

std::vector<sim::TruthEntry> slow_source_truth(int delay, bool hold) {
  testing::Rig rig(kStart, kActions);
  SlowSource slow(*rig.source, delay);
  Executive exec(*rig.port, slow, std::span(rig.frame.get(), kMaxFrameBytes), {});
  exec.set_present_state(kStart);
  HoldWhenIdle owner(exec, hold);
  exec.run(12'000, &owner);
  EXPECT_EQ(rig.outcomes().size(), kActions.size());
  return rig.sim->truth_log();
}

TEST(LockstepHold, HoldingTheClockWhileIdleMakesTheRunIndependentOfTheSourcesSpeed) {
  const auto quick = slow_source_truth(0, true);
  expect_same_truth(quick, slow_source_truth(3, true));
  expect_same_truth(quick, slow_source_truth(40, true));
  // Without the hold the robot stands through the waits and its noise draws move on.
  const auto unheld = slow_source_truth(40, false);
  EXPECT_GT(unheld.size(), quick.size());
}

// The firmware's side of the line (control_host/stream_port.hpp): a stream socket to the
// robot's serial address, as QEMU connects the image's robot UART to it.
class SerialLine final : public util::ByteStream, public StreamHardwarePort::Waiter {
 public:
  explicit SerialLine(const std::string& robot) {
    sockaddr_un sa{};
    const socklen_t len = port_serial_socket_address(robot, sa);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    EXPECT_EQ(::connect(fd_, reinterpret_cast<const sockaddr*>(&sa), len), 0) << std::strerror(errno);
  }
  ~SerialLine() override { ::close(fd_); }
  std::size_t read(std::span<char> out) override {
    const ssize_t n = ::recv(fd_, out.data(), out.size(), 0);
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  void write(std::string_view bytes) override {
    // A stream socket to a local reader: the bytes go out whole or the test fails.
    EXPECT_EQ(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size()));
  }
  void serve() override { ++serves; }
  // Waits for the robot's bytes; gives up after 10 s without any (the robot is gone).
  bool idle() override {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 10'000) == 1) return (p.revents & POLLIN) != 0;
    return false;
  }
  void close_now() { ::shutdown(fd_, SHUT_RDWR); }
  // The robot hung up: within 10 s the socket reads end-of-file, or ECONNRESET when it
  // closed with bytes of ours unread (Linux's Unix sockets say so).
  bool hung_up() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 10'000) != 1) return false;
    char c;
    const ssize_t n = ::recv(fd_, &c, 1, 0);
    return n == 0 || (n < 0 && errno == ECONNRESET);
  }
  int serves = 0;

 private:
  int fd_ = -1;
};

TEST(StreamPort, LockstepOverTheSerialLineIsTheInProcessRun) {
  std::uint64_t ticks = 0;
  const auto want = in_process_truth(&ticks);
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/true);
  SerialLine line(robot.name);
  StreamHardwarePort port(line, line);
  ASSERT_TRUE(port.connect());
  EXPECT_TRUE(port.lockstep());
  auto frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  port.bind_frame_buffer(std::span(frame.get(), kMaxFrameBytes));
  std::string error;
  const route::RouteMap map = testing::etl_map();
  auto source = OfflineActionSource::build(map, kStart, kActions, &error);
  ASSERT_TRUE(source) << error;
  Executive exec(port, *source, std::span(frame.get(), kMaxFrameBytes), {});
  ASSERT_TRUE(exec.ready()) << exec.config_error();
  exec.set_present_state(kStart);
  exec.run(12'000);
  EXPECT_FALSE(port.broken());
  EXPECT_EQ(exec.stats().ticks, ticks);
  EXPECT_EQ(port.stats().steps, ticks);
  EXPECT_GT(line.serves, 0);  // the Steps' waits let the owner serve its link
  port.flush();
  robot.join();
  expect_same_truth(want, robot.sim->truth_log());
  EXPECT_EQ(robot.server->stats().bad_requests, 0u);
}

// The battery-backed RAM: zero at first, then what was written, across a new connection
// (a restarted firmware); a control host over the datagram socket sees the same RAM.
TEST(StreamPort, NvRamKeepsItsBytesAcrossConnections) {
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/true);
  std::array<std::uint8_t, kPortNvBytes> bytes{};
  {
    SerialLine line(robot.name);
    StreamHardwarePort port(line, line);
    ASSERT_TRUE(port.connect());
    bytes.fill(0xEE);
    ASSERT_TRUE(port.nv_read(bytes));
    EXPECT_EQ(bytes, (std::array<std::uint8_t, kPortNvBytes>{}));
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);
    ASSERT_TRUE(port.nv_write(0, bytes));
    // A part, at an offset: only those bytes change; past the end is refused unsent.
    const std::array<std::uint8_t, 3> part = {9, 8, 7};
    ASSERT_TRUE(port.nv_write(100, part));
    std::copy(part.begin(), part.end(), bytes.begin() + 100);
    EXPECT_FALSE(port.nv_write(kPortNvBytes - 2, part));
    EXPECT_FALSE(port.broken());
    line.close_now();
  }
  SerialLine again(robot.name);
  StreamHardwarePort port(again, again);
  ASSERT_TRUE(port.connect());
  std::array<std::uint8_t, kPortNvBytes> read_back{};
  ASSERT_TRUE(port.nv_read(read_back));
  EXPECT_EQ(read_back, bytes);
  again.close_now();
  testing::RemoteRig linux_host(robot.name, kStart, kActions);
  ASSERT_TRUE(linux_host.port);
  std::array<std::uint8_t, kPortNvBytes> over_datagrams{};
  ASSERT_TRUE(linux_host.port->nv_read(over_datagrams));
  EXPECT_EQ(over_datagrams, bytes);
  robot.join();
  EXPECT_EQ(robot.server->stats().nv_writes, 2u);
  EXPECT_EQ(robot.server->stats().bad_requests, 0u);
}

// A line out of step (bytes that are no frame) is dropped by the robot, not guessed at.
TEST(StreamPort, ABadFrameDropsTheConnection) {
  testing::RobotThread robot(kStart, {}, /*tell_lockstep=*/true);
  SerialLine line(robot.name);
  line.write("XXXXXXXXXXXXXXXXXXXXXXXXX");
  EXPECT_TRUE(line.hung_up());
  robot.join();
  EXPECT_EQ(robot.server->stats().bad_requests, 1u);
}

}  // namespace
}  // namespace rig::control
