// The console's messages, and operator commands through PlannerLinkServer::operate: the
// planner's model changes (cancellations of handed actions), the pause holds requests,
// refusals say why, and an operator command in the journal replays to the same planner.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "planning_host/console/console_view.hpp"

namespace rig::planning {
namespace {

using nlohmann::json;

route::RouteMap etl() { return std::get<route::RouteMap>(route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map")); }
constexpr route::State kStart{3, 3, route::Dir::S}, kGoal{15, 9, route::Dir::E};

OperatorCommand cmd(std::string_view text) { return std::get<OperatorCommand>(parse_operator_command(text)); }

struct Rig {
  Planner planner{etl(), HistoryMap{}, PlannerConfig{}, [] { return std::string("2026-12-16T00:00:00Z"); }};
  PlannerLinkServer server;
  ConsoleHub hub;
  ConsoleView view{0};
  explicit Rig(PlanJournal* journal = nullptr, const std::vector<JournalEvent>& replay = {})
      : server(planner, journal, nullptr) {
    EXPECT_FALSE(server.begin(kStart, kGoal, replay));
  }
  void request(std::uint32_t n) { server.on_message(link::ActionRequestMsg{.want = static_cast<std::uint8_t>(n), .free_slots = static_cast<std::uint8_t>(n)}); }
  json snapshot() { return json::parse(view.snapshot(planner, server, nullptr, hub.stats(), 0)); }
};

TEST(ConsoleView, MapMessageListsRoutesAndDecisionPoints) {
  const json m = json::parse(map_message(etl()));
  EXPECT_EQ(m["type"], "map");
  EXPECT_GT(m["width"].get<int>(), 15);
  const auto has = [&](const char* key, int x, int y) {
    for (const auto& c : m[key]) if (c[0] == x && c[1] == y) return true;
    return false;
  };
  EXPECT_TRUE(has("routes", 7, 9));
  EXPECT_TRUE(has("decision_points", 3, 9));
  EXPECT_FALSE(has("decision_points", 7, 9));
}

TEST(ConsoleView, SnapshotShowsPlanDeqEAndEvents) {
  Rig r;
  r.request(3);
  const json s = r.snapshot();
  EXPECT_EQ(s["planner"]["status"], "planning");
  EXPECT_EQ(s["planner"]["present"], (json{{"x", 3}, {"y", 3}, {"dir", "S"}}));
  ASSERT_EQ(s["deq_e"].size(), 3u);
  EXPECT_EQ(s["deq_e"][0]["action"], "go-ahead");
  EXPECT_EQ(s["deq_e"][0]["status"], "queued");  // handed, not on a wire (no endpoint)
  EXPECT_EQ(s["deq_e"][1]["action"], "turn-left");
  EXPECT_GE(s["route"].size(), 4u);             // DEQ_P's chain to the goal
  EXPECT_FALSE(s["deq_p"].empty());
  // Every trace event goes out once, in order, with its TRACE.md form.
  auto q = r.hub.connect();
  r.view.update(r.planner, r.server, nullptr, 1, r.hub);
  std::size_t events = 0;
  while (auto m = q->pop(std::chrono::milliseconds(0))) {
    const json j = json::parse(*m);
    if (j["type"] != "event") continue;
    EXPECT_EQ(j["seq"], events);
    EXPECT_EQ(j["event"]["seq"], events);
    ++events;
  }
  EXPECT_EQ(events, r.planner.trace().size());
  // A finished entry keeps its planned target: the first go-ahead, reported done.
  r.server.on_message(link::ExecReportMsg{.action_id = 1, .dp_dy = 6, .heading = route::Dir::S});
  r.view.update(r.planner, r.server, nullptr, 2, r.hub);
  const json done = r.snapshot()["deq_e"][0];
  EXPECT_EQ(done["status"], "done");
  EXPECT_EQ(done["target"], (json{{"x", 3}, {"y", 9}, {"dir", "S"}}));
  EXPECT_EQ(r.snapshot()["planner"]["present"], (json{{"x", 3}, {"y", 9}, {"dir", "S"}}));
}

TEST(ConsoleView, BlockRetractsHandedActionsAndReplans) {
  Rig r;
  r.request(3);
  const auto a = r.server.operate(cmd("block 9,9"));
  EXPECT_TRUE(a.accepted) << a.text;
  EXPECT_TRUE(r.planner.model().blocked({9, 9}));
  EXPECT_EQ(r.planner.pending_cancellations().size(), 3u);
  const json s = r.snapshot();
  for (const auto& e : s["deq_e"]) EXPECT_EQ(e["status"], "cancel-requested");
  EXPECT_EQ(s["history"][0]["source"], "operator");
  // The re-plan goes round (9,9): no planned state on it.
  for (const auto& st : s["route"]) EXPECT_FALSE(st["x"] == 9 && st["y"] == 9);
  const auto again = r.server.operate(cmd("block 9,9"));
  EXPECT_FALSE(again.accepted);
  EXPECT_NE(again.text.find("already impassable"), std::string::npos);
  EXPECT_NE(r.server.operate(cmd("block 0,0")).text.find("not on a route"), std::string::npos);
  EXPECT_NE(r.server.operate(cmd("unblock 5,3")).text.find("not impassable"), std::string::npos);
  EXPECT_NE(r.server.operate(cmd("answer 1 retry")).text.find("no question is open"), std::string::npos);
}

TEST(ConsoleView, PauseHoldsRequestsUntilResume) {
  Rig r;
  EXPECT_TRUE(r.server.operate(cmd("pause")).accepted);
  EXPECT_FALSE(r.server.operate(cmd("pause")).accepted);
  r.request(2);
  r.server.pump(0);
  EXPECT_EQ(r.server.handed(), 0u);
  EXPECT_TRUE(r.snapshot()["planner"]["paused"].get<bool>());
  EXPECT_TRUE(r.server.operate(cmd("resume")).accepted);
  r.server.pump(0);
  EXPECT_EQ(r.server.handed(), 2u);  // the held request is served on resume
}

// planning_host serve has one robot: a command naming one is refused, and changes nothing.
TEST(ConsoleView, OneRobotRefusesACommandThatNamesARobot) {
  Rig r;
  const auto a = r.server.operate(cmd("a: pause"));
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.text, "this planning host serves one robot: a command names no robot (got 'a:')");
  EXPECT_FALSE(r.server.paused());
  EXPECT_TRUE(r.server.operate(cmd("pause")).accepted);
}

TEST(ConsoleView, GoalCriterionRulesAndModeAreAnswered) {
  Rig r;
  const auto bad = r.server.operate(cmd("goal 7,9,E"));
  EXPECT_FALSE(bad.accepted);
  EXPECT_NE(bad.text.find("not a decision point"), std::string::npos);
  EXPECT_TRUE(r.server.operate(cmd("goal 3,15,S")).accepted);
  EXPECT_EQ(r.planner.goal(), (route::State{3, 15, route::Dir::S}));
  EXPECT_TRUE(r.server.operate(cmd("criterion euclidean")).accepted);
  EXPECT_EQ(r.snapshot()["planner"]["criterion"], "euclidean");
  EXPECT_TRUE(r.server.operate(cmd("rule remove turn-around")).accepted);
  EXPECT_FALSE(r.server.operate(cmd("rule remove turn-around")).accepted);
  EXPECT_EQ(r.snapshot()["planner"]["rules"].size(), 3u);
  EXPECT_TRUE(r.server.operate(cmd("rule restore turn-around")).accepted);
  EXPECT_TRUE(r.server.operate(cmd("mode stream")).accepted);
  EXPECT_EQ(r.snapshot()["planner"]["mode"], "stream");
  EXPECT_FALSE(r.server.operate(cmd("mode stream")).accepted);
}

TEST(ConsoleView, JournalledOperatorCommandsReplayToTheSamePlanner) {
  const std::string path = ::testing::TempDir() + "/console_view_test.journal";
  std::remove(path.c_str());
  std::size_t trace_size = 0;
  std::vector<std::uint32_t> pending;
  {
    PlanJournal j;
    std::vector<JournalEvent> none;
    ASSERT_FALSE(j.open(path, none));
    Rig r(&j);
    r.request(3);
    ASSERT_TRUE(r.server.operate(cmd("block 9,9")).accepted);
    ASSERT_TRUE(r.server.operate(cmd("goal 3,15,S")).accepted);
    trace_size = r.planner.trace().size();
    pending = r.planner.pending_cancellations();
  }
  PlanJournal j;
  std::vector<JournalEvent> replay;
  ASSERT_FALSE(j.open(path, replay));
  ASSERT_EQ(replay.back().kind, JournalEvent::Kind::Operator);
  EXPECT_EQ(replay.back().text, "goal 3,15,S");
  Rig again(&j, replay);
  EXPECT_EQ(again.planner.trace().size(), trace_size);
  EXPECT_EQ(again.planner.pending_cancellations(), pending);
  EXPECT_EQ(again.planner.goal(), (route::State{3, 15, route::Dir::S}));
  EXPECT_TRUE(again.planner.model().blocked({9, 9}));
}

}  // namespace
}  // namespace rig::planning

namespace rig::planning {
namespace {

// A history file whose when= is not UTF-8 (here: Latin-1 bytes) made the snapshot's dump()
// throw on the planner's thread: the planning host died, and again on each restart, the
// journal holding that history. Now the bytes become U+FFFD and the rest is intact.
TEST(ConsoleView, HistoryThatIsNotUtf8DoesNotThrow) {
  const std::string text = "blocked 9 9 from=3,9,E along=4..6 reason=obstacle distance_m=1.2 when=2026-12-\xff\xfe" "T00:00 "
                           "source=exec\n";
  auto parsed = HistoryMap::parse(text, "bad.map");
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(parsed)) << std::get<route::MapError>(parsed).to_string();
  Planner planner{etl(), std::get<HistoryMap>(std::move(parsed)), PlannerConfig{},
                  [] { return std::string("2026-12-16T00:00:\xc3Z"); }};  // a finding's clock text, cut mid-character
  PlannerLinkServer server(planner, nullptr, nullptr);
  ASSERT_FALSE(server.begin(kStart, kGoal, {}));
  ConsoleHub hub;
  ConsoleView view{0};
  auto q = hub.connect();
  std::string snap;
  ASSERT_NO_THROW(snap = view.snapshot(planner, server, nullptr, hub.stats(), 0));
  const json s = json::parse(snap);
  ASSERT_EQ(s["history"].size(), 1u);
  EXPECT_EQ(s["history"][0]["when"], "2026-12-\xef\xbf\xbd\xef\xbf\xbdT00:00");
  // An operator's finding takes the clock's text into the trace: the events go out too.
  EXPECT_TRUE(server.operate(cmd("block 11,15")).accepted);
  ASSERT_NO_THROW(view.update(planner, server, nullptr, 1'000'000, hub));
  bool history_event = false;
  while (auto m = q->pop(std::chrono::milliseconds(0))) {
    const json j = json::parse(*m);  // what reached the client is valid JSON
    history_event = history_event || (j["type"] == "event" && j["event"]["type"] == "history");
  }
  EXPECT_TRUE(history_event);
}

}  // namespace
}  // namespace rig::planning
