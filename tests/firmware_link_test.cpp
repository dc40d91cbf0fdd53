// The firmware control host on the CAN channel (issue 27, PROTOCOL.md §16): the image
// (control_host/firmware, built for the LM3S6965 by the unit test mcu_image_build) runs in
// qemu-system-arm with its console on a pipe and its CAN serial line (UART1) on a pty;
// can-utils' slcand and the kernel's slcan driver make that line the SocketCAN interface
// slcanfw; the planner's LinkEndpoint on it hands out action ids as DEQ_E does and takes
// the firmware's reports (link_check.hpp answers each at once). Checked: the session comes
// up through the kernel driver, every id reported exactly once and in order, clean and
// under netem loss and delay, and the firmware's own LINK line agrees.
// Needs root, the slcan module, can-utils and QEMU: label can. Waits are keyed to what the
// image prints, the interface appearing and the reports, each capped.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "link/endpoint_loop.hpp"
#include "link/session.hpp"
#include "link/socketcan_transport.hpp"
#include "tests/can_test_support.hpp"

namespace rig {
namespace {

constexpr const char* kIface = "slcanfw";
constexpr std::uint64_t kCap_us = 120'000'000;  // [us] the longest any wait here may take
constexpr std::uint16_t kActions = 60;          // ids handed out in a run

// qemu-system-arm with the image: console on pipes, UART1 on a pty whose path QEMU names.
class FirmwareImage {
 public:
  FirmwareImage() {
    int in[2], out[2], err[2];
    if (::pipe(in) != 0 || ::pipe(out) != 0 || ::pipe(err) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(in[0], 0);
      ::dup2(out[1], 1);
      ::dup2(err[1], 2);
      // -icount: the image's clock counts its instructions (128 ns each), so a host that
      // stalls the emulator does not look like a hang to its watchdog; sleep=on (the
      // default): while the image waits for an interrupt its clock follows the host's, as
      // the planner's on the other end of the link does.
      ::execlp("qemu-system-arm", "qemu-system-arm", "-M", "lm3s6965evb", "-display", "none",
               "-monitor", "none", "-serial", "stdio", "-serial", "pty", "-icount", "shift=7",
               "-kernel", RIG_FIRMWARE_ELF, nullptr);
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    ::close(err[1]);
    console_in_ = in[1];
    console_out_ = out[0];
    qemu_err_ = err[0];
    ::fcntl(console_out_, F_SETFL, O_NONBLOCK);
    ::fcntl(qemu_err_, F_SETFL, O_NONBLOCK);
  }
  ~FirmwareImage() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  // Reads the console and QEMU's messages; true once a console line matches `pattern`
  // (that line in `line`).
  bool wait_for(const std::regex& pattern, std::uint64_t until_us, std::string& line) {
    while (link::monotonic_now_us() < until_us) {
      if (take_line(pattern, line)) return true;
      pollfd p[2] = {{console_out_, POLLIN, 0}, {qemu_err_, POLLIN, 0}};
      ::poll(p, 2, 20);
      read_into(console_out_, console_);
      read_into(qemu_err_, qemu_said_);
    }
    return take_line(pattern, line);
  }
  // "/dev/pts/N" of UART1, from QEMU's "char device redirected to ... (label serial1)"
  // (QEMU 7.2 prints it on its stdout, which is also the console's).
  std::string pty_path(std::uint64_t until_us) {
    static const std::regex kRedirect("char device redirected to (/dev/pts/[0-9]+) \\(label serial1\\)");
    while (link::monotonic_now_us() < until_us) {
      std::smatch m;
      if (std::regex_search(console_, m, kRedirect)) return m[1];
      pollfd p[2] = {{console_out_, POLLIN, 0}, {qemu_err_, POLLIN, 0}};
      ::poll(p, 2, 20);
      read_into(console_out_, console_);
      read_into(qemu_err_, qemu_said_);
    }
    return "";
  }
  void send(char c) { (void)!::write(console_in_, &c, 1); }
  const std::string& console() const { return console_; }
  const std::string& qemu_said() const { return qemu_said_; }

 private:
  static void read_into(int fd, std::string& s) {
    char buf[1024];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) s.append(buf, static_cast<std::size_t>(n));
  }
  bool take_line(const std::regex& pattern, std::string& line) {
    for (std::size_t end; (end = console_.find('\n', scanned_)) != std::string::npos;) {
      std::string l = console_.substr(scanned_, end - scanned_);
      scanned_ = end + 1;
      if (!l.empty() && l.back() == '\r') l.pop_back();
      if (std::regex_search(l, pattern)) {
        line = l;
        return true;
      }
    }
    return false;
  }
  pid_t pid_ = -1;
  int console_in_ = -1, console_out_ = -1, qemu_err_ = -1;
  std::string console_, qemu_said_;
  std::size_t scanned_ = 0;
};

// The planner's end: hands out ids 0..kActions-1 as the firmware asks, collects reports.
class Planner final : public link::LinkListener {
 public:
  void attach(link::LinkEndpoint& e) { endpoint_ = &e; }
  void on_message(const link::AppMessage& m) override {
    if (const auto* r = std::get_if<link::ActionRequestMsg>(&m)) owed_ += r->want;
    if (const auto* r = std::get_if<link::ExecReportMsg>(&m)) reports.push_back(r->action_id);
  }
  void on_large_message(link::LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const link::LinkEvent& e) override {
    if (e.kind == link::LinkEvent::Kind::LinkUp) ++link_ups;
  }
  void pump(std::uint64_t now) {
    while (owed_ > 0 && next_ < kActions) {
      link::ActionAssignMsg a;
      a.action_id = next_;
      a.action = route::Action::GoAhead;
      a.state = {static_cast<std::uint16_t>(3 + next_ % 7), 9, route::Dir::E};
      if (endpoint_->send(a, now) != link::SendStatus::Accepted) return;
      ++next_;
      --owed_;
    }
  }
  std::vector<std::uint16_t> reports;
  int link_ups = 0;

 private:
  link::LinkEndpoint* endpoint_ = nullptr;
  std::uint32_t owed_ = 0;
  std::uint16_t next_ = 0;
};

// The console's BOOT, DONE and LINK lines (the bench's are long and many).
std::string status_lines(const std::string& console) {
  std::string out;
  std::size_t begin = 0;
  for (std::size_t end; (end = console.find('\n', begin)) != std::string::npos; begin = end + 1) {
    const std::string line = console.substr(begin, end - begin);
    if (line.rfind("BOOT", 0) == 0 || line.rfind("DONE", 0) == 0 || line.rfind("LINK", 0) == 0 ||
        line.rfind("TIMING", 0) == 0)
      out += line + "\n";
  }
  return out;
}

struct LinkRun {
  std::vector<std::uint16_t> reports;
  std::string link_line;  // the firmware's LINK line at the end
  std::uint64_t retransmitted = 0;
  std::string planner_counters;
};

LinkRun run(const std::string& netem) {
  LinkRun out;
  EXPECT_TRUE(std::filesystem::exists(RIG_FIRMWARE_ELF))
      << RIG_FIRMWARE_ELF << " missing: the unit test mcu_image_build builds it";
  if (!std::filesystem::exists(RIG_FIRMWARE_ELF)) return out;
  FirmwareImage image;
  const std::uint64_t end = link::monotonic_now_us() + kCap_us;
  const std::string pty = image.pty_path(end);
  EXPECT_FALSE(pty.empty()) << "QEMU named no pty for UART1: " << image.console() << image.qemu_said();
  if (pty.empty()) return out;
  std::string line;
  EXPECT_TRUE(image.wait_for(std::regex("^DONE ok"), end, line)) << image.console();
  test::Slcand slcand(pty, kIface);
  while (!slcand.interface_exists() && slcand.running() && link::monotonic_now_us() < end)
    ::usleep(10'000);  // polled for a state (the interface), capped by `end`
  EXPECT_EQ(test::sh(std::string("ip link set ") + kIface + " up"), 0);
  if (!netem.empty()) {
    EXPECT_EQ(test::sh(std::string("tc qdisc add dev ") + kIface + " root netem " + netem), 0);
  }
  {
    link::SocketCanTransport port(kIface);
    EXPECT_TRUE(port.is_open()) << port.open_error();
    Planner planner;
    link::LinkConfig c;
    c.role = link::Role::Planner;
    c.local_epoch = 100;
    c.rto_initial_us = link::kHostRtoInitial_us;
    link::LinkEndpoint endpoint(port, planner, c);
    planner.attach(endpoint);
    while (planner.reports.size() < kActions && link::monotonic_now_us() < end) {
      const std::uint64_t now = link::monotonic_now_us();
      link::CanFrame f;
      while (port.receive(f)) endpoint.on_frame(f, now);
      planner.pump(now);
      endpoint.poll(now);
      pollfd p{port.fd(), POLLIN, 0};
      ::poll(&p, 1, 2);
    }
    out.reports = planner.reports;
    out.retransmitted = endpoint.counters().frames_retransmitted;
    const link::LinkCounters& pc = endpoint.counters();
    out.planner_counters = "sent " + std::to_string(pc.frames_sent) + " received " +
                           std::to_string(pc.frames_received) + " retransmitted " +
                           std::to_string(pc.frames_retransmitted) + " state " +
                           std::string(link::link_state_name(endpoint.state()));
    EXPECT_GE(planner.link_ups, 1);
    // The firmware's last report may still wait for our Ack: serve the link while it says.
    image.send('l');
    EXPECT_TRUE(image.wait_for(std::regex("^LINK "), end, out.link_line)) << status_lines(image.console());
  }
  return out;
}

void expect_every_id_once_in_order(const LinkRun& r) {
  ASSERT_EQ(r.reports.size(), kActions) << r.link_line << "\nplanner: " << r.planner_counters;
  for (std::uint16_t i = 0; i < kActions; ++i) EXPECT_EQ(r.reports[i], i);
  EXPECT_NE(r.link_line.find(" assigns=" + std::to_string(kActions) + " "), std::string::npos) << r.link_line;
  EXPECT_NE(r.link_line.find(" out_of_order=0 "), std::string::npos) << r.link_line;
  EXPECT_NE(r.link_line.find("state=up "), std::string::npos) << r.link_line;
  EXPECT_NE(r.link_line.find(" slcan_open=1 bitrate_index=6 "), std::string::npos) << r.link_line;
}

TEST(FirmwareLink, TheImageAnswersThePlannerThroughTheKernelsSlcanDriver) {
  RIG_REQUIRE_CAN("vcan0");
  const LinkRun r = run("");
  expect_every_id_once_in_order(r);
}

TEST(FirmwareLink, EveryIdOnceAndInOrderUnderLossAndDelay) {
  RIG_REQUIRE_CAN("vcan0");
  const LinkRun r = run("loss 10% delay 5ms 3ms");
  expect_every_id_once_in_order(r);
  EXPECT_GT(r.retransmitted, 0u) << "netem lost none of the planner's frames";
}

}  // namespace
}  // namespace rig
