#include <gtest/gtest.h>
TEST(Learn, Placeholder) { EXPECT_TRUE(true); }
