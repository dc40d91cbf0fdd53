// The console's HTTP endpoint on a real socket (CivetWeb), with a token: the terminal
// client is refused without it (exit 4), answered with it; a planner thread drains the
// inbox as the serve loop does.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <thread>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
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
  explicit Served(std::size_t queue_capacity = 512) : hub(queue_capacity) {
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

// A raw TCP client of /api/watch (the JSON-lines stream tools/operator watch reads; the
// page's WebSocket clients have the same queue and writer): it asks, then never reads.
// Its receive buffer is made small so the server's writes stall at once.
int stalled_watcher(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return -1;
  const std::string req = "GET /api/watch HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  if (::write(fd, req.data(), req.size()) != static_cast<ssize_t>(req.size())) return -1;
  return fd;
}

// A console client that stops reading, then vanishes, costs the planner's thread nothing:
// publish() never waits (the test's thread is the planner's: were it blocked, the test
// would hang), the stalled client's queue drops its oldest messages and counts them, a
// command from another client is answered meanwhile, and the vanished client is let go.
TEST(ConsoleServer, SlowThenVanishedClientNeverBlocksThePlanner) {
  constexpr std::size_t kQueue = 8, kMessages = 20000, kBytes = 1000;
  Served s(kQueue);
  ASSERT_NE(s.port, 0) << "no free port";
  const int fd = stalled_watcher(s.port);
  ASSERT_GE(fd, 0);
  // The server has taken the client in when the hub counts it (the first line it writes
  // is the welcome message; the client reads nothing).
  s.hub.set_welcome("{\"type\":\"map\"}");
  for (int i = 0; i < 1000 && s.hub.stats().clients == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(s.hub.stats().clients, 1u);
  const std::string msg(kBytes, 'x');
  for (std::size_t i = 0; i < kMessages; ++i) s.hub.publish(msg);  // 20 MB at a client reading nothing
  // What the kernel's socket buffers can hold (well under 8 MB on loopback with a 4 KB
  // receive buffer) plus the queue is all that can have left the queue undropped.
  const std::uint64_t dropped = s.hub.stats().dropped;
  EXPECT_GE(dropped, kMessages - kQueue - (8u << 20) / kBytes);
  EXPECT_LE(dropped, kMessages);
  // Another client's command is answered while the stalled one holds its writer.
  const std::string tok = ::testing::TempDir() + "/console_server_test.slow.token";
  std::ofstream(tok) << kToken << "\n";
  EXPECT_EQ(s.run({"--token-file", tok, "pause"}), 0);
  // The client vanishes (reset, not a polite close): the server's write fails, the hub
  // lets the queue go, and publishing goes on costing one copy per remaining client.
  linger l{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof l);
  ::close(fd);
  for (int i = 0; i < 1000 && s.hub.stats().clients != 0; ++i) {
    s.hub.publish(msg);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(s.hub.stats().clients, 0u);
  const std::uint64_t after = s.hub.stats().dropped;
  for (std::size_t i = 0; i < 1000; ++i) s.hub.publish(msg);
  EXPECT_EQ(s.hub.stats().dropped, after);  // no client: nothing queued, nothing dropped
}

TEST(ConsoleServer, UnreachableConsoleIsExitThree) {
  EXPECT_EQ(run_operator_command({"--console", "127.0.0.1:1", "pause"}), 3);
  EXPECT_EQ(run_operator_command({"--console", "nowhere:1", "pause"}), 1);
}

}  // namespace
}  // namespace rig::planning
