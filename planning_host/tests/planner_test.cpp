// The planner on the paper's §3.1 example and on the §2.3 deque mechanics.
#include <gtest/gtest.h>
#include <cstdio>
#include <filesystem>

#include <algorithm>
#include <limits>

#include "planning_host/tests/test_support.hpp"

namespace rig::planning {
namespace {

using route::Action;
using route::Cell;
using route::Dir;
using route::State;
using namespace rig::planning::testing;

constexpr State kStart{3, 3, Dir::S};
constexpr State kGoal{15, 9, Dir::E};

PlannerConfig config(PlanMode mode = PlanMode::Full, bool global = true, std::string criterion = "manhattan") {
  PlannerConfig c;
  c.mode = mode;
  c.global_mode = global;
  c.criterion = std::move(criterion);
  return c;
}

// PAPER.md §3.1, the whole worked example, with (7,9) impassable in the world.
TEST(Section31, GoldenTrace) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner planner(map, {}, config(), fixed_clock);
  ASSERT_FALSE(planner.start(kStart, kGoal));
  SimExecutor world(map, {{7, 9}}, kStart);

  // Plan the whole route (full mode), hand it over, then execute command by command.
  const std::vector<Command> cmds = planner.request_actions(100);

  // The first possibilities, ranked: (3,4), (4,3), (2,3).
  const auto lists = events_of(planner, TraceType::Possibilities);
  ASSERT_FALSE(lists.empty());
  EXPECT_EQ(lists[0].state, kStart);
  EXPECT_EQ(entered(lists[0]), (std::vector<Cell>{{3, 4}, {4, 3}, {2, 3}}));
  // The best, "go to (3,4)", is run by SIM to the next decision point (3,9).
  EXPECT_EQ(lists[0].ranked[0].reached, (State{3, 9, Dir::S}));

  // DEQ_P receives S(3,3,S), S(3,9,S), S(3,9,E), S(9,9,E), S(15,9,E).
  std::vector<State> pushed;
  for (const auto& e : events_of(planner, TraceType::DeqPPush)) pushed.push_back(e.state);
  EXPECT_EQ(pushed, (std::vector<State>{{3, 3, Dir::S}, {3, 9, Dir::S}, {3, 9, Dir::E}, {9, 9, Dir::E}, {15, 9, Dir::E}}));

  // DEQ_E: one command per transition — go-ahead, turn-left, go-ahead, go-ahead (the
  // paper's five-command list is discussed in planning_host/README.md).
  ASSERT_EQ(cmds.size(), 4u);
  const std::vector<Action> actions{Action::GoAhead, Action::TurnLeft, Action::GoAhead, Action::GoAhead};
  for (std::size_t i = 0; i < cmds.size(); ++i) {
    EXPECT_EQ(cmds[i].action, actions[i]) << i;
    EXPECT_EQ(cmds[i].state, pushed[i]) << i;
    EXPECT_EQ(cmds[i].target, pushed[i + 1]) << i;
  }

  // Execution: the first two succeed, the 3rd command, go-ahead, fails.
  EXPECT_EQ(planner.on_exec_report(cmds[0].id, world.execute(cmds[0])), Planner::ReportResult::Accepted);
  EXPECT_EQ(planner.on_exec_report(cmds[1].id, world.execute(cmds[1])), Planner::ReportResult::Accepted);
  const route::ExecReport third = world.execute(cmds[2]);
  EXPECT_FALSE(third.ok);
  EXPECT_EQ(third.reason, route::FailReason::Obstacle);
  const State truth = world.robot();  // stopped in front of (7,9)
  EXPECT_EQ(truth, (State{6, 9, Dir::E}));
  planner.on_exec_report(cmds[2].id, third);

  // The estimate S(?,9,E): an interval along y = 9 heading E that contains the truth.
  const auto est = events_of(planner, TraceType::Estimate);
  ASSERT_EQ(est.size(), 1u);
  const StateEstimate& e = *est[0].estimate;
  EXPECT_EQ(e.from, (State{3, 9, Dir::E}));
  EXPECT_LT(e.along_lo, e.along_hi) << "a one-cell interval is not an S(?, y, dir)";
  EXPECT_LE(e.at(e.along_lo).x, truth.x);
  EXPECT_GE(e.at(e.along_hi).x, truth.x);
  EXPECT_EQ(e.to_string().rfind("S(?,9,E)", 0), 0u) << e.to_string();

  // The history map records (7,9); the 4th command is retracted explicitly.
  ASSERT_EQ(planner.history().entries().size(), 1u);
  EXPECT_EQ(planner.history().entries()[0].cell, (Cell{7, 9}));
  EXPECT_EQ(planner.pending_cancellations(), (std::vector<std::uint32_t>{cmds[3].id}));
  EXPECT_TRUE(planner.on_cancel_confirmed(cmds[3].id));
  EXPECT_FALSE(events_of(planner, TraceType::Replan).empty());

  // The re-planned route reaches S(15,9,E) in the world.
  const SimRun rest = drive(planner, world, 100);
  EXPECT_TRUE(rest.error.empty()) << rest.error;
  EXPECT_EQ(rest.status, PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), kGoal);
  ASSERT_FALSE(rest.executed.empty());
  EXPECT_EQ(rest.executed[0].action, Action::TurnAround);
  EXPECT_EQ(events_of(planner, TraceType::Goal).size(), 1u);
}

TEST(Section31, StreamModeHandsOutBeforeThePlanIsComplete) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner planner(map, {}, config(PlanMode::Stream), fixed_clock);
  ASSERT_FALSE(planner.start(kStart, kGoal));
  // The first action is handed out while only S(3,3,S) -> S(3,9,S) is planned.
  const auto first = planner.request_actions(1);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].action, Action::GoAhead);
  EXPECT_FALSE(planner.plan_complete());
  EXPECT_EQ(events_of(planner, TraceType::DeqPPush).size(), 2u);
  SimExecutor world(map, {{7, 9}}, kStart);
  ASSERT_EQ(planner.on_exec_report(first[0].id, world.execute(first[0])), Planner::ReportResult::Accepted);
  const SimRun run = drive(planner, world, 2);
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), kGoal);
  // Same failure as in full mode: the 3rd command overall, a go-ahead from S(3,9,E).
  ASSERT_GE(run.executed.size(), 2u);
  EXPECT_EQ(run.executed[1].action, Action::GoAhead);
  EXPECT_EQ(run.executed[1].state, (State{3, 9, Dir::E}));
  const auto execs = events_of(planner, TraceType::Exec);
  ASSERT_GE(execs.size(), 3u);
  EXPECT_FALSE(execs[2].ok);
  EXPECT_TRUE(planner.history().records_blocked({7, 9}));
}

TEST(Section31, RankingWithoutGlobalModeAndThePapersEuclideanNote) {
  const route::RouteMap map = load_map("etl1975.map");
  {  // Local mode only: ranked against the goal itself, still (3,4), (4,3), (2,3).
    Planner p(map, {}, config(PlanMode::Full, false), fixed_clock);
    ASSERT_FALSE(p.start(kStart, kGoal));
    p.plan(1);
    const auto lists = events_of(p, TraceType::Possibilities);
    ASSERT_EQ(lists.size(), 1u);
    EXPECT_EQ(entered(lists[0]), (std::vector<Cell>{{3, 4}, {4, 3}, {2, 3}}));
  }
  {  // "Euclidean distance would put (4,3) first".
    Planner p(map, {}, config(PlanMode::Full, false, "euclidean"), fixed_clock);
    ASSERT_FALSE(p.start(kStart, kGoal));
    p.plan(1);
    const auto lists = events_of(p, TraceType::Possibilities);
    ASSERT_EQ(lists.size(), 1u);
    EXPECT_EQ(entered(lists[0]), (std::vector<Cell>{{4, 3}, {3, 4}, {2, 3}}));
  }
}

TEST(Section31, LaterRunLoadingTheHistoryMapAvoidsTheBlockage) {
  const route::RouteMap map = load_map("etl1975.map");
  HistoryMap learnt;
  {
    Planner first(map, {}, config(), fixed_clock);
    ASSERT_FALSE(first.start(kStart, kGoal));
    SimExecutor world(map, {{7, 9}}, kStart);
    ASSERT_EQ(drive(first, world, 100).status, PlannerStatus::AtGoal);
    learnt = first.history();
  }
  // Through the file, as the command line does.
  const std::string path = ::testing::TempDir() + "/planner_test_history.txt";
  ASSERT_FALSE(learnt.save(path));
  auto loaded = HistoryMap::load(path);
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(loaded));
  Planner second(map, std::get<HistoryMap>(loaded), config(), fixed_clock);
  ASSERT_FALSE(second.start(kStart, kGoal));
  SimExecutor world(map, {{7, 9}}, kStart);
  const SimRun run = drive(second, world, 100);
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_TRUE(events_of(second, TraceType::Estimate).empty()) << "no failure: the blockage is known";
  for (const auto& e : events_of(second, TraceType::Exec)) EXPECT_TRUE(e.ok);
  // The detour via (9,3) is as short as the blocked route: 18 cells.
  EXPECT_EQ(world.cells_travelled(), 18);
}

// Issue 9: with experience ranking (no global mode) the goal, planned through in the
// episode before the failure, used to rank last: at S(15,9,S) the robot turned away from
// S(15,9,E) and toured the map (22 actions, 60 cells). Whenever a possibility reaches the
// goal it must rank first, and once on the goal's cell the robot is one turn from done.
TEST(Section31, ExperienceRankingPutsThePossibilityReachingTheGoalFirst) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(PlanMode::Full, false), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  SimExecutor world(map, {{7, 9}}, kStart);
  const SimRun run = drive(p, world, 100);
  ASSERT_EQ(run.status, PlannerStatus::AtGoal);
  ASSERT_FALSE(events_of(p, TraceType::Replan).empty()) << "the experience ranking is used after a re-plan";
  std::size_t lists_with_goal = 0;
  for (const auto& list : events_of(p, TraceType::Possibilities)) {
    const bool any = std::any_of(list.ranked.begin(), list.ranked.end(), [](const auto& r) { return r.reached == kGoal; });
    if (!any) continue;
    ++lists_with_goal;
    EXPECT_EQ(list.ranked.front().reached, kGoal) << "at " << route::to_string(list.state);
  }
  EXPECT_GE(lists_with_goal, 2u);
  std::size_t first_on_goal_cell = run.executed.size();
  for (std::size_t i = 0; i < run.executed.size() && first_on_goal_cell == run.executed.size(); ++i)
    if (run.executed[i].target.cell() == kGoal.cell()) first_on_goal_cell = i;
  ASSERT_LT(first_on_goal_cell, run.executed.size());
  EXPECT_LE(run.executed.size(), first_on_goal_cell + 2) << "the robot left the goal's cell again";
}

// A map where the local mode's best-looking move is a dead end:
//   the spur N from (6,3) ends at (6,2); the goal (6,0) is reached round by x = 8.
const char* const kDeadEndMap =
    "......###\n"
    "........#\n"
    "......#.#\n"
    "#########\n";

TEST(Backtracking, LocalModeBacksOutOfADeadEnd) {
  const route::RouteMap map = parse_map(kDeadEndMap);
  Planner p(map, {}, config(PlanMode::Full, false), fixed_clock);
  ASSERT_FALSE(p.start({0, 3, Dir::E}, {6, 0, Dir::W}));
  const auto cmds = p.request_actions(100);
  ASSERT_TRUE(p.plan_complete());
  const auto pops = events_of(p, TraceType::Backtrack);
  ASSERT_FALSE(pops.empty());
  bool popped_dead_end = false;
  for (const auto& e : pops) popped_dead_end |= e.state.cell() == Cell{6, 2};
  EXPECT_TRUE(popped_dead_end);
  // The plan handed out never enters the spur.
  for (const auto& c : cmds) EXPECT_NE(c.target.cell(), (Cell{6, 2}));
  SimExecutor world(map, {}, {0, 3, Dir::E});
  for (const auto& c : cmds) ASSERT_EQ(p.on_exec_report(c.id, world.execute(c)), Planner::ReportResult::Accepted);
  EXPECT_EQ(p.status(), PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), (State{6, 0, Dir::W}));
}

TEST(Backtracking, RetractsHandedDeqEEntriesExplicitly) {
  const route::RouteMap map = parse_map(kDeadEndMap);
  Planner p(map, {}, config(PlanMode::Stream, false), fixed_clock);
  ASSERT_FALSE(p.start({0, 3, Dir::E}, {6, 0, Dir::W}));
  // Stream mode: each request hands out as soon as one more transition exists.
  const auto c1 = p.request_actions(1);
  const auto c2 = p.request_actions(1);
  const auto c3 = p.request_actions(1);
  ASSERT_EQ(c1.size() + c2.size() + c3.size(), 3u);
  EXPECT_EQ(c2[0].action, Action::TurnLeft);   // towards the spur
  EXPECT_EQ(c3[0].action, Action::GoAhead);    // into the spur, to (6,2)
  EXPECT_EQ(c3[0].target.cell(), (Cell{6, 2}));
  // Planning on finds the dead end and must take back #3 before it can unwind.
  p.plan(100);
  EXPECT_EQ(p.pending_cancellations(), (std::vector<std::uint32_t>{c3[0].id}));
  EXPECT_TRUE(p.request_actions(1).empty()) << "nothing new while a cancellation is open";
  EXPECT_TRUE(p.on_cancel_confirmed(c3[0].id));
  EXPECT_FALSE(p.on_cancel_confirmed(c3[0].id)) << "a cancellation is confirmed once";
  // Unwinding further needs #2 (the turn towards the spur) back too.
  p.plan(100);
  EXPECT_EQ(p.pending_cancellations(), (std::vector<std::uint32_t>{c2[0].id}));
  EXPECT_TRUE(p.on_cancel_confirmed(c2[0].id));
  // #1 was never retracted; the rest of the route follows.
  SimExecutor world(map, {}, {0, 3, Dir::E});
  ASSERT_EQ(p.on_exec_report(c1[0].id, world.execute(c1[0])), Planner::ReportResult::Accepted);
  const SimRun run = drive(p, world, 2);
  EXPECT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), (State{6, 0, Dir::W}));
  for (const auto& c : run.executed) EXPECT_NE(c.target.cell(), (Cell{6, 2}));
  // Every handed entry ended confirmed or cancelled: nothing left on DEQ_E.
  EXPECT_TRUE(p.pss().deq_e().empty());
}

TEST(Backtracking, ARetractedActionThatRanAnywayIsReplannedFrom) {
  const route::RouteMap map = parse_map(kDeadEndMap);
  Planner p(map, {}, config(PlanMode::Stream, false), fixed_clock);
  ASSERT_FALSE(p.start({0, 3, Dir::E}, {6, 0, Dir::W}));
  SimExecutor world(map, {}, {0, 3, Dir::E});
  const auto c1 = p.request_actions(1);
  ASSERT_EQ(p.on_exec_report(c1[0].id, world.execute(c1[0])), Planner::ReportResult::Accepted);
  const auto c2 = p.request_actions(1);
  const auto c3 = p.request_actions(1);
  p.plan(100);
  ASSERT_EQ(p.pending_cancellations(), (std::vector<std::uint32_t>{c3[0].id}));
  // The executor had already run #2 and #3: it reports them instead of confirming, #3's
  // report first. It is held, and taken right after #2's.
  const route::ExecReport r2 = world.execute(c2[0]), r3 = world.execute(c3[0]);
  EXPECT_EQ(p.on_exec_report(c3[0].id, r3), Planner::ReportResult::Held);
  ASSERT_EQ(p.on_exec_report(c2[0].id, r2), Planner::ReportResult::Accepted);
  EXPECT_EQ(p.on_exec_report(c3[0].id, r3), Planner::ReportResult::UnknownId) << "taken already";
  EXPECT_EQ(p.present_state(), (State{6, 2, Dir::N}));
  const SimRun run = drive(p, world, 2);
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), (State{6, 0, Dir::W}));
}

TEST(Unreachable, DisconnectedGoalIsReportedWithAReason) {
  const route::RouteMap map = parse_map("###..###\n#.#..#.#\n###..###\n");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start({0, 0, Dir::E}, {5, 0, Dir::E}));
  EXPECT_EQ(p.status(), PlannerStatus::Unreachable);
  EXPECT_NE(p.unreachable_reason().find("no route"), std::string::npos) << p.unreachable_reason();
  EXPECT_TRUE(p.request_actions(10).empty());
  // The local mode alone reaches the same verdict by exhausting its possibilities.
  Planner local(map, {}, config(PlanMode::Full, false), fixed_clock);
  ASSERT_FALSE(local.start({0, 0, Dir::E}, {5, 0, Dir::E}));
  EXPECT_TRUE(local.request_actions(10).empty());
  EXPECT_EQ(local.status(), PlannerStatus::Unreachable);
  EXPECT_NE(local.unreachable_reason().find("oldest end of DEQ_P"), std::string::npos) << local.unreachable_reason();
}

TEST(Unreachable, BlockageFoundDuringExecutionCutsTheOnlyRoute) {
  // (18,12) is reached only by the spur from (18,9); an obstacle on (18,10) cuts it.
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, {18, 12, Dir::S}));
  SimExecutor world(map, {{18, 10}}, kStart);
  const SimRun run = drive(p, world, 100);
  EXPECT_EQ(run.status, PlannerStatus::Unreachable);
  EXPECT_NE(p.unreachable_reason().find("(18,10)"), std::string::npos) << p.unreachable_reason();
  EXPECT_TRUE(p.history().records_blocked({18, 10}));
}

// Issue 9: stream execution without the global mode, the robot boxed in by blockages it
// finds one by one. Every executed action used to re-arm re-planning, so the planner
// turned round at (3,3) for ever; the run must end "unreachable" after a few actions.
TEST(Unreachable, LocalStreamModeBoxedInByFoundBlockagesEnds) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(PlanMode::Stream, false), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  SimExecutor world(map, {{3, 6}, {6, 3}}, kStart);
  const SimRun run = drive(p, world, 1, {}, 10'000);
  EXPECT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status, PlannerStatus::Unreachable);
  EXPECT_NE(p.unreachable_reason().find("oldest end of DEQ_P"), std::string::npos) << p.unreachable_reason();
  EXPECT_TRUE(p.history().records_blocked({3, 6}));
  EXPECT_TRUE(p.history().records_blocked({6, 3}));
  // The robot can roam (0..5,3) and (3,4..5): 8 cells, 4 headings each. Re-trying the
  // same ground more than once per state is the defect coming back.
  EXPECT_LT(run.executed.size(), 32u);
}

TEST(Operator, InterruptChangesTheRankingAtTheNextDecisionPoint) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(PlanMode::Full, false), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  // Plan until S(3,9,S) is on DEQ_P (expand S(3,3,S), push S(3,9,S)).
  p.plan(2);
  ASSERT_EQ(p.pss().deq_p().nodes.front().state, (State{3, 9, Dir::S}));
  // The operator removes turn-left: at (3,9) the best move was turn-left to (4,9).
  p.interrupt({RouteOperatorEntry::RemoveRule{"turn-left"}});
  p.plan(1);  // the safe point: the entry is taken in, nothing else happens
  const auto ops = events_of(p, TraceType::Operator);
  ASSERT_EQ(ops.size(), 2u);  // entered with the interrupt, then taken in
  EXPECT_NE(ops[1].note.find("taken in"), std::string::npos);
  EXPECT_EQ(events_of(p, TraceType::Possibilities).size(), 1u);
  p.plan(1);
  const auto lists = events_of(p, TraceType::Possibilities);
  ASSERT_EQ(lists.size(), 2u);
  EXPECT_EQ(lists[1].state, (State{3, 9, Dir::S}));
  for (const auto& r : lists[1].ranked) EXPECT_NE(r.rule, "turn-left");
  EXPECT_EQ(lists[1].ranked.front().enters, (Cell{3, 10}));  // go-ahead now ranks first
  // The first list, built before the interrupt, kept turn-left.
  EXPECT_EQ(lists[0].ranked[1].rule, "turn-left");
}

TEST(Operator, CriterionChangeAndAbnormalStateInstruction) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(PlanMode::Full, false), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  p.interrupt({RouteOperatorEntry::SetCriterion{*criterion_by_name("euclidean")}});
  p.plan(2);
  const auto lists = events_of(p, TraceType::Possibilities);
  ASSERT_EQ(lists.size(), 1u);
  EXPECT_EQ(entered(lists[0]), (std::vector<Cell>{{4, 3}, {3, 4}, {2, 3}}));

  // The operator reports (7,9) impassable before execution: the route avoids it.
  Planner q(map, {}, config(), fixed_clock);
  ASSERT_FALSE(q.start(kStart, kGoal));
  q.interrupt({RouteOperatorEntry::Instruct{CellInstruction{{7, 9}, true}}});
  SimExecutor world(map, {{7, 9}}, kStart);
  const SimRun run = drive(q, world, 100);
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_TRUE(events_of(q, TraceType::Estimate).empty());
  ASSERT_EQ(q.history().entries().size(), 1u);
  EXPECT_EQ(q.history().entries()[0].source, "operator");
  EXPECT_EQ(world.cells_travelled(), 18);
}

// Found by fuzzing: save() formatted "%.3f" into 32 bytes, so a distance >= 1e27 m was
// written cut short (a different number). Such a value is refused with a clear error now,
// and a file carrying one (or inf/nan) does not load.
TEST(HistoryMapFile, OutOfRangeDistanceIsRefusedOnSaveAndLoad) {
  const std::string path = ::testing::TempDir() + "/history_out_of_range.map";
  std::remove(path.c_str());
  HistoryMap h;
  h.record({{7, 9}, {3, 9, Dir::E}, 2, 4, route::FailReason::Obstacle, 1e27, "t", "exec"});
  const auto err = h.save(path);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("history entry 1 (cell 7,9): distance_m 1000000000000000013287555072.000"),
            std::string::npos) << *err;
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const char* bad : {"1e27", "inf", "nan", "-2e6"}) {
    const std::string text = std::string("blocked 7 9 distance_m=") + bad + "\n";
    const auto parsed = HistoryMap::parse(text, "h.map");
    ASSERT_TRUE(std::holds_alternative<route::MapError>(parsed)) << bad;
    const auto& e = std::get<route::MapError>(parsed);
    EXPECT_EQ(e.line, 1);
    EXPECT_EQ(e.column, 24) << bad;  // the value after "distance_m="
  }
  // The largest distance allowed survives a save and a load.
  HistoryMap ok;
  ok.record({{7, 9}, {3, 9, Dir::E}, 2, 4, route::FailReason::Obstacle, 1e6, "t", "exec"});
  ASSERT_FALSE(ok.save(path).has_value());
  const auto loaded = HistoryMap::load(path);
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(loaded));
  EXPECT_EQ(std::get<HistoryMap>(loaded).entries().at(0).distance_m, 1e6);
}

TEST(Operator, ClearingACellForgetsItsFindings) {
  const route::RouteMap map = load_map("etl1975.map");
  HistoryMap h;
  h.record({{7, 9}, {3, 9, Dir::E}, 2, 4, route::FailReason::Obstacle, 1.5, "t", "exec"});
  Planner p(map, h, config(), fixed_clock);
  ASSERT_TRUE(p.model().blocked({7, 9}));
  ASSERT_FALSE(p.start(kStart, kGoal));
  p.interrupt({RouteOperatorEntry::Instruct{CellInstruction{{7, 9}, false}}});
  const auto cmds = p.request_actions(100);
  EXPECT_FALSE(p.model().blocked({7, 9}));
  EXPECT_TRUE(p.history().entries().empty());
  // The short route through (7,9) is planned again: four commands.
  EXPECT_EQ(cmds.size(), 4u);
}

TEST(Planner, RejectsStartOrGoalOffTheRoutes) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  EXPECT_NE(p.start({0, 0, Dir::E}, kGoal)->find("start"), std::string::npos);
  EXPECT_NE(p.start(kStart, {5, 3, Dir::E})->find("not a decision point"), std::string::npos);
}

// Issue 9: a goal heading no line through the goal's cell runs along (the robot can face
// it neither by turning there nor by arriving) used to be accepted and found unreachable
// only by searching. start() refuses it; headings along a line, ahead or behind, are goals.
TEST(Planner, RejectsAGoalFacingOffTheRoute) {
  const route::RouteMap map = load_map("etl1975.map");
  for (bool global : {true, false}) {
    Planner p(map, {}, config(PlanMode::Full, global), fixed_clock);
    for (const State goal : {State{0, 3, Dir::N}, State{0, 3, Dir::S}, State{18, 12, Dir::E}}) {
      const auto err = p.start(kStart, goal);
      ASSERT_TRUE(err) << route::to_string(goal);
      EXPECT_NE(err->find("goal " + route::to_string(goal) + " faces off the route"), std::string::npos) << *err;
    }
    // Facing N at (3,3) there is no route ahead, but the robot arrives so from (3,4).
    for (const State goal : {State{3, 3, Dir::N}, State{0, 3, Dir::W}, State{18, 12, Dir::S}, State{18, 12, Dir::N}}) {
      EXPECT_FALSE(p.start(kStart, goal)) << route::to_string(goal);
      SimExecutor world(map, {}, kStart);
      EXPECT_EQ(drive(p, world, 100).status, PlannerStatus::AtGoal) << route::to_string(goal);
    }
  }
}

TEST(Planner, UnknownIdsAreRefusedAndEarlyReportsHeldUntilTheirTurn) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  const auto cmds = p.request_actions(100);
  ASSERT_EQ(cmds.size(), 4u);
  SimExecutor world(map, {}, kStart);
  std::vector<route::ExecReport> reports;
  for (const auto& c : cmds) reports.push_back(world.execute(c));
  EXPECT_EQ(p.on_exec_report(999, {}), Planner::ReportResult::UnknownId);
  // Issue 16, campaign seed 104: a planning host started again heard #2's and #4's
  // reports before #1's; it refused them, the link never sent them again, and the run
  // stalled with the robot at the goal. Now they wait and are taken in DEQ_E's order.
  EXPECT_EQ(p.on_exec_report(cmds[1].id, reports[1]), Planner::ReportResult::Held);
  EXPECT_EQ(p.on_exec_report(cmds[3].id, reports[3]), Planner::ReportResult::Held);
  EXPECT_EQ(p.on_exec_report(cmds[1].id, reports[1]), Planner::ReportResult::Held) << "a repeat is held once";
  EXPECT_EQ(p.pss().deq_e().size(), 4u);
  ASSERT_EQ(p.on_exec_report(cmds[0].id, reports[0]), Planner::ReportResult::Accepted);
  EXPECT_EQ(p.pss().deq_e().size(), 2u) << "#1 and the held #2 taken; #4 waits for #3";
  EXPECT_EQ(p.present_state(), cmds[1].target);
  ASSERT_EQ(p.on_exec_report(cmds[2].id, reports[2]), Planner::ReportResult::Accepted);
  EXPECT_TRUE(p.pss().deq_e().empty());
  EXPECT_EQ(p.present_state(), cmds[3].target);
}

// Issue 9: a go-ahead refused because its decision point was not ahead of the robot has
// its own reason (it used to arrive as a timeout). It says nothing about the route: no
// finding, and the planner re-plans from where the executor says the robot stands.
TEST(Planner, TargetNotAheadIsItsOwnReasonAndRecordsNoFinding) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  const auto cmds = p.request_actions(100);
  ASSERT_EQ(cmds.size(), 4u);
  route::ExecReport refused;
  refused.ok = false;
  refused.reason = route::FailReason::TargetNotAhead;
  refused.last_decision_point = {3, 3};
  refused.heading = Dir::S;
  ASSERT_EQ(p.on_exec_report(cmds[0].id, refused), Planner::ReportResult::Accepted);
  const auto execs = events_of(p, TraceType::Exec);
  ASSERT_EQ(execs.size(), 1u);
  EXPECT_EQ(execs[0].report.reason, route::FailReason::TargetNotAhead);
  EXPECT_NE(to_text(execs[0]).find("target-not-ahead"), std::string::npos) << to_text(execs[0]);
  EXPECT_TRUE(p.history().entries().empty());
  EXPECT_FALSE(p.model().blocked({3, 4}));
  EXPECT_EQ(p.status(), PlannerStatus::Planning);
  EXPECT_EQ(p.present_state(), kStart);
  ASSERT_FALSE(events_of(p, TraceType::Replan).empty());
  EXPECT_NE(events_of(p, TraceType::Replan).back().note.find("target-not-ahead"), std::string::npos);
}

TEST(Planner, GarbageReportFieldsFallBackToThePlan) {
  // Reports come over the link: fields out of range must not crash or corrupt the model.
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  const auto cmds = p.request_actions(100);
  ASSERT_EQ(cmds.size(), 4u);
  route::ExecReport bad;
  bad.ok = false;
  bad.reason = static_cast<route::FailReason>(200);
  bad.last_decision_point = {-40, 9000};
  bad.heading = static_cast<Dir>(9);
  bad.distance_since_dp_m = std::numeric_limits<double>::quiet_NaN();
  ASSERT_EQ(p.on_exec_report(cmds[0].id, bad), Planner::ReportResult::Accepted);
  const auto est = events_of(p, TraceType::Estimate);
  ASSERT_EQ(est.size(), 1u);
  EXPECT_EQ(est[0].estimate->from, kStart);  // the plan's start state
  EXPECT_LE(est[0].estimate->along_lo, 0);
  EXPECT_GE(est[0].estimate->along_hi, 0);
  // NaN odometry is no position: the planner re-localises and records nothing.
  EXPECT_FALSE(est[0].estimate->trusted);
  EXPECT_TRUE(p.history().entries().empty());
  EXPECT_EQ(p.status(), PlannerStatus::Planning);
  EXPECT_FALSE(to_json(p.trace()).empty());
  EXPECT_FALSE(to_text(p.trace().back()).empty());
}

// A failure whose position the executor cannot vouch for is never written into the
// history map (it would outlive the run); the planner still re-plans from its estimate.
TEST(Planner, AnUntrustedFailureRecordsNoFinding) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  const auto cmds = p.request_actions(100);
  ASSERT_EQ(cmds.size(), 4u);
  SimExecutor world(map, {{7, 9}}, kStart);
  ASSERT_EQ(p.on_exec_report(cmds[0].id, world.execute(cmds[0])), Planner::ReportResult::Accepted);
  ASSERT_EQ(p.on_exec_report(cmds[1].id, world.execute(cmds[1])), Planner::ReportResult::Accepted);
  route::ExecReport r = world.execute(cmds[2]);
  ASSERT_FALSE(r.ok);
  r.position_trusted = false;
  ASSERT_EQ(p.on_exec_report(cmds[2].id, r), Planner::ReportResult::Accepted);
  EXPECT_TRUE(p.history().entries().empty());
  EXPECT_TRUE(events_of(p, TraceType::History).empty());
  const auto est = events_of(p, TraceType::Estimate);
  ASSERT_EQ(est.size(), 1u);
  EXPECT_FALSE(est[0].estimate->trusted);
  EXPECT_EQ(p.present_state(), world.robot()) << "planning goes on from the executor's guess";
  EXPECT_EQ(p.status(), PlannerStatus::Planning);
}

// Issue 32: a go-ahead refused as target-not-ahead from the same estimate records no
// finding and leaves the model as it was, so re-planning handed out the same go-ahead
// for ever (without --ask-operator nothing counted the repetitions). Now the run ends
// after config.tries_without_change such failures, with a reason naming the state and
// the action.
TEST(Liveness, AGoAheadRefusedForEverEndsWithAReasonNamingIt) {
  const route::RouteMap map = load_map("etl1975.map");
  for (const PlanMode mode : {PlanMode::Full, PlanMode::Stream}) {
    Planner p(map, {}, config(mode), fixed_clock);
    ASSERT_FALSE(p.start(kStart, kGoal));
    SimExecutor world(map, {}, kStart);
    world.set_faults([](const Command&, State robot) {
      return robot == kStart ? SimFault{SimFault::Kind::RefuseGoAhead} : SimFault{};
    });
    const SimRun run = drive(p, world, mode == PlanMode::Full ? 100 : 1, {}, 1000);
    ASSERT_TRUE(run.error.empty()) << run.error;
    EXPECT_EQ(run.status, PlannerStatus::Unreachable);
    EXPECT_EQ(run.executed.size(), PlannerConfig{}.tries_without_change);
    EXPECT_NE(p.unreachable_reason().find("go-ahead from S(3,3,S) failed 3 times (last target-not-ahead)"),
              std::string::npos)
        << p.unreachable_reason();
    EXPECT_TRUE(p.history().entries().empty()) << "a refusal says nothing about the route";
    EXPECT_EQ(p.present_state(), kStart);
  }
}

// The tries are for transients: a go-ahead refused twice and then let through is the run
// of §3.1 with two failures more.
TEST(Liveness, ARefusalThatPassesIsRetried) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  SimExecutor world(map, {}, kStart);
  int refusals = 2;
  world.set_faults([&](const Command& c, State) {
    return c.action == Action::GoAhead && refusals-- > 0 ? SimFault{SimFault::Kind::RefuseGoAhead} : SimFault{};
  });
  const SimRun run = drive(p, world, 100);
  ASSERT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status, PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), kGoal);
  EXPECT_EQ(run.executed.size(), 4u + 2u);
}

// Something new starts the count afresh: the operator's instruction (a cell the plan does
// not use) after two refusals gives the go-ahead its three tries again.
TEST(Liveness, AModelChangeStartsTheCountAfresh) {
  const route::RouteMap map = load_map("etl1975.map");
  Planner p(map, {}, config(), fixed_clock);
  ASSERT_FALSE(p.start(kStart, kGoal));
  SimExecutor world(map, {}, kStart);
  world.set_faults([](const Command&, State robot) {
    return robot == kStart ? SimFault{SimFault::Kind::RefuseGoAhead} : SimFault{};
  });
  bool instructed = false;
  const SimRun run = drive(p, world, 100, [&](std::size_t executed) {
    if (executed == 2 && !instructed) {
      instructed = true;
      p.interrupt({RouteOperatorEntry::Instruct{CellInstruction{{15, 14}, true}}});
    }
  }, 1000);
  ASSERT_TRUE(run.error.empty()) << run.error;
  ASSERT_TRUE(instructed);
  EXPECT_EQ(run.status, PlannerStatus::Unreachable);
  EXPECT_EQ(run.executed.size(), 2u + 3u);
  EXPECT_NE(p.unreachable_reason().find("go-ahead from S(3,3,S) failed 3 times"), std::string::npos)
      << p.unreachable_reason();
}
}  // namespace
}  // namespace rig::planning
