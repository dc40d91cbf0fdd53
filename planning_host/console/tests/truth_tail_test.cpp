// The truth file between the robot and the console: what firmware_sim's publisher writes,
// TruthTail reads back (oracle: the simulator's own pose and obstacle list, not the text),
// malformed or oversized files are bounded, and the snapshot shows a world only when one
// is offered.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "firmware_sim/sim.hpp"
#include "firmware_sim/truth_file.hpp"
#include "planning_host/console/console_view.hpp"
#include "planning_host/console/truth_tail.hpp"

namespace rig::planning {
namespace {

route::RouteMap etl() { return std::get<route::RouteMap>(route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map")); }

std::string temp_path(const char* name) {
  return (testing::TempDir() + "/" + name + "-" + std::to_string(::getpid()));
}

TEST(TruthFile, WhatTheRobotPublishesIsWhatTheConsoleReads) {
  sim::World world(etl());
  ASSERT_TRUE(world.apply("block 8 9").ok);
  ASSERT_TRUE(world.apply("vanish 3 12").ok);
  ASSERT_TRUE(world.apply("obstacle 11.25 3.5 0.2").ok);
  sim::Sim simulator(std::move(world), sim::SimConfig{});
  simulator.place_robot(route::State{3, 3, route::Dir::S});
  const std::string path = temp_path("truth");
  sim::TruthFilePublisher publisher(path);
  publisher.write(simulator);

  const TruthOffer offer = read_truth_file(path);
  ASSERT_TRUE(offer.pose);
  const auto truth = simulator.true_pose();
  EXPECT_NEAR(offer.pose->x_m, truth.x_m, 1e-4);
  EXPECT_NEAR(offer.pose->y_m, truth.y_m, 1e-4);
  EXPECT_NEAR(offer.pose->theta_rad, truth.theta_rad, 1e-4);
  ASSERT_TRUE(offer.world);
  EXPECT_EQ(offer.world->revision, simulator.world().revision());
  std::vector<WorldEdit> expected;
  expected.push_back({WorldEdit::Kind::Vanish, 3, 12, 0});
  for (const sim::Obstacle& o : simulator.world().obstacles())
    expected.push_back({WorldEdit::Kind::Obstacle, o.x_cells, o.y_cells, o.side_m});
  EXPECT_EQ(offer.world->edits, expected);
  EXPECT_EQ(offer.world->dropped, 0u);

  // An edit after the first write shows in the next one, with a new revision.
  ASSERT_TRUE(simulator.world().apply("unblock 8 9").ok);
  publisher.write(simulator);
  const TruthOffer after = read_truth_file(path);
  ASSERT_TRUE(after.world);
  EXPECT_GT(after.world->revision, offer.world->revision);
  EXPECT_EQ(after.world->edits.size(), expected.size() - 1);
  std::remove(path.c_str());
}

TEST(TruthFile, MalformedLinesAreSkippedAndCounted) {
  const TruthOffer o = parse_truth_text(
      "1.5 0.5 -1.0 0.0 pose\n"
      "world obstacle 1 2\n"  // before the revision line: belongs to no offer
      "world 7\n"
      "world obstacle 1 2 0.3\n"
      "world obstacle 1 2 -0.3\n"  // no size
      "world teleport 1 2\n"
      "world vanish 4\n"
      "world route 5 6\n"
      "garbage\n");
  ASSERT_TRUE(o.pose);
  EXPECT_EQ(o.pose->t_s, 1.5);
  ASSERT_TRUE(o.world);
  EXPECT_EQ(o.world->revision, 7u);
  const std::vector<WorldEdit> want{{WorldEdit::Kind::Obstacle, 1, 2, 0.3}, {WorldEdit::Kind::Route, 5, 6, 0}};
  EXPECT_EQ(o.world->edits, want);
  EXPECT_EQ(o.world->dropped, 3u);
  // A pose alone offers no world; a bad pose line is no pose; an empty file is nothing.
  EXPECT_FALSE(parse_truth_text("1 2 3 4 pose\n").world);
  EXPECT_FALSE(parse_truth_text("1 2 x 4 pose\nworld 3\n").pose);
  EXPECT_EQ(parse_truth_text(""), TruthOffer{});
  EXPECT_FALSE(parse_truth_text("1 2 3 4 pose\nworld 99999999999999999999999\n").world);  // out of range
  EXPECT_EQ(read_truth_file(temp_path("absent")), TruthOffer{});
}

TEST(TruthFile, EditsAreBoundedAndReadingStopsAtTheFileLimit) {
  std::string text = "0 0 0 0 pose\nworld 1\n";
  for (std::size_t i = 0; i < kMaxWorldEdits + 10; ++i) text += "world obstacle 1 1 0.3\n";
  const TruthOffer o = parse_truth_text(text);
  ASSERT_TRUE(o.world);
  EXPECT_EQ(o.world->edits.size(), kMaxWorldEdits);
  EXPECT_EQ(o.world->dropped, 10u);
  // A file far over kMaxTruthFileBytes is read only up to it.
  const std::string path = temp_path("big");
  {
    std::ofstream f(path);
    f << "0 0 0 0 pose\nworld 1\n";
    for (int i = 0; i < 20000; ++i) f << "world vanish 1 1\n";
  }
  const TruthOffer big = read_truth_file(path);
  ASSERT_TRUE(big.world);
  EXPECT_LE(big.world->edits.size() + big.world->dropped, kMaxTruthFileBytes / 17 + 1);
  std::remove(path.c_str());
}

TEST(TruthFile, SnapshotShowsTheWorldOnlyWhenOffered) {
  Planner planner{etl(), HistoryMap{}, PlannerConfig{}, [] { return std::string("2026-12-16T00:00:00Z"); }};
  PlannerLinkServer server(planner, nullptr, nullptr);
  ASSERT_FALSE(server.begin({3, 3, route::Dir::S}, {15, 9, route::Dir::E}, {}));
  ConsoleView view{0};
  const auto snap = [&] { return nlohmann::json::parse(view.snapshot(planner, server, nullptr, HubStats{}, 0)); };
  EXPECT_TRUE(snap()["world"].is_null());
  EXPECT_TRUE(snap()["truth"].is_null());
  view.set_truth(parse_truth_text("2 1.5 -4.5 0 pose\nworld 3\nworld obstacle 8 9 0.3\nworld vanish 3 12\n"));
  const auto s = snap();
  EXPECT_EQ(s["truth"]["x"], 3.0);  // cells: 0.5 m apart, y south
  EXPECT_EQ(s["truth"]["y"], 9.0);
  EXPECT_EQ(s["world"]["revision"], 3);
  ASSERT_EQ(s["world"]["edits"].size(), 2u);
  EXPECT_EQ(s["world"]["edits"][0], (nlohmann::json{{"kind", "obstacle"}, {"x", 8.0}, {"y", 9.0}, {"side_m", 0.3}, {"side_cells", 0.6}}));
  EXPECT_EQ(s["world"]["edits"][1], (nlohmann::json{{"kind", "vanish"}, {"x", 3.0}, {"y", 12.0}}));
  // The planner's own model is untouched by what the world shows.
  EXPECT_TRUE(s["history"].empty());
}

}  // namespace
}  // namespace rig::planning
