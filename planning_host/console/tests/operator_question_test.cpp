// Abnormal states ask the operator (--ask-operator): the question, its candidate answers,
// the wait (nothing handed out, requests held), the answer the planner then uses, the
// refusals, and the journal (a restarted planning host asks again and replays the answer).
// The failures are the paper's §3.1: the go-ahead from S(3,9,E) stops 1.42 m along at
// (7,9), estimated S(?,9,E) x in [5,7].
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "planning_host/console/console_view.hpp"

namespace rig::planning {
namespace {

route::RouteMap etl() { return std::get<route::RouteMap>(route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map")); }
constexpr route::State kStart{3, 3, route::Dir::S}, kGoal{15, 9, route::Dir::E};

OperatorCommand cmd(std::string_view text) { return std::get<OperatorCommand>(parse_operator_command(text)); }

PlannerConfig asking(bool ask) {
  PlannerConfig c;
  c.ask_operator = ask;
  return c;
}

struct Rig {
  Planner planner;
  PlannerLinkServer server;
  std::optional<std::string> begun;
  explicit Rig(bool ask, PlanJournal* journal = nullptr, const std::vector<JournalEvent>& replay = {})
      : planner(etl(), HistoryMap{}, asking(ask), [] { return std::string("2026-12-17T00:00:00Z"); }),
        server(planner, journal, nullptr), begun(server.begin(kStart, kGoal, replay)) {}
  void request(std::uint8_t n) { server.on_message(link::ActionRequestMsg{.want = n, .free_slots = n}); }
  // §3.1 up to the failure: S(3,3,S) -> S(3,9,S) -> S(3,9,E), then stopped 142 cm east.
  void drive_into_7_9() {
    request(8);
    server.on_message(link::ExecReportMsg{.action_id = 1, .dp_dy = 6, .heading = route::Dir::S});
    server.on_message(link::ExecReportMsg{.action_id = 2, .heading = route::Dir::E});
    server.on_message(link::ExecReportMsg{.action_id = 3, .reason = route::FailReason::Obstacle,
                                          .heading = route::Dir::E, .displacement_cm = 142});
  }
  std::vector<const TraceEvent*> events(TraceType t) const {
    std::vector<const TraceEvent*> out;
    for (const auto& e : planner.trace()) if (e.type == t) out.push_back(&e);
    return out;
  }
};

bool blocked_in_history(const Planner& p, route::Cell c) {
  const auto& h = p.history().entries();
  return std::any_of(h.begin(), h.end(), [&](const HistoryEntry& e) { return e.cell == c; });
}

TEST(AskOperator, WithoutItTheFailureIsDecidedAlone) {
  Rig r(false);
  r.drive_into_7_9();
  EXPECT_FALSE(r.planner.open_question());
  EXPECT_TRUE(r.events(TraceType::Question).empty());
  EXPECT_EQ(r.planner.present_state(), (route::State{6, 9, route::Dir::E}));  // the best estimate
  EXPECT_TRUE(blocked_in_history(r.planner, {7, 9}));
}

TEST(AskOperator, WideEstimateWaitsForTheAnswerAndUsesIt) {
  Rig r(true);
  ASSERT_FALSE(r.begun);
  r.drive_into_7_9();
  const auto& q = r.planner.open_question();
  ASSERT_TRUE(q);
  EXPECT_EQ(q->id, 1u);
  EXPECT_EQ(q->kind, "wide-estimate");
  EXPECT_EQ(q->choices, (std::vector<std::string>{"5,9,E", "6,9,E", "7,9,E", "give-up"}));
  EXPECT_EQ(q->automatic, "6,9,E");
  EXPECT_TRUE(r.planner.history().entries().empty());  // the finding waits for the answer
  // While it is open: the queued action is retracted, nothing new is handed out.
  EXPECT_EQ(r.planner.pending_cancellations(), (std::vector<std::uint32_t>{4}));
  r.server.on_message(link::CancelConfirmMsg{.first_action_id = 4, .count = 1, .cancelled = 1});
  EXPECT_EQ(r.server.handed(), 0u);
  r.request(8);
  r.server.pump(0);
  EXPECT_EQ(r.server.handed(), 0u);
  // Refusals name why.
  EXPECT_NE(r.server.operate(cmd("answer 1 4,9,E")).text.find("not an answer to question 1 (choices: 5,9,E, 6,9,E"),
            std::string::npos);
  EXPECT_NE(r.server.operate(cmd("answer 2 5,9,E")).text.find("question 2 is not open (question 1 is)"), std::string::npos);
  EXPECT_NE(r.server.operate(cmd("goal 3,15,S")).text.find("answer it first"), std::string::npos);
  // The operator places the robot at (5,9), not the planner's (6,9): the finding is (6,9).
  const auto a = r.server.operate(cmd("answer 1 5,9,E"));
  EXPECT_TRUE(a.accepted) << a.text;
  EXPECT_FALSE(r.planner.open_question());
  EXPECT_EQ(r.planner.present_state(), (route::State{5, 9, route::Dir::E}));
  EXPECT_TRUE(blocked_in_history(r.planner, {6, 9}));
  EXPECT_FALSE(blocked_in_history(r.planner, {7, 9}));
  ASSERT_EQ(r.events(TraceType::Answer).size(), 1u);
  EXPECT_EQ(r.events(TraceType::Answer)[0]->note, "5,9,E");
  EXPECT_EQ(r.events(TraceType::Answer)[0]->state, (route::State{5, 9, route::Dir::E}));
  const auto replans = r.events(TraceType::Replan);
  EXPECT_EQ(replans.back()->state, (route::State{5, 9, route::Dir::E}));
  r.server.pump(0);
  EXPECT_GT(r.server.handed(), 0u);  // the held request is served after the answer
  EXPECT_NE(r.server.operate(cmd("answer 1 5,9,E")).text.find("no question is open"), std::string::npos);
}

TEST(AskOperator, GiveUpEndsTheRunUnreachable) {
  Rig r(true);
  r.drive_into_7_9();
  EXPECT_TRUE(r.server.operate(cmd("answer 1 give-up")).accepted);
  EXPECT_EQ(r.planner.status(), PlannerStatus::Unreachable);
  EXPECT_NE(r.planner.unreachable_reason().find("the operator gave up"), std::string::npos);
  EXPECT_TRUE(r.server.finished());
}

TEST(AskOperator, UnreachableGoalOffersToClearAFinding) {
  Rig r(true);
  // (16,9) leads only to a dead end: with (14,9), (15,8) and (15,10) impassable the goal
  // cannot be reached.
  for (const char* c : {"block 14,9", "block 15,8"}) ASSERT_TRUE(r.server.operate(cmd(c)).accepted) << c;
  EXPECT_FALSE(r.planner.open_question());
  ASSERT_TRUE(r.server.operate(cmd("block 15,10")).accepted);
  const auto& q = r.planner.open_question();
  ASSERT_TRUE(q);
  EXPECT_EQ(q->kind, "unreachable");
  EXPECT_EQ(q->automatic, "give-up");
  EXPECT_EQ(q->choices, (std::vector<std::string>{"give-up", "retry", "clear=14,9", "clear=15,8", "clear=15,10"}));
  EXPECT_EQ(r.planner.status(), PlannerStatus::Planning);  // not over: it waits
  // retry on the same knowledge asks again, as question 2.
  EXPECT_TRUE(r.server.operate(cmd("answer 1 retry")).accepted);
  ASSERT_TRUE(r.planner.open_question());
  EXPECT_EQ(r.planner.open_question()->id, 2u);
  EXPECT_TRUE(r.server.operate(cmd("answer 2 clear=14,9")).accepted);
  EXPECT_FALSE(r.planner.open_question());
  EXPECT_FALSE(r.planner.model().blocked({14, 9}));
  r.request(8);
  r.server.pump(0);
  EXPECT_GT(r.server.handed(), 0u);
  EXPECT_EQ(r.planner.status(), PlannerStatus::Planning);
}

TEST(AskOperator, WithoutItAnUnreachableGoalEndsTheRun) {
  Rig r(false);
  for (const char* c : {"block 14,9", "block 15,8", "block 15,10"}) r.server.operate(cmd(c));
  EXPECT_EQ(r.planner.status(), PlannerStatus::Unreachable);
  EXPECT_FALSE(r.planner.open_question());
}

TEST(AskOperator, QuestionAndAnswerAreJournalledAndReplayed) {
  const std::string path = ::testing::TempDir() + "/operator_question_test.journal";
  std::remove(path.c_str());
  std::size_t trace_size = 0;
  {
    PlanJournal j;
    std::vector<JournalEvent> none;
    ASSERT_FALSE(j.open(path, none));
    Rig r(true, &j);
    r.drive_into_7_9();
    ASSERT_TRUE(r.server.operate(cmd("answer 1 5,9,E")).accepted);
    trace_size = r.planner.trace().size();
  }
  PlanJournal j;
  std::vector<JournalEvent> replay;
  ASSERT_FALSE(j.open(path, replay));
  const auto question = std::find_if(replay.begin(), replay.end(), [](const JournalEvent& e) { return e.kind == JournalEvent::Kind::Question; });
  ASSERT_NE(question, replay.end());
  EXPECT_EQ(question->n, 1u);
  EXPECT_EQ(question->text, "wide-estimate: 5,9,E 6,9,E 7,9,E give-up");
  EXPECT_EQ(replay.back().text, "answer 1 5,9,E");
  Rig again(true, &j, replay);
  ASSERT_FALSE(again.begun) << *again.begun;
  EXPECT_EQ(again.planner.trace().size(), trace_size);
  EXPECT_EQ(again.planner.present_state(), (route::State{5, 9, route::Dir::E}));
  EXPECT_TRUE(blocked_in_history(again.planner, {6, 9}));
  EXPECT_FALSE(again.planner.open_question());
  // A planning host restarted without --ask-operator cannot replay the question: named.
  PlanJournal j2;
  std::vector<JournalEvent> replay2;
  ASSERT_FALSE(j2.open(path, replay2));
  Rig mismatch(false, &j2, replay2);
  ASSERT_TRUE(mismatch.begun);
  EXPECT_NE(mismatch.begun->find("question 1 was asked in the journalled run but not on replay"), std::string::npos);
}

TEST(AskOperator, ASecondFailureSettingOutFromOnePlaceIsAQuestion) {
  Planner p(etl(), HistoryMap{}, asking(true), [] { return std::string("2026-12-17T00:00:00Z"); });
  ASSERT_FALSE(p.start(kStart, kGoal));
  // The first go-ahead takes the robot to S(3,9,S); there the turn-left fails in place
  // (a turn's failure is placed exactly: one cell, decided alone), then the go-ahead south
  // the planner tries next fails at once: the second failure setting out from (3,9).
  const auto go = p.request_actions(1);
  ASSERT_EQ(go.size(), 1u);
  p.on_exec_report(go[0].id, {.last_decision_point = {3, 9}, .heading = route::Dir::S});
  for (int round = 0; round < 2; ++round) {
    auto next = p.request_actions(1);
    ASSERT_EQ(next.size(), 1u) << "round " << round;
    EXPECT_EQ(next[0].action, round == 0 ? route::Action::TurnLeft : route::Action::GoAhead) << "round " << round;
    p.on_exec_report(next[0].id, {.ok = false, .reason = route::FailReason::Obstacle, .last_decision_point = {3, 9},
                                  .heading = next[0].state.dir});
    EXPECT_EQ(p.present_state().cell(), (route::Cell{3, 9})) << "round " << round;
    if (round == 0) {
      EXPECT_FALSE(p.open_question()) << "one failure at a place is decided alone";
      for (auto id : p.pending_cancellations()) p.on_cancel_confirmed(id);
    }
  }
  const auto& q = p.open_question();
  ASSERT_TRUE(q);
  EXPECT_EQ(q->kind, "repeated-failure");
  EXPECT_EQ(q->choices, (std::vector<std::string>{"3,9,S", "3,10,S", "give-up"}));
  EXPECT_FALSE(p.answer(q->id, "3,9,S"));
  EXPECT_FALSE(p.open_question());
  EXPECT_EQ(p.present_state(), (route::State{3, 9, route::Dir::S}));
  EXPECT_EQ(p.status(), PlannerStatus::Planning);
}

// serve --interactive: at the goal a new goal starts the next run (the control host's
// request, held while the run was over, is served); quit only in an interactive run.
TEST(Interactive, NextGoalAfterTheGoalAndQuit) {
  Rig r(false);
  EXPECT_NE(r.server.operate(cmd("quit")).text.find("not interactive"), std::string::npos);
  r.server.set_interactive(true);
  ASSERT_TRUE(r.server.operate(cmd("goal 3,9,S")).accepted);  // one go-ahead away
  r.request(8);
  ASSERT_EQ(r.server.handed(), 1u);
  r.server.on_message(link::ExecReportMsg{.action_id = 1, .dp_dy = 6, .heading = route::Dir::S});
  EXPECT_EQ(r.planner.status(), PlannerStatus::AtGoal);
  EXPECT_TRUE(r.server.finished());
  r.request(8);  // the control host asks while the run is over: held
  EXPECT_EQ(r.server.handed(), 0u);
  ASSERT_TRUE(r.server.operate(cmd("goal 3,15,S")).accepted);
  r.server.pump(0);
  EXPECT_GT(r.server.handed(), 0u);
  EXPECT_FALSE(r.server.finished());
  const auto q = r.server.operate(cmd("quit"));
  EXPECT_TRUE(q.accepted) << q.text;
  EXPECT_TRUE(r.server.quit_requested());
}

}  // namespace
}  // namespace rig::planning
