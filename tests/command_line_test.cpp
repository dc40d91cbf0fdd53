// Every command's option parser (util/cli.hpp): `--help` exits 0 and describes the
// options; an unknown option exits with the command's usage-error status and names the
// option on one line of stderr. Runs the built binaries; no CAN interface is opened.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

struct CommandRun {
  int status = -1;
  std::string out, err;
};

CommandRun run(const std::string& command) {
  const std::string err_path = ::testing::TempDir() + "command_line_test_err_" + std::to_string(::getpid());
  CommandRun r;
  std::FILE* p = ::popen((command + " 2>" + err_path).c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) r.out += buf;
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::stringstream err;
  err << std::ifstream(err_path).rdbuf();
  r.err = err.str();
  std::remove(err_path.c_str());
  return r;
}

struct Command {
  std::string line;         // binary and subcommand
  int usage_error_status;   // what a bad option exits with (each command's own, unchanged)
  std::string an_option;    // one option --help must list
};

void expect_help_and_unknown_option(const Command& c) {
  const CommandRun help = run(c.line + " --help");
  EXPECT_EQ(help.status, 0) << c.line << "\n" << help.err;
  EXPECT_NE(help.out.find("usage:"), std::string::npos) << c.line << "\n" << help.out;
  EXPECT_NE(help.out.find(c.an_option), std::string::npos) << c.line << "\n" << help.out;
  const CommandRun bad = run(c.line + " --no-such-option 2");
  EXPECT_EQ(bad.status, c.usage_error_status) << c.line;
  EXPECT_NE(bad.err.find("--no-such-option"), std::string::npos) << c.line << "\n" << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << c.line << " one line:\n" << bad.err;
}

TEST(CommandLine, PlanningHost) {
  for (const Command& c : {Command{RIG_PLANNING_HOST, 1, "serve"},
                           Command{std::string(RIG_PLANNING_HOST) + " plan", 1, "--interrupt N:ENTRY"},
                           Command{std::string(RIG_PLANNING_HOST) + " serve", 1, "--journal FILE"},
                           Command{std::string(RIG_PLANNING_HOST) + " learn", 2, "--load-rules FILE"},
                           Command{RIG_PLANNER_BENCH, 1, "--blockages N"},
                           Command{RIG_LEARN_BENCH, 2, "--out FILE"}})
    expect_help_and_unknown_option(c);
  EXPECT_EQ(run(std::string(RIG_PLANNING_HOST) + " frobnicate").status, 1);
  EXPECT_EQ(run(RIG_PLANNING_HOST).status, 1);
}

TEST(CommandLine, ControlHost) {
  for (const Command& c : {Command{RIG_CONTROL_HOST, 1, "run"},
                           Command{std::string(RIG_CONTROL_HOST) + " run", 1, "--camera WxH"},
                           Command{std::string(RIG_CONTROL_HOST) + " serve", 1, "--core FILE"},
                           Command{RIG_CONTROL_HOST_BENCH, 1, "--ticks N"}})
    expect_help_and_unknown_option(c);
}

TEST(CommandLine, FirmwareSim) {
  for (const Command& c : {Command{RIG_ROBOT, 1, "--event WHEN:WHAT"}, Command{RIG_WORLD, 1, "--timeout MS"}})
    expect_help_and_unknown_option(c);
}

TEST(CommandLine, Tools) {
  for (const Command& c : {Command{RIG_GENMAP, 1, "--missing P"}, Command{RIG_RENDER_RUN, 1, "--block X,Y"},
                           Command{RIG_CANDECODE, 2, "--live IFACE"}, Command{RIG_LINK_DEMO, 2, "--large BYTES"},
                           Command{RIG_CANFLOOD, 1, "--kinds LIST"}, Command{RIG_BENCH_LINK, 2, "--goodput N"}})
    expect_help_and_unknown_option(c);
}

// A bad value names the option and the form expected; a missing value says so.
TEST(CommandLine, BadValuesNameTheOption) {
  const CommandRun bad_state = run(std::string(RIG_ROBOT) + " --map m --start 3,3,Q");
  EXPECT_EQ(bad_state.status, 1);
  EXPECT_NE(bad_state.err.find("--start '3,3,Q': expected X,Y,D"), std::string::npos) << bad_state.err;
  const CommandRun bad_number = run(std::string(RIG_GENMAP) + " --blocks zero");
  EXPECT_EQ(bad_number.status, 1);
  EXPECT_NE(bad_number.err.find("--blocks 'zero'"), std::string::npos) << bad_number.err;
  const CommandRun missing = run(std::string(RIG_CANFLOOD) + " --iface");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("--iface needs a value"), std::string::npos) << missing.err;
  const CommandRun unknown_kind = run(std::string(RIG_CANFLOOD) + " --iface vcan0 --kinds noise,fire");
  EXPECT_EQ(unknown_kind.status, 1);
  EXPECT_NE(unknown_kind.err.find("--kinds: unknown kind 'fire'"), std::string::npos) << unknown_kind.err;
}

// --auth-key-file: a key file readable by others, or of the wrong size, is refused at
// start-up by both hosts (and a fleet's planning host), before anything else, with the
// file's name and what is wrong.
TEST(CommandLine, BadAuthKeyFileIsRefusedNamingTheFile) {
  const std::string dir = ::testing::TempDir();
  const std::string open_key = dir + "command_line_open_" + std::to_string(::getpid()) + ".key";
  const std::string short_key = dir + "command_line_short_" + std::to_string(::getpid()) + ".key";
  std::ofstream(open_key) << std::string(16, 'k');
  std::ofstream(short_key) << std::string(12, 'k');
  ::chmod(open_key.c_str(), 0644);
  ::chmod(short_key.c_str(), 0600);
  const std::string plan = std::string(RIG_PLANNING_HOST) + " serve --iface vcan0 --map none.map --from 3,3,S --to 15,9,E";
  const std::string ctrl = std::string(RIG_CONTROL_HOST) + " serve --iface vcan0 --map none.map --start 3,3,S";
  const std::string fleet = std::string(RIG_PLANNING_HOST) + " fleet-serve --iface vcan0 --map none.map --robot a:3,3,E:15,15";
  for (const std::string& host : {plan, ctrl, fleet}) {
    const CommandRun readable = run(host + " --auth-key-file " + open_key);
    EXPECT_EQ(readable.status, 1) << host;
    EXPECT_NE(readable.err.find(open_key + ": the key file is accessible by group or others (mode 0644)"),
              std::string::npos) << readable.err;
    const CommandRun wrong_size = run(host + " --auth-key-file " + short_key);
    EXPECT_EQ(wrong_size.status, 1) << host;
    EXPECT_NE(wrong_size.err.find(short_key + ": the key file must hold exactly 16 raw bytes, it holds 12"),
              std::string::npos) << wrong_size.err;
    EXPECT_EQ(wrong_size.err.find("kkkk"), std::string::npos) << "the key is never printed";
  }
  std::remove(open_key.c_str());
  std::remove(short_key.c_str());
}

// tools/demo's fleet run (--robots/--robot) refuses, before building or starting anything,
// each option it cannot honour, naming it and why (they were silently ignored), and one
// robot's run refuses the fleet's --leave-after. `--auth` is honoured: not refused.
TEST(CommandLine, DemoRefusesOptionsItsFleetRunCannotHonour) {
  const std::string demo = std::string(RIG_TOOLS_DEMO) + " --no-build --out " + ::testing::TempDir() + "demo_refusals";
  for (const auto& [option, named] : std::vector<std::pair<std::string, std::string>>{
           {"--from 3,3,S", "--from/--to"},
           {"--to 15,9,E", "--from/--to"},
           {"--time-scale 1", "--time-scale 1"},
           {"--mode stream", "--mode stream"},
           {"--ask-operator", "--ask-operator"},
           {"--flood 100", "--flood"},
           {"--forge-auth", "--forge-auth"},
           {"--fd", "--fd"},
           {"--learn", "--learn"},
           {"--planner-first", "--planner-first"}}) {
    for (const std::string fleet : {"--robots 3", "--robot a:3,3,E:15,15"}) {
      const CommandRun r = run(demo + " " + fleet + " --auth " + option);
      EXPECT_EQ(r.status, 1) << fleet << " " << option << "\n" << r.err;
      EXPECT_NE(r.err.find("demo: " + named + " is not available with --robots/--robot: "), std::string::npos)
          << fleet << " " << option << "\n" << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
  }
  // The forging node (issue 26.3) needs a key to forge against, and is for the route run.
  const CommandRun keyless = run(demo + " --forge-auth");
  EXPECT_EQ(keyless.status, 1);
  EXPECT_NE(keyless.err.find("demo: --forge-auth forges MACs: it needs an authenticated link"), std::string::npos)
      << keyless.err;
  const CommandRun learn = run(demo + " --learn --auth --forge-auth");
  EXPECT_EQ(learn.status, 1);
  EXPECT_NE(learn.err.find("demo: --forge-auth is for the route run, not --learn"), std::string::npos) << learn.err;
  const CommandRun one = run(demo + " --leave-after 5");
  EXPECT_EQ(one.status, 1);
  EXPECT_NE(one.err.find("demo: --leave-after is for a fleet (--robot/--robots)"), std::string::npos) << one.err;
}

}  // namespace
