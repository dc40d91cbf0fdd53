// RtoEstimator against an independent model of RFC 6298 §2 in floating point (the
// formulas written out again from the RFC, not from rto.hpp), over seeded random round-trip
// series; plus the bounds, the fixed mode and the initial value.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "link/rto.hpp"

namespace rig::link {
namespace {

struct Rfc6298Model {
  double srtt = 0, rttvar = 0;
  bool first = true;
  void sample(double r) {
    if (first) {
      srtt = r;
      rttvar = r / 2;
      first = false;
    } else {
      rttvar = (1 - 0.25) * rttvar + 0.25 * std::fabs(srtt - r);
      srtt = (1 - 0.125) * srtt + 0.125 * r;
    }
  }
  double rto(double g, double lo, double hi) const {
    return std::min(hi, std::max(lo, srtt + std::max(g, 4 * rttvar)));
  }
};

TEST(LinkRto, FollowsRfc6298OverSeededSeries) {
  for (std::uint32_t seed = 1; seed <= 50; ++seed) {
    std::mt19937 rng(seed);
    std::lognormal_distribution<double> rtt(std::log(2000.0), 0.8);  // [us], a VM's spread
    RtoEstimator est(false, 20'000, 10'000, 640'000);
    Rfc6298Model model;
    EXPECT_EQ(est.rto_us(), 20'000u);  // before the first sample
    for (int i = 0; i < 200; ++i) {
      const auto r = static_cast<std::uint32_t>(std::min(rtt(rng), 1e6));
      est.sample(r);
      model.sample(r);
      // Integer arithmetic truncates: within a few microseconds of the model per step,
      // and never drifting (the error is bounded, not accumulated).
      EXPECT_NEAR(static_cast<double>(est.srtt_us()), model.srtt, 8.0) << "seed " << seed << " i " << i;
      EXPECT_NEAR(static_cast<double>(est.rttvar_us()), model.rttvar, 8.0);
      EXPECT_NEAR(static_cast<double>(est.rto_us()), model.rto(1000, 10'000, 640'000), 40.0);
    }
  }
}

// The probe timeout against RFC 8985 §7.2 written out again: 2 SRTT + G, capped by the
// RTO; the RTO itself before a sample and in fixed mode.
TEST(LinkRto, ProbeTimeoutIsTwiceSrttCappedByTheRto) {
  RtoEstimator fixed(true, 20'000, 10'000, 640'000);
  fixed.sample(1'000);
  EXPECT_EQ(fixed.probe_timeout_us(), 20'000u);
  RtoEstimator est(false, 20'000, 10'000, 640'000);
  EXPECT_EQ(est.probe_timeout_us(), 20'000u);  // no sample yet: the initial RTO
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::lognormal_distribution<double> rtt(std::log(3000.0), 0.8);
    RtoEstimator e(false, 20'000, 10'000, 640'000);
    Rfc6298Model model;
    for (int i = 0; i < 100; ++i) {
      const auto r = static_cast<std::uint32_t>(std::min(rtt(rng), 1e6));
      e.sample(r);
      model.sample(r);
      const double pto = std::min(2 * model.srtt + 1000, model.rto(1000, 10'000, 640'000));
      EXPECT_NEAR(static_cast<double>(e.probe_timeout_us()), pto, 40.0) << "seed " << seed << " i " << i;
      EXPECT_LE(e.probe_timeout_us(), e.rto_us());
    }
  }
  RtoEstimator steady(false, 20'000, 10'000, 640'000);
  for (int i = 0; i < 100; ++i) steady.sample(2'000);
  EXPECT_EQ(steady.probe_timeout_us(), 5'000u);  // 2 x 2 ms + 1 ms, under the 10 ms floor of the RTO
}

TEST(LinkRto, BoundsFixedModeAndTheFirstSample) {
  RtoEstimator est(false, 20'000, 10'000, 640'000);
  est.sample(1'000);  // SRTT 1 ms, RTTVAR 0.5 ms: 3 ms, below the floor
  EXPECT_EQ(est.rto_us(), 10'000u);
  RtoEstimator slow(false, 20'000, 10'000, 640'000);
  slow.sample(400'000);  // 400 + 4 * 200 ms: above the cap
  EXPECT_EQ(slow.rto_us(), 640'000u);
  RtoEstimator steady(false, 20'000, 1'000, 640'000);
  for (int i = 0; i < 100; ++i) steady.sample(5'000);  // no variance: SRTT + G
  EXPECT_EQ(steady.srtt_us(), 5'000);
  EXPECT_EQ(steady.rto_us(), 6'000u);
  RtoEstimator fixed(true, 20'000, 10'000, 640'000);
  for (int i = 0; i < 10; ++i) fixed.sample(100);
  EXPECT_EQ(fixed.rto_us(), 20'000u);  // the link before issue 12
}

}  // namespace
}  // namespace rig::link
