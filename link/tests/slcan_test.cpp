// slcan (Lawicel) adapter side: the line codec against the protocol's own examples, the
// adapter's answers command by command, and a whole conversation with an independent host,
// python-can's slcan interface (Debian python3-can over pyserial), on a pseudo-terminal.
// Needs no CAN: label unit. (Kernel slcan + slcand: tests/slcan_kernel_test.cpp, label can.)
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "link/serial_stream.hpp"
#include "link/slcan.hpp"
#include "link/slcan_transport.hpp"

namespace rig::link {
namespace {

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  for (std::uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

std::string format(const CanFrame& f) {
  char line[kSlcanMaxLine];
  const std::size_t n = slcan_format(f, line);
  return {line, n};
}

// The Lawicel CAN232/CANUSB manual's examples: "t10021133" is id 0x100, 2 bytes 11 33;
// "T0000010021133" the same with a 29-bit id; "t1000" no data; "r1000" a remote frame.
TEST(Slcan, FormatsTheManualsExamples) {
  EXPECT_EQ(format(frame(0x100, {0x11, 0x33})), "t10021133\r");
  EXPECT_EQ(format(frame(0x100, {0x11, 0x33}, true)), "T0000010021133\r");
  EXPECT_EQ(format(frame(0x100, {})), "t1000\r");
  CanFrame r = frame(0x100, {});
  r.remote = true;
  EXPECT_EQ(format(r), "r1000\r");
  EXPECT_EQ(format(frame(0x7FF, {0, 1, 2, 3, 4, 5, 6, 0xFF})), "t7FF800010203040506FF\r");
  EXPECT_EQ(format(frame(0x1FFFFFFF, {0xAB}, true)), "T1FFFFFFF1AB\r");
  EXPECT_EQ(format(frame(0x1FFFFFFF, {0xAB}, true)).size(), 13u);
  // The longest line fits kSlcanMaxLine exactly.
  EXPECT_EQ(format(frame(0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}, true)).size(), kSlcanMaxLine);
}

TEST(Slcan, RefusesWhatNoLineCarries) {
  CanFrame fd = frame(0x100, {1});
  fd.fd = true;
  EXPECT_EQ(format(fd), "");
  CanFrame err = frame(0x100, {1});
  err.error = true;
  EXPECT_EQ(format(err), "");
  EXPECT_EQ(format(frame(0x800, {1})), "");  // 12 bits in a standard id
  CanFrame long_frame = frame(0x100, {});
  long_frame.len = 12;
  EXPECT_EQ(format(long_frame), "");
}

TEST(Slcan, ParsesLinesAndNamesWhatIsWrong) {
  CanFrame f;
  ASSERT_EQ(slcan_parse_frame("t10021133", f), nullptr);
  EXPECT_EQ(f.id, 0x100u);
  EXPECT_FALSE(f.extended);
  ASSERT_EQ(f.len, 2);
  EXPECT_EQ(f.data[0], 0x11);
  EXPECT_EQ(f.data[1], 0x33);
  ASSERT_EQ(slcan_parse_frame("T1fffffff2abCD", f), nullptr);  // lower-case hex too
  EXPECT_EQ(f.id, 0x1FFFFFFFu);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.data[0], 0xAB);
  EXPECT_EQ(f.data[1], 0xCD);
  ASSERT_EQ(slcan_parse_frame("r1238", f), nullptr);
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.len, 8);

  EXPECT_STREQ(slcan_parse_frame("t1002113", f), "data: not two hex digits per byte of the DLC");
  EXPECT_STREQ(slcan_parse_frame("t100211334", f), "data: not two hex digits per byte of the DLC");
  EXPECT_STREQ(slcan_parse_frame("t10091122334455667788", f), "DLC: not a digit 0..8");
  EXPECT_STREQ(slcan_parse_frame("t1G021133", f), "id: not enough hex digits");
  EXPECT_STREQ(slcan_parse_frame("T2000000010", f), "id out of range");
  EXPECT_STREQ(slcan_parse_frame("t10021x33", f), "data: not a hex digit");
  EXPECT_STREQ(slcan_parse_frame("x", f), "not a frame command");
}

// Every format/parse round trip on seeded frames: the codec is its own inverse.
TEST(Slcan, RoundTripsSeededFrames) {
  std::uint32_t s = 12345;
  auto next = [&] { return s = s * 1664525u + 1013904223u; };
  for (int i = 0; i < 2000; ++i) {
    CanFrame f;
    f.extended = next() & 1;
    f.remote = (next() & 7) == 0;
    f.id = next() & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    f.len = static_cast<std::uint8_t>(next() % 9);
    if (!f.remote)
      for (int k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(next());
    const std::string line = format(f);
    ASSERT_FALSE(line.empty());
    CanFrame back;
    ASSERT_EQ(slcan_parse_frame(std::string_view(line).substr(0, line.size() - 1), back), nullptr) << line;
    EXPECT_EQ(back.id, f.id);
    EXPECT_EQ(back.extended, f.extended);
    EXPECT_EQ(back.remote, f.remote);
    EXPECT_EQ(back.len, f.len);
    EXPECT_EQ(back.data, f.data) << line;
  }
}

struct Recorder final : SlcanPeer {
  std::string replies;
  std::vector<CanFrame> frames;
  void slcan_reply(std::string_view bytes) override { replies += bytes; }
  void slcan_transmit(const CanFrame& f) override { frames.push_back(f); }
};

std::string feed(SlcanAdapter& a, Recorder& r, std::string_view bytes) {
  r.replies.clear();
  a.feed({bytes.data(), bytes.size()}, r);
  return r.replies;
}

TEST(SlcanAdapter, AnswersCommandsAsTheProtocolSays) {
  SlcanAdapter a;
  Recorder r;
  EXPECT_EQ(feed(a, r, "t10021133\r"), "\a");  // closed: not on the bus
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(feed(a, r, "C\rS6\r"), "\r\r");     // slcand's start: close, bit rate
  EXPECT_EQ(a.bitrate_index(), 6);
  EXPECT_EQ(SlcanAdapter::bitrate_of_index(6), 500'000u);
  EXPECT_EQ(feed(a, r, "S9\r"), "\a");
  EXPECT_EQ(feed(a, r, "O\r"), "\r");
  EXPECT_TRUE(a.open());
  EXPECT_EQ(feed(a, r, "S4\r"), "\a");          // no bit rate change while open
  EXPECT_EQ(feed(a, r, "O\r"), "\a");           // already open
  EXPECT_EQ(feed(a, r, "t10021133\rT0000010021133\r"), "z\rZ\r");
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_FALSE(r.frames[0].extended);
  EXPECT_TRUE(r.frames[1].extended);
  EXPECT_EQ(feed(a, r, "t1002113\r"), "\a");    // malformed: refused, nothing sent
  EXPECT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(feed(a, r, "F\rV\rN\r"), "F00\rV0100\rNRIG1\r");
  EXPECT_EQ(feed(a, r, "Z1\r"), "\a");          // no timestamps to give
  EXPECT_EQ(feed(a, r, "Z0\rM00000000\rmFFFFFFFF\r"), "\r\r\r");
  EXPECT_EQ(feed(a, r, "M00000100\r"), "\a");   // a filter it would not apply
  EXPECT_EQ(feed(a, r, "Q\r"), "\a");           // unknown
  EXPECT_EQ(feed(a, r, "C\rL\r"), "\r\r");      // listen-only: transmits refused
  EXPECT_TRUE(a.listen_only());
  EXPECT_EQ(feed(a, r, "t1000\r"), "\a");
  EXPECT_EQ(feed(a, r, "C\rs031C\rO\r"), "\r\r\r");
  EXPECT_EQ(a.bitrate_index(), -2);
  EXPECT_EQ(feed(a, r, "\n\r\r"), "");          // empty lines and LF: nothing
}

TEST(SlcanAdapter, AnOverlongLineIsRefusedWholeAndTheNextOneStillWorks) {
  SlcanAdapter a;
  Recorder r;
  feed(a, r, "O\r");
  const std::string longline = "t1008" + std::string(200, '1') + "\r";
  EXPECT_EQ(feed(a, r, longline), "\a");
  EXPECT_EQ(a.counters().overlong, 1u);
  EXPECT_TRUE(r.frames.empty());
  // Byte by byte, as a UART delivers it.
  std::string replies;
  for (char c : std::string("t1001AA\r")) replies += feed(a, r, {&c, 1});
  EXPECT_EQ(replies, "z\r");
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].data[0], 0xAA);
}

// A ByteStream on a string pair, for the transport's own contract.
struct StringStream final : ByteStream {
  std::string in, out;
  std::size_t read_max = 3;  // a few bytes per read, as a UART ring gives them
  std::size_t read(std::span<char> buf) override {
    const std::size_t n = std::min({buf.size(), in.size(), read_max});
    in.copy(buf.data(), n);
    in.erase(0, n);
    return n;
  }
  void write(std::string_view b) override { out += b; }
};

TEST(SlcanTransport, SendsOnlyWhileOpenAndHandsOverWhatTheHostTransmits) {
  StringStream s;
  SlcanTransport t(s);
  EXPECT_EQ(t.send(frame(0x123, {1, 2})), SendResult::WouldBlock);
  EXPECT_EQ(s.out, "");
  s.in = "C\rS8\rO\rt1230\rt4561FF\r";
  CanFrame got;
  ASSERT_TRUE(t.receive(got));
  EXPECT_EQ(got.id, 0x123u);
  ASSERT_TRUE(t.receive(got));
  EXPECT_EQ(got.id, 0x456u);
  EXPECT_FALSE(t.receive(got));
  EXPECT_EQ(s.out, "\r\r\rz\rz\r");
  EXPECT_EQ(t.send(frame(0x123, {1, 2})), SendResult::Sent);
  EXPECT_EQ(s.out, "\r\r\rz\rz\rt12320102\r");
  CanFrame fd = frame(0x123, {1});
  fd.fd = true;
  EXPECT_EQ(t.send(fd), SendResult::Failed);
  EXPECT_EQ(t.counters().unformattable, 1u);
  // A burst of the shortest lines, more than the ring holds: none lost.
  s.read_max = SlcanTransport::kReadChunk;
  s.in.clear();
  for (int i = 0; i < 40; ++i) s.in += format(frame(static_cast<std::uint32_t>(i), {}));
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(t.receive(got)) << i;
    EXPECT_EQ(got.id, static_cast<std::uint32_t>(i));
  }
  EXPECT_FALSE(t.receive(got));
}

// python-can's slcanBus (the host side, written apart from this code) on the slave side of
// a pty; this process is the adapter on the master side. The script sends frames and
// prints every frame it receives; the adapter answers each frame with id + 1 and the data
// reversed, and the script checks version and serial number.
TEST(SlcanTransport, TalksToPythonCansSlcanInterface) {
  PtyPair pty = open_pty();
  ASSERT_TRUE(pty.error.empty()) << pty.error;
  SerialStream stream(pty.master_fd);
  SlcanTransport transport(stream);

  const std::string script = std::string(RIG_LINK_TESTS_DIR) + "/slcan_python_host.py";
  const std::string command = "/usr/bin/python3 " + script + " " + pty.slave_path;
  std::FILE* p = ::popen(command.c_str(), "r");
  ASSERT_NE(p, nullptr);
  // Serve until the script exits (its stdout closes): each received frame answered.
  const int out_fd = ::fileno(p);
  std::string output;
  for (;;) {
    pollfd fds[2] = {{stream.fd(), POLLIN, 0}, {out_fd, POLLIN, 0}};
    ::poll(fds, 2, 1000);
    CanFrame f;
    while (transport.receive(f)) {
      CanFrame answer = f;
      answer.id = f.extended ? (f.id + 1) & 0x1FFFFFFF : (f.id + 1) & 0x7FF;
      for (int k = 0; k < f.len; ++k) answer.data[k] = f.data[f.len - 1 - k];
      ASSERT_EQ(transport.send(answer), SendResult::Sent);
    }
    if (fds[1].revents & (POLLIN | POLLHUP)) {
      char buf[512];
      const ssize_t n = ::read(out_fd, buf, sizeof buf);
      if (n <= 0) break;
      output.append(buf, static_cast<std::size_t>(n));
    }
  }
  const int status = ::pclose(p);
  EXPECT_EQ(status, 0) << output;
  EXPECT_NE(output.find("version 1 0 serial RIG1"), std::string::npos) << output;
  EXPECT_NE(output.find("ALL ANSWERS OK 40"), std::string::npos) << output;
  EXPECT_EQ(transport.adapter().bitrate_index(), 6);  // the script asked for 500 kbit/s
  EXPECT_EQ(transport.counters().frames_received, 40u);
  // (No count of refused lines: python-can 4.1 sends "O" twice, and the second is refused
  // as the protocol says; it ignores the answer.)
  EXPECT_FALSE(transport.adapter().open());  // its shutdown() closed the channel (C)
  EXPECT_TRUE(stream.error().empty()) << stream.error();
}

}  // namespace
}  // namespace rig::link
