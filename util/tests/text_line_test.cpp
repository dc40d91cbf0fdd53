// TextLine against the C library's printf, the independent oracle for every number form,
// on seeded random values; and the overflow rule.
#include "util/text_line.hpp"

#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

namespace rig::util {
namespace {

std::string printf_text(const char* format, auto... args) {
  char b[128];
  std::snprintf(b, sizeof b, format, args...);
  return b;
}

TEST(TextLine, IntegersAndHexMatchPrintf) {
  std::mt19937_64 rng(27);
  for (int i = 0; i < 2000; ++i) {
    const auto u = rng() >> (rng() % 64);
    const auto v = static_cast<std::int64_t>(rng()) >> (rng() % 64);
    const auto h = static_cast<std::uint32_t>(rng());
    TextLine t;
    t.unum(u).str(" ").num(v).str(" ").hex(h);
    EXPECT_EQ(std::string(t.view()), printf_text("%" PRIu64 " %" PRId64 " 0x%08" PRIx32, u, v, h));
  }
  TextLine t;
  t.num(std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(t.view(), "-9223372036854775808");
}

TEST(TextLine, FixedMatchesPrintfAwayFromHalves) {
  std::mt19937_64 rng(28);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  int compared = 0;
  for (int i = 0; i < 5000; ++i) {
    const double v = mantissa(rng) * std::pow(10.0, static_cast<int>(rng() % 9));
    const unsigned decimals = static_cast<unsigned>(rng() % 10);
    // printf rounds the exact binary value half to even; TextLine rounds half away from
    // zero after scaling: they may differ only next to a half, which is skipped.
    const double scaled = std::fabs(v) * std::pow(10.0, decimals);
    if (std::fabs(scaled - std::floor(scaled) - 0.5) < 1e-3 || scaled > 1e15) continue;
    TextLine t;
    t.fixed(v, decimals);
    std::string want = printf_text("%.*f", static_cast<int>(decimals), v);
    if (want.rfind("-", 0) == 0 && want.find_first_not_of("-0.") == std::string::npos) want.erase(0, 1);
    EXPECT_EQ(std::string(t.view()), want) << v << " with " << decimals;
    ++compared;
  }
  EXPECT_GT(compared, 4000);
}

TEST(TextLine, RealIsAnIntegerWhenIntegral) {
  TextLine t;
  t.real(70000).str(" ").real(-3).str(" ").real(0.5).str(" ").real(std::nan(""));
  EXPECT_EQ(t.view(), "70000 -3 0.500000 inf");
}

TEST(TextLine, OverflowEndsInATildeAndNeverOverruns) {
  TextLine t;
  for (int i = 0; i < 100; ++i) t.str("0123456789");
  EXPECT_EQ(t.view().size(), TextLine::kCapacity);
  EXPECT_EQ(t.view().back(), '~');
  const TextLine copy = t;  // a plain array: copies are whole
  EXPECT_EQ(copy.view(), t.view());
  t.clear();
  EXPECT_TRUE(t.empty());
}

}  // namespace
}  // namespace rig::util
