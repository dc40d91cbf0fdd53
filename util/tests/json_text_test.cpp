// json_text: the numbers of the rig's documents as "%.6g" and "%f" wrote them, and text
// that never throws on bytes that are not UTF-8.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "util/json_text.hpp"

namespace rig::json {
namespace {

TEST(JsonText, SignificantIsTheValueThatPercentGPrinted) {
  EXPECT_EQ(text(significant(0.1)), "0.1");
  EXPECT_EQ(text(significant(1.0 / 3.0)), "0.333333");
  EXPECT_EQ(text(significant(12.0)), "12") << "a whole value is an integer, as %g wrote it";
  EXPECT_EQ(text(significant(-2.5)), "-2.5");
  EXPECT_EQ(text(significant(0.61234567)), "0.612346");
  EXPECT_EQ(text(significant(1234567.0)), "1234570");
  EXPECT_EQ(text(significant(0.000012345678)), "1.23457e-05");
  EXPECT_EQ(text(significant(std::numeric_limits<double>::infinity())), "null");
  EXPECT_EQ(text(significant(std::nan(""))), "null");
}

TEST(JsonText, Decimals6IsTheValueThatToStringPrinted) {
  EXPECT_EQ(text(decimals6(3.0001234567)), "3.000123");
  EXPECT_EQ(text(decimals6(2.0)), "2");
  EXPECT_EQ(text(decimals6(0.0000004)), "0");
}

TEST(JsonText, TextKeepsTheOrderEscapesAndReplacesBytesThatAreNotUtf8) {
  Json j;
  j["b"] = "a \"quoted\" \\ name\n";
  j["a"] = std::string("bad \xff byte");
  EXPECT_EQ(text(j), R"({"b":"a \"quoted\" \\ name\n","a":"bad )" "\xef\xbf\xbd" R"( byte"})");
  EXPECT_EQ(text(Json{{"x", 1}}, 2), "{\n  \"x\": 1\n}");
}

}  // namespace
}  // namespace rig::json
