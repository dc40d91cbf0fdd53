#include <gtest/gtest.h>

#include <vector>

#include "route/route_map.hpp"

namespace rig::route {
namespace {

RouteMap load_etl() {
  auto r = RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<RouteMap>(r);
}

TEST(Dir, TurnLeftFacingSouthFacesEast) {
  // PAPER.md §3.1: y grows towards S, so facing S the robot's left hand points E.
  EXPECT_EQ(turn_left(Dir::S), Dir::E);
  EXPECT_EQ(turn_right(Dir::S), Dir::W);
  EXPECT_EQ(turn_around(Dir::E), Dir::W);
  EXPECT_EQ(step(Cell{3, 3}, Dir::S), (Cell{3, 4}));
}

TEST(Dir, HeadingAnglesAreCounterClockwiseFromEast) {
  // World frame X east, Y north: y of the map grows towards S, so S is -pi/2.
  EXPECT_DOUBLE_EQ(heading_rad(Dir::E), 0.0);
  EXPECT_DOUBLE_EQ(heading_rad(Dir::N), 1.5707963267948966);
  EXPECT_DOUBLE_EQ(heading_rad(Dir::W), 3.141592653589793);
  EXPECT_DOUBLE_EQ(heading_rad(Dir::S), -1.5707963267948966);
}

TEST(State, ParsesAndPrints) {
  auto s = parse_state("15,9,E");
  ASSERT_TRUE(s);
  EXPECT_EQ(*s, (State{15, 9, Dir::E}));
  EXPECT_EQ(to_string(*s), "S(15,9,E)");
  EXPECT_FALSE(parse_state("15,9"));
  EXPECT_FALSE(parse_state("a,9,E"));
  EXPECT_FALSE(parse_state("1,9,Q"));
  EXPECT_FALSE(parse_state("-1,9,E"));
}

TEST(Cell, Parses) {
  EXPECT_EQ(parse_cell("7,9"), (Cell{7, 9}));
  EXPECT_FALSE(parse_cell("7"));
  EXPECT_FALSE(parse_cell("7,9,E"));
  EXPECT_FALSE(parse_cell("-1,2"));
  EXPECT_FALSE(parse_cell(",2"));
}

TEST(Action, NamesRoundTrip) {
  for (int i = 0; i < kActionCount; ++i) {
    const auto a = static_cast<Action>(i);
    EXPECT_EQ(parse_action(action_name(a)), a);
  }
  EXPECT_FALSE(parse_action("fly"));
}

TEST(Etl1975, AgreesWithSection31) {
  const RouteMap m = load_etl();
  // From (3,3) the routes lead W, S and E, not N.
  EXPECT_TRUE(m.has_route_towards({3, 3}, Dir::W));
  EXPECT_TRUE(m.has_route_towards({3, 3}, Dir::S));
  EXPECT_TRUE(m.has_route_towards({3, 3}, Dir::E));
  EXPECT_FALSE(m.has_route_towards({3, 3}, Dir::N));
  // The first decision point south of (3,3) is (3,9), six cells on.
  auto leg = m.next_decision_point({3, 3, Dir::S});
  ASSERT_TRUE(leg);
  EXPECT_EQ(leg->end, (Cell{3, 9}));
  EXPECT_EQ(leg->cells, 6);
  // Going E on y=9: (9,9), then (15,9); (7,9) lies between.
  leg = m.next_decision_point({3, 9, Dir::E});
  ASSERT_TRUE(leg);
  EXPECT_EQ(leg->end, (Cell{9, 9}));
  leg = m.next_decision_point({9, 9, Dir::E});
  ASSERT_TRUE(leg);
  EXPECT_EQ(leg->end, (Cell{15, 9}));
  EXPECT_TRUE(m.is_route({7, 9}));
  EXPECT_FALSE(m.is_decision_point({7, 9}));
}

TEST(Etl1975, DecisionPointKinds) {
  const RouteMap m = load_etl();
  EXPECT_TRUE(m.is_decision_point({9, 0}));    // dead end at the map edge
  EXPECT_TRUE(m.is_decision_point({3, 15}));   // corner
  EXPECT_TRUE(m.is_decision_point({9, 9}));    // crossing
  EXPECT_FALSE(m.is_decision_point({3, 5}));   // straight run
  EXPECT_FALSE(m.is_decision_point({0, 0}));   // floor
}

TEST(RouteMap, NoRouteAheadIsNullopt) {
  const RouteMap m = load_etl();
  EXPECT_FALSE(m.next_decision_point({3, 3, Dir::N}));
}

TEST(RouteMap, BadCharacterNamesFileLineColumn) {
  auto r = RouteMap::parse("; comment\n..#..\n..#x.\n", "bad.map");
  ASSERT_TRUE(std::holds_alternative<MapError>(r));
  const auto& e = std::get<MapError>(r);
  EXPECT_EQ(e.file, "bad.map");
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.column, 4);
  EXPECT_NE(e.to_string().find("bad.map:3:4:"), std::string::npos) << e.to_string();
}

TEST(RouteMap, EmptyAndRoutelessMapsAreErrors) {
  EXPECT_TRUE(std::holds_alternative<MapError>(RouteMap::parse("; only a comment\n", "e.map")));
  auto r = RouteMap::parse("....\n....\n", "floor.map");
  ASSERT_TRUE(std::holds_alternative<MapError>(r));
  EXPECT_NE(std::get<MapError>(r).message.find("no route"), std::string::npos);
}

TEST(RouteMap, MissingFileIsError) {
  auto r = RouteMap::load("/nonexistent/x.map");
  ASSERT_TRUE(std::holds_alternative<MapError>(r));
  EXPECT_NE(std::get<MapError>(r).to_string().find("/nonexistent/x.map"), std::string::npos);
}

TEST(RouteMap, RaggedRowsPadWithFloorAndTextRoundTrips) {
  auto r = RouteMap::parse("###\n#\n###\r\n", "r.map");
  ASSERT_TRUE(std::holds_alternative<RouteMap>(r));
  const auto& m = std::get<RouteMap>(r);
  EXPECT_EQ(m.width(), 3);
  EXPECT_EQ(m.height(), 3);
  EXPECT_EQ(m.to_text(), "###\n#..\n###");
}

}  // namespace
}  // namespace rig::route

namespace rig::route {
namespace {

// A view over someone else's cells answers every query as the owning map does; copies and
// moves keep owning maps independent and views pointing at their cells.
TEST(RouteMapView, AnswersAsTheOwningMapAndSurvivesCopies) {
  const RouteMap owned = load_etl();
  std::vector<unsigned char> cells;
  for (int y = 0; y < owned.height(); ++y)
    for (int x = 0; x < owned.width(); ++x) cells.push_back(owned.is_route({x, y}) ? 1 : 0);
  const RouteMap view = RouteMap::view(owned.width(), owned.height(), cells.data());
  ASSERT_TRUE(view.is_view());
  EXPECT_FALSE(owned.is_view());
  RouteMap copy = view;
  RouteMap moved = std::move(copy);
  EXPECT_TRUE(moved.is_view());
  for (int y = -1; y <= owned.height(); ++y)
    for (int x = -1; x <= owned.width(); ++x)
      for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W}) {
        const State s{x, y, d};
        EXPECT_EQ(moved.is_decision_point({x, y}), owned.is_decision_point({x, y}));
        const auto a = moved.next_decision_point(s), b = owned.next_decision_point(s);
        ASSERT_EQ(a.has_value(), b.has_value());
        if (a) {
          EXPECT_EQ(a->end, b->end);
        }
      }
  RouteMap owned_copy = owned;
  owned_copy.set_route({0, 0}, !owned.is_route({0, 0}));
  EXPECT_NE(owned_copy.is_route({0, 0}), owned.is_route({0, 0}));  // its own cells
  RouteMap owned_moved = std::move(owned_copy);
  EXPECT_NE(owned_moved.is_route({0, 0}), owned.is_route({0, 0}));
  EXPECT_EQ(owned_copy.width(), 0);  // NOLINT: the moved-from map is empty, not dangling
  EXPECT_FALSE(owned_copy.is_route({0, 0}));
}

}  // namespace
}  // namespace rig::route
