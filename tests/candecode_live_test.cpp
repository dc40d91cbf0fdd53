// tools/candecode --live on real SocketCAN (label can): frames sent with cansend on a
// private vcan come out decoded, one line each, with kernel timestamps; a malformed one is
// shown as MALFORMED; a missing interface is a one-line error and exit status 1.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "link/messages.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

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

  const std::string out_path = test::scratch_path("rig-candecode-live.txt");
  const std::string cmd = std::string(RIG_CANDECODE) + " --live rigdec0 --count 2 --seconds 60 >" +
                          out_path + " 2>&1 &";
  ASSERT_EQ(test::sh(cmd), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // its socket is bound by then
  ASSERT_EQ(test::sh("cansend rigdec0 " + test::cansend_arg(hb)), 0);
  ASSERT_EQ(test::sh("cansend rigdec0 " + test::cansend_arg(bad)), 0);
  // candecode exits after 2 frames; wait for it (pgrep-free: poll the output file).
  std::string out;
  for (int i = 0; i < 200; ++i) {
    out = test::read_file(out_path);
    if (std::count(out.begin(), out.end(), '\n') >= 2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::remove(out_path.c_str());
  EXPECT_NE(out.find(" rigdec0 202 down n2 heartbeat epoch=9 peer=0 status=starting\n"), std::string::npos)
      << out;
  EXPECT_NE(out.find(" rigdec0 202 down n2 heartbeat MALFORMED bad-crc"), std::string::npos) << out;
  EXPECT_EQ(out.rfind("(17", 0) == 0 || out.rfind("(18", 0) == 0, true)
      << "a kernel (wall-clock) timestamp starts each line: " << out;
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
