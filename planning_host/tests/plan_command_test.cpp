// `planning_host plan`: exit status, messages, --trace-json, --history.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "planning_host/plan_command.hpp"

namespace rig::planning {
namespace {

struct Outcome {
  int status;
  std::string out, err;
};

Outcome run(std::vector<std::string> args) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int status = run_plan_command(args);
  return {status, ::testing::internal::GetCapturedStdout(), ::testing::internal::GetCapturedStderr()};
}

std::string etl() { return std::string(RIG_MAPS_DIR) + "/etl1975.map"; }
std::string tmp(const std::string& name) { return ::testing::TempDir() + "/plan_command_test_" + name; }

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int count(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (auto p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + 1)) ++n;
  return n;
}

TEST(PlanCommand, GoldenRunExitsZeroAndWritesEveryEventType) {
  const std::string json = tmp("golden.json");
  const Outcome o = run({"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--block", "7,9", "--trace-json", json});
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("goal reached: S(15,9,E)"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("S(?,9,E)"), std::string::npos);
  const std::string j = slurp(json);
  ASSERT_FALSE(j.empty());
  EXPECT_EQ(j.front(), '[');
  for (const char* type : {"possibilities", "deq_p_push", "transfer", "exec", "estimate", "history", "replan", "goal"})
    EXPECT_GT(count(j, std::string("\"type\":\"") + type + "\""), 0) << type;
  EXPECT_EQ(count(j, "\"result\":\"fail\""), 1);
  EXPECT_EQ(count(j, "\"type\":\"goal\""), 1);
}

TEST(PlanCommand, BacktrackEventsInTheJson) {
  const std::string map = tmp("deadend.map"), json = tmp("deadend.json");
  std::ofstream(map) << "......###\n........#\n......#.#\n#########\n";
  const Outcome o = run({"--map", map, "--from", "0,3,E", "--to", "6,0,W", "--no-global", "--trace-json", json});
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_GT(count(slurp(json), "\"type\":\"backtrack\""), 0);
}

TEST(PlanCommand, UnreachableExitsTwoWithTheReason) {
  const Outcome o = run({"--map", etl(), "--from", "3,3,S", "--to", "18,12,S", "--block", "18,10", "--quiet"});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.out.find("goal unreachable: no route"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("(18,10)"), std::string::npos) << o.out;
}

TEST(PlanCommand, MalformedMapNamesFileLineColumn) {
  const std::string map = tmp("bad.map");
  std::ofstream(map) << "; comment\n..#..\n..#x.\n";
  const Outcome o = run({"--map", map, "--from", "2,1,S", "--to", "2,2,S"});
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find(map + ":3:4: unexpected character 'x'"), std::string::npos) << o.err;
}

TEST(PlanCommand, BadArgumentsNameThemselves) {
  struct Case {
    std::vector<std::string> args;
    std::string mentions;
  };
  const std::vector<Case> cases = {
      {{"--map", etl(), "--from", "3,3", "--to", "15,9,E"}, "--from '3,3'"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,Q"}, "--to '15,9,Q'"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--mode", "fast"}, "--mode 'fast'"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--block", "x"}, "--block 'x'"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--block", "99,9"}, "--block 99,9"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--frobnicate"}, "--frobnicate"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--criterion", "vibes"}, "--criterion 'vibes'"},
      {{"--from", "3,3,S", "--to", "15,9,E"}, "--map is required"},
      {{"--map", etl(), "--from", "0,0,S", "--to", "15,9,E"}, "start S(0,0,S)"},
      {{"--map", etl(), "--from", "3,3,S", "--to", "5,3,E"}, "not a decision point"},
      // (0,3) ends the line y = 3: nothing runs N-S there, so the robot never faces N.
      {{"--map", etl(), "--from", "3,3,S", "--to", "0,3,N"}, "goal S(0,3,N) faces off the route"},
      {{"--map", "/nonexistent/x.map", "--from", "3,3,S", "--to", "15,9,E"}, "/nonexistent/x.map"},
      {{"--map", etl(), "--from", "3,3,S", "--to"}, "--to needs a value"},
  };
  for (const auto& c : cases) {
    const Outcome o = run(c.args);
    EXPECT_EQ(o.status, 1) << c.mentions;
    EXPECT_NE(o.err.find(c.mentions), std::string::npos) << "stderr: " << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
  }
}

TEST(PlanCommand, HistoryFileMakesTheSecondRunAvoidTheBlockage) {
  const std::string hist = tmp("history.txt");
  std::remove(hist.c_str());
  const std::vector<std::string> args = {"--map", etl(), "--from", "3,3,S", "--to", "15,9,E",
                                         "--block", "7,9", "--history", hist, "--quiet"};
  Outcome first = run(args);
  EXPECT_EQ(first.status, 0) << first.err;
  EXPECT_NE(slurp(hist).find("blocked 7 9 from=3,9,E"), std::string::npos) << slurp(hist);
  Outcome second = run(args);
  EXPECT_EQ(second.status, 0);
  EXPECT_NE(second.out.find("after 6 actions, 18 cells travelled"), std::string::npos) << second.out;
  // A corrupt history file is bad input, named by file and line.
  std::ofstream(hist) << "blocked seven 9\n";
  Outcome bad = run(args);
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find(hist + ":1:"), std::string::npos) << bad.err;
}

TEST(PlanCommand, OperatorInterruptsEnterDeqPAndAreTakenIn) {
  const std::string json = tmp("operator.json");
  // After two actions the operator reports (7,9) impassable: the robot never runs into it.
  const Outcome o = run({"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--block", "7,9",
                         "--interrupt", "2:block=7,9", "--trace-json", json});
  EXPECT_EQ(o.status, 0) << o.err;
  const std::string j = slurp(json);
  EXPECT_EQ(count(j, "\"type\":\"operator\""), 2);
  EXPECT_EQ(count(j, "\"result\":\"fail\""), 0);
  EXPECT_EQ(count(j, "\"source\":\"operator\""), 1);
  const Outcome bad = run({"--map", etl(), "--from", "3,3,S", "--to", "15,9,E", "--interrupt", "2:paint=red"});
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("--interrupt '2:paint=red'"), std::string::npos) << bad.err;
}

TEST(PlanCommand, HelpExitsZero) {
  const Outcome o = run({"--help"});
  EXPECT_EQ(o.status, 0);
  EXPECT_NE(o.out.find("usage: planning_host plan"), std::string::npos);
  EXPECT_NE(o.out.find("Exit status"), std::string::npos);
}

}  // namespace
}  // namespace rig::planning
