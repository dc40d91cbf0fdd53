// The bench's bus-time formula (tools/bench_support.cpp) against CAN FD frame lengths worked
// out by hand from the field list of ISO 11898-1:2015, one field at a time.
#include "tools/bench_support.hpp"

#include <gtest/gtest.h>

namespace rig::bench {
namespace {

// SOF 1 + id 11 + RRS 1 + IDE 1 + FDF 1 + res 1 + BRS 1, then CRC delimiter 1 + ACK slot 1 +
// ACK delimiter 1 + EOF 7 + IFS 3: all at the nominal rate.
constexpr std::uint32_t kNominal = (1 + 11 + 1 + 1 + 1 + 1 + 1) + (1 + 1 + 1 + 7 + 3);

TEST(CanFdFrameBits, EightBytesUseCrc17AndSixFixedStuffBits) {
  // ESI 1 + DLC 4 + data 64 + stuff count 4 + CRC 17 + 6 fixed stuff bits
  const FrameBits b = canfd_frame_bits(8, false);
  EXPECT_EQ(b.nominal, kNominal);
  EXPECT_EQ(b.nominal, 30u);
  EXPECT_EQ(b.data, 1u + 4 + 64 + 4 + 17 + 6);
  // worst case: the dynamically stuffed span SOF .. data is 17 + 5 + 64 = 86 bits, one stuff
  // bit after every 4 past the first: 85 / 4 = 21, of which 16 / 4 = 4 in SOF .. BRS
  const FrameBits w = canfd_frame_bits(8, true);
  EXPECT_EQ(w.nominal, 30u + 4);
  EXPECT_EQ(w.data, 96u + 17);
}

TEST(CanFdFrameBits, TwelveBytesStillCrc17) {
  const FrameBits b = canfd_frame_bits(12, false);
  EXPECT_EQ(b.nominal, 30u);
  EXPECT_EQ(b.data, 1u + 4 + 96 + 4 + 17 + 6);  // 128
  // span 17 + 5 + 96 = 118: 117 / 4 = 29 stuff bits, 25 of them in the data phase
  EXPECT_EQ(canfd_frame_bits(12, true).data, 128u + 25);
  EXPECT_EQ(canfd_frame_bits(16, false).data, 1u + 4 + 128 + 4 + 17 + 6);  // the last CRC-17 length
}

TEST(CanFdFrameBits, SixtyFourBytesUseCrc21AndSevenFixedStuffBits) {
  const FrameBits b = canfd_frame_bits(64, false);
  EXPECT_EQ(b.nominal, 30u);
  EXPECT_EQ(b.data, 1u + 4 + 512 + 4 + 21 + 7);  // 549
  // span 17 + 5 + 512 = 534: 533 / 4 = 133 stuff bits, 129 in the data phase
  EXPECT_EQ(canfd_frame_bits(64, true).data, 549u + 129);
  EXPECT_EQ(canfd_frame_bits(20, false).data, 1u + 4 + 160 + 4 + 21 + 7);  // the first CRC-21 length
}

TEST(CanFdFrameBits, BusTimeSplitsAtTheTwoRates) {
  // 64 bytes at 500 kbit/s / 2 Mbit/s: 30 bits at 2 us + 549 bits at 0.5 us = 334.5 us
  EXPECT_DOUBLE_EQ(bus_time_s(canfd_frame_bits(64, false), 500e3, 2e6), 60e-6 + 274.5e-6);
  // an 8-byte classic frame: 111 bits at 500 kbit/s, nothing at the data rate (can-utils)
  const FrameBits c = classic_frame_bits(8, false);
  EXPECT_EQ(c.nominal, 111u);
  EXPECT_EQ(c.data, 0u);
  EXPECT_EQ(classic_frame_bits(8, true).nominal, 135u);
  EXPECT_DOUBLE_EQ(bus_time_s(c, 500e3, 2e6), 222e-6);
}

}  // namespace
}  // namespace rig::bench
