// tools/candecode --live on real SocketCAN (label can): frames sent with cansend on a
// private vcan come out decoded, one line each, with kernel timestamps; a malformed one is
// shown as MALFORMED; a missing interface is a one-line error and exit status 1. The test
// waits for states (a probe decoded, the lines it expects), never for a fixed time.
#include <gtest/gtest.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "link/messages.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

// CLOCK_REALTIME [us], the clock the kernel stamps received frames with.
std::uint64_t wall_clock_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(CandecodeLive, DecodesFramesFromAnInterface) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigdec0"));
  CanFrame hb, bad;
  ASSERT_EQ(encode_heartbeat(HeartbeatMsg{.epoch = 9, .peer_epoch = 0, .status = NodeStatus::Starting},
                             Direction::Down, 2, hb),
            EncodeError::None);
  bad = hb;
  bad.data[bad.len - 1] ^= 0x01;
  // Outside the rig's id range (0x400..0x7FF belongs to other devices): never a frame under test.
  const std::string probe = "7AB#01";

  const std::uint64_t before_us = wall_clock_us();
  // No --count: probes come before the frames under test, as many as it takes. --seconds
  // only ends a candecode the test lost; the test stops it itself.
  test::OutputChild decoder({RIG_CANDECODE, "--live", "rigdec0", "--seconds", "300"},
                            test::scratch_path("rig-candecode-live.txt"));
  ASSERT_TRUE(decoder.started());
  const auto has = [&](const std::string& text) { return decoder.output().find(text) != std::string::npos; };
  // Its socket is bound once a probe comes out: one every 100 ms until then.
  const bool bound = test::wait_until([&] {
    if (has(" rigdec0 7AB ")) return true;
    test::sh("cansend rigdec0 " + probe);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return has(" rigdec0 7AB ");
  });
  ASSERT_TRUE(bound) << "no probe decoded: " << decoder.output();
  ASSERT_EQ(test::sh("cansend rigdec0 " + test::cansend_arg(hb)), 0);
  ASSERT_EQ(test::sh("cansend rigdec0 " + test::cansend_arg(bad)), 0);
  const std::string good_line = " rigdec0 202 down n2 heartbeat epoch=9 peer=0 status=starting\n";
  const std::string bad_line = " rigdec0 202 down n2 heartbeat MALFORMED bad-crc";
  EXPECT_TRUE(test::wait_until([&] { return has(good_line) && has(bad_line); })) << decoder.output();
  EXPECT_EQ(decoder.interrupt(), 0);
  const std::uint64_t after_us = wall_clock_us();
  const std::string out = decoder.output();
  std::remove(decoder.path().c_str());

  EXPECT_NE(out.find(good_line), std::string::npos) << out;
  EXPECT_NE(out.find(bad_line), std::string::npos) << out;
  // A kernel (wall-clock) timestamp starts each line. Within a day of the test's own
  // readings of that clock: a wrong epoch or unit shows, a clock stepped by NTP does not.
  constexpr std::uint64_t kDay_us = 86'400'000'000;
  for (const std::string& line : lines_of(out)) {
    unsigned long long s = 0, us = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "(%llu.%llu) ", &s, &us), 2) << line;
    const std::uint64_t t_us = s * 1000000u + us;
    EXPECT_GE(t_us + kDay_us, before_us) << line;
    EXPECT_LE(t_us, after_us + kDay_us) << line;
  }
}

TEST(CandecodeLive, MissingInterfaceIsOneLineAndStatus1) {
  RIG_REQUIRE_CAN("vcan0");
  const std::string out_path = test::scratch_path("rig-candecode-missing.txt");
  EXPECT_EQ(test::sh(std::string(RIG_CANDECODE) + " --live rignosuch9 >" + out_path + " 2>&1"), 1);
  const std::string out = test::read_file(out_path);
  std::remove(out_path.c_str());
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_NE(out.find("candecode: socketcan: interface 'rignosuch9' not found: No such device"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace rig::link
