#include <gtest/gtest.h>

#include "route/map_generator.hpp"

namespace rig::route {
namespace {

TEST(MapGenerator, SizeAndCrossingsFollowTheSpec) {
  const GridMapSpec spec{4, 5, 0.0, 7};
  const RouteMap m = generate_grid_map(spec);
  EXPECT_EQ(m.width(), 21);
  EXPECT_EQ(m.height(), 21);
  // No segment missing: every lattice line is route, every other cell floor.
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x)
      EXPECT_EQ(m.is_route({x, y}), x % 5 == 0 || y % 5 == 0) << x << "," << y;
  EXPECT_TRUE(m.is_decision_point({5, 5}));    // crossing
  EXPECT_TRUE(m.is_decision_point({0, 0}));    // corner
  EXPECT_FALSE(m.is_decision_point({2, 0}));   // straight run
}

TEST(MapGenerator, SameSeedSameMapOtherSeedOtherMap) {
  const GridMapSpec a{10, 6, 0.3, 42};
  GridMapSpec b = a;
  b.seed = 43;
  EXPECT_EQ(generate_grid_map(a).to_text(), generate_grid_map(a).to_text());
  EXPECT_NE(generate_grid_map(a).to_text(), generate_grid_map(b).to_text());
}

TEST(MapGenerator, MissingSegmentsLeaveDeadEndsAndOnlyLatticeCells) {
  const RouteMap m = generate_grid_map({12, 6, 0.4, 3});
  int dead_ends = 0, route = 0;
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) {
      if (!m.is_route({x, y})) continue;
      ++route;
      EXPECT_TRUE(x % 6 == 0 || y % 6 == 0) << "off-lattice route at " << x << "," << y;
      if (m.route_degree({x, y}) == 1) ++dead_ends;
    }
  const int full = 2 * 73 * 13 - 13 * 13;  // both line families, crossings counted once
  EXPECT_LT(route, full);
  EXPECT_GT(route, full / 2);
  EXPECT_GT(dead_ends, 10);
}

TEST(SplitMix64, BelowStaysInRange) {
  SplitMix64 r(5);
  for (int i = 0; i < 1000; ++i) {
    const int v = r.below(7);
    EXPECT_GE(v, 0);
    EXPECT_LT(v, 7);
    const double u = r.uniform01();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

}  // namespace
}  // namespace rig::route
