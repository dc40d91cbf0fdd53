// The operator command parser: every command's canonical text parses back to itself, and
// bad input is refused with a message naming what is wrong.
#include <gtest/gtest.h>

#include "planning_host/operator_command.hpp"

namespace rig::planning {
namespace {

OperatorCommand ok(std::string_view text) {
  auto r = parse_operator_command(text);
  EXPECT_TRUE(std::holds_alternative<OperatorCommand>(r)) << text << ": " << std::get<std::string>(r);
  return std::holds_alternative<OperatorCommand>(r) ? std::get<OperatorCommand>(r) : OperatorCommand{};
}

std::string error(std::string_view text) {
  auto r = parse_operator_command(text);
  EXPECT_TRUE(std::holds_alternative<std::string>(r)) << text << " parsed";
  return std::holds_alternative<std::string>(r) ? std::get<std::string>(r) : std::string();
}

TEST(OperatorCommand, ParsesEveryCommand) {
  EXPECT_EQ(ok("status").verb, OperatorVerb::Status);
  EXPECT_EQ(ok("pause").verb, OperatorVerb::Pause);
  EXPECT_EQ(ok("  resume \n").verb, OperatorVerb::Resume);
  const auto b = ok("block 9,9");
  EXPECT_EQ(b.verb, OperatorVerb::Block);
  EXPECT_EQ(b.cell.x, 9);
  EXPECT_EQ(b.cell.y, 9);
  EXPECT_EQ(ok("unblock 7,9").verb, OperatorVerb::Unblock);
  const auto g = ok("goal 9,15,E");
  EXPECT_EQ(g.verb, OperatorVerb::Goal);
  EXPECT_EQ(g.goal, (route::State{9, 15, route::Dir::E}));
  EXPECT_EQ(ok("criterion euclidean").name, "euclidean");
  EXPECT_EQ(ok("rule remove turn-around").verb, OperatorVerb::RuleRemove);
  EXPECT_EQ(ok("rule restore turn-left").verb, OperatorVerb::RuleRestore);
  EXPECT_EQ(ok("cancel").verb, OperatorVerb::Cancel);
  EXPECT_EQ(ok("mode stream").name, "stream");
  const auto a = ok("answer 3 retry");
  EXPECT_EQ(a.question, 3u);
  EXPECT_EQ(a.name, "retry");
  EXPECT_EQ(ok("answer 2 clear=7,9").name, "clear=7,9");
  EXPECT_EQ(ok("quit").verb, OperatorVerb::Quit);
}

TEST(OperatorCommand, CanonicalTextRoundTrips) {
  for (const char* t : {"status", "quit", "answer 1 5,9,E", "pause", "resume", "block 9,9", "unblock 0,12", "goal 15,9,E", "criterion fewest-turns",
                        "rule remove go-ahead", "rule restore turn-right", "cancel", "mode full", "answer 12 give-up"}) {
    const auto c = ok(t);
    EXPECT_EQ(to_text(c), t);
  }
}

TEST(OperatorCommand, BadInputIsNamed) {
  EXPECT_NE(error("").find("empty command"), std::string::npos);
  EXPECT_NE(error("fly 1,2").find("unknown command 'fly'"), std::string::npos);
  EXPECT_NE(error("block 9").find("'X,Y' expected, got '9'"), std::string::npos);
  EXPECT_NE(error("block").find("expected 'block X,Y', got 0 arguments"), std::string::npos);
  EXPECT_NE(error("block 1,2 3,4").find("got 2 arguments"), std::string::npos);
  EXPECT_NE(error("goal 9,15").find("'X,Y,D'"), std::string::npos);
  EXPECT_NE(error("goal 9,15,Q").find("got '9,15,Q'"), std::string::npos);
  EXPECT_NE(error("criterion fastest").find("unknown 'fastest'"), std::string::npos);
  EXPECT_NE(error("rule remove fly").find("no standard rule 'fly'"), std::string::npos);
  EXPECT_NE(error("rule drop go-ahead").find("rule remove NAME"), std::string::npos);
  EXPECT_NE(error("mode fast").find("one of full, stream"), std::string::npos);
  EXPECT_NE(error("answer x retry").find("got 'x'"), std::string::npos);
  EXPECT_NE(error("answer 0 retry").find("N >= 1"), std::string::npos);
  EXPECT_NE(error("pause now").find("takes no arguments"), std::string::npos);
  EXPECT_NE(error("block 9,9\x01").find("control"), std::string::npos);
  EXPECT_NE(error("pause\xc3\xa9").find("non-ASCII"), std::string::npos);
  EXPECT_NE(error(std::string(kMaxOperatorCommandBytes + 1, 'a')).find("command too long"), std::string::npos);
}

// A fleet's command names its robot first (fleet-serve routes it, FleetServer::operate).
TEST(OperatorCommand, AFleetsRobotIsNamedFirst) {
  const auto p = ok("a: pause");
  EXPECT_EQ(p.robot, "a");
  EXPECT_EQ(p.verb, OperatorVerb::Pause);
  EXPECT_EQ(ok("robot-2:goal 3,15,N").robot, "robot-2");
  EXPECT_EQ(ok("robot-2:goal 3,15,N").goal, (route::State{3, 15, route::Dir::N}));
  EXPECT_EQ(ok("  b:   block 9,9").cell, (route::Cell{9, 9}));
  EXPECT_EQ(ok("pause").robot, "");
  for (const char* t : {"a: pause", "c: goal 3,15,N", "b: block 9,9", "a: answer 1 5,9,E", "x.1: status"})
    EXPECT_EQ(to_text(ok(t)), t);
  EXPECT_EQ(ok("a: pause"), ok("a:pause"));
  EXPECT_FALSE(ok("a: pause") == ok("b: pause"));
  EXPECT_EQ(error(": pause"), "robot name expected before ':', got none");
  EXPECT_EQ(error("a!: pause"), "robot name 'a!': letters, digits, '_', '-', '.' only");
  EXPECT_EQ(error("a: pause now"), "robot a: pause: takes no arguments, got 'now'");
  EXPECT_NE(error("a: fly").find("robot a: unknown command 'fly'"), std::string::npos);
  EXPECT_NE(error("a:").find("robot a: empty command"), std::string::npos);
}

TEST(OperatorCommand, OnlyStatusLeavesThePlanAlone) {
  EXPECT_FALSE(changes_plan(OperatorVerb::Status));
  for (auto v : {OperatorVerb::Pause, OperatorVerb::Block, OperatorVerb::Goal, OperatorVerb::Cancel, OperatorVerb::Answer})
    EXPECT_TRUE(changes_plan(v));
}

}  // namespace
}  // namespace rig::planning
