// The console's HTTP endpoint on a real socket (CivetWeb), with a token: the terminal
// client is refused without it (exit 4), answered with it; a planner thread drains the
// inbox as the serve loop does.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <thread>
#include <unistd.h>

#include "planning_host/console/console_server.hpp"
#include "planning_host/console/operator_client.hpp"

namespace rig::planning {
namespace {

constexpr const char* kToken = "0123456789abcdef-test";

struct Served {
  ConsoleHub hub;
  ConsoleServer server{hub};
  int port = 0;
  std::atomic<bool> stop{false};
  std::thread planner;
  Served() {
    ConsoleOptions o;
    o.web_dir = RIG_CONSOLE_WEB_DIR;
    o.token = kToken;
    // A port of its own: tests may run in parallel.
    for (int p = 20000 + getpid() % 20000, tries = 0; tries < 50 && port == 0; ++p, ++tries) {
      o.address.port = p;
      if (!server.start(o)) port = p;
    }
    planner = std::thread([this] {
      while (!stop) {
        for (const auto& p : hub.drain()) ConsoleHub::answer(*p, p->command.verb != OperatorVerb::Resume, "done: " + to_text(p->command));
        std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the serve loop's step
      }
    });
  }
  ~Served() {
    stop = true;
    planner.join();
    server.stop();
  }
  int run(std::vector<std::string> args) {
    args.insert(args.begin(), {"--console", "127.0.0.1:" + std::to_string(port)});
    return run_operator_command(args);
  }
};

TEST(ConsoleServer, TokenGuardsPlanChangingCommands) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  const std::string tok = ::testing::TempDir() + "/console_server_test.token";
  std::ofstream(tok) << kToken << "\n";
  const std::string bad = ::testing::TempDir() + "/console_server_test.bad";
  std::ofstream(bad) << "a-wrong-token-of-16+\n";
  EXPECT_EQ(s.run({"pause"}), 4);                         // no token
  EXPECT_EQ(s.run({"--token-file", bad, "pause"}), 4);    // wrong token
  EXPECT_EQ(s.run({"--token-file", tok, "pause"}), 0);    // accepted by the "planner"
  EXPECT_EQ(s.run({"--token-file", tok, "resume"}), 2);   // refused by it
  EXPECT_EQ(s.run({"status"}), 0);                        // reading needs no token
  EXPECT_EQ(s.run({"launch", "1,2"}), 1);                 // does not parse: never sent
}

TEST(ConsoleServer, UnreachableConsoleIsExitThree) {
  EXPECT_EQ(run_operator_command({"--console", "127.0.0.1:1", "pause"}), 3);
  EXPECT_EQ(run_operator_command({"--console", "nowhere:1", "pause"}), 1);
}

}  // namespace
}  // namespace rig::planning
