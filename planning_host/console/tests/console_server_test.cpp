// The console's HTTP endpoint on a real socket (CivetWeb): who it obeys (its own Host,
// its own Origin, its token on every request but the page's files, WebSocket upgrades
// included), the terminal client refused without the token (exit 4) and answered with
// it; a planner thread drains the inbox as the serve loop does.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <thread>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include "planning_host/console/console_cli.hpp"
#include "planning_host/console/console_server.hpp"
#include "planning_host/console/operator_client.hpp"

namespace rig::planning {
namespace {

constexpr const char* kToken = "0123456789abcdef-test";

// A token file as tools/demo writes one: mode 0600.
std::string private_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/console_server_test." + name;
  std::ofstream(path) << text;
  ::chmod(path.c_str(), 0600);
  return path;
}

struct Served {
  ConsoleHub hub;
  ConsoleServer server{hub};
  int port = 0;
  std::atomic<bool> stop{false};
  std::atomic<int> taken{0};  // commands that reached the "planner"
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
        for (const auto& p : hub.drain()) {
          ++taken;
          ConsoleHub::answer(*p, p->command.verb != OperatorVerb::Resume, "done: " + to_text(p->command));
        }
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

TEST(ConsoleServer, TokenGuardsEveryCommandAndRead) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  const std::string tok = private_file("token", std::string(kToken) + "\n");
  const std::string bad = private_file("bad", "a-wrong-token-of-16-\n");
  ::unsetenv("RIG_CONSOLE_TOKEN_FILE");
  EXPECT_EQ(s.run({"pause"}), 4);                               // no token
  EXPECT_EQ(s.run({"--token-file", bad, "pause"}), 4);          // wrong token
  EXPECT_EQ(s.run({"--token-file", bad, "status"}), 4);         // reading needs it too
  EXPECT_EQ(s.run({"--token-file", bad, "watch", "--count", "1"}), 4);
  EXPECT_EQ(s.taken, 0);
  EXPECT_EQ(s.run({"--token-file", tok, "pause"}), 0);          // accepted by the "planner"
  EXPECT_EQ(s.run({"--token-file", tok, "resume"}), 2);         // refused by it
  EXPECT_EQ(s.run({"--token-file", tok, "status"}), 0);
  EXPECT_EQ(s.run({"--token-file", tok, "launch", "1,2"}), 1);  // does not parse: never sent
  EXPECT_EQ(s.taken, 2);
  EXPECT_EQ(s.hub.stats().refused, 3u);  // the wrong token's pause, status and watch
}

// A raw HTTP exchange on the loopback: the whole answer (status line, headers, body) as
// far as the server sends it within a second.
std::string http_exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string out;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
    char buf[4096];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) {
      out.append(buf, static_cast<std::size_t>(n));
      if (out.rfind("HTTP/1.1 101", 0) == 0 && out.find("\r\n\r\n") != std::string::npos) break;  // a WebSocket stays open
    }
  }
  ::close(fd);
  return out;
}

int status_of(const std::string& answer) {
  return answer.rfind("HTTP/1.1 ", 0) == 0 ? std::atoi(answer.c_str() + 9) : 0;
}

// A request with these header lines (each ending in \r\n) and body.
std::string request(const std::string& method, const std::string& path, const std::string& headers,
                    const std::string& body = "") {
  return method + " " + path + " HTTP/1.1\r\n" + headers + "Connection: close\r\n" +
         (body.empty() && method == "GET" ? "" : "Content-Length: " + std::to_string(body.size()) + "\r\n") + "\r\n" + body;
}

std::string own_host(int port) { return "Host: 127.0.0.1:" + std::to_string(port) + "\r\n"; }
const std::string kTokenHeader = std::string("X-Console-Token: ") + kToken + "\r\n";

// DNS rebinding: a page of attacker.example whose name now resolves to 127.0.0.1 reaches
// the console with its own name in Host. Every request with a Host not the console's is
// refused, the page's files too; its loopback names are served.
TEST(ConsoleServer, RefusesEveryRequestWithAForeignHost) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  const std::string port = std::to_string(s.port);
  for (const std::string& host : {"attacker.example:" + port, "127.0.0.1:" + std::to_string(s.port + 1),
                                  std::string("127.0.0.1"), "127.0.0.2:" + port, "localhost.attacker.example:" + port}) {
    EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", "Host: " + host + "\r\n" + kTokenHeader))), 403) << host;
    EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/", "Host: " + host + "\r\n"))), 403) << host;
    EXPECT_EQ(status_of(http_exchange(s.port, request("POST", "/api/command", "Host: " + host + "\r\n" + kTokenHeader, "pause"))), 403) << host;
  }
  EXPECT_EQ(status_of(http_exchange(s.port, "GET /api/status HTTP/1.0\r\n" + kTokenHeader + "\r\n")), 403);  // no Host at all
  EXPECT_EQ(s.hub.stats().refused, 16u);
  EXPECT_EQ(s.taken, 0);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", own_host(s.port) + kTokenHeader))), 200);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", "Host: LocalHost:" + port + "\r\n" + kTokenHeader))), 200);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/", own_host(s.port)))), 200);  // the page needs no token
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/console.js", "Host: localhost:" + port + "\r\n"))), 200);
  EXPECT_EQ(s.hub.stats().refused, 16u);
}

// Any web page can send a no-cors POST or a form to http://127.0.0.1:PORT/api/command:
// the browser sends it with the page's Origin. A command with a foreign Origin is refused
// even with the right token; the console's own page (its Origin) is served. Each origin
// is logged once, every refusal counted.
TEST(ConsoleServer, RefusesACommandFromAForeignOrigin) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  const std::string port = std::to_string(s.port);
  const auto post = [&](const std::string& headers) {
    return status_of(http_exchange(s.port, request("POST", "/api/command", own_host(s.port) + headers, "block 9,9")));
  };
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(post("Origin: http://127.0.0.1:" + std::to_string(s.port + 1) + "\r\n" + kTokenHeader), 403);
  EXPECT_EQ(post("Origin: http://127.0.0.1:" + std::to_string(s.port + 1) + "\r\n" + kTokenHeader), 403);
  EXPECT_EQ(post("Origin: http://evil.example\r\nContent-Type: application/x-www-form-urlencoded\r\n" + kTokenHeader), 403);
  EXPECT_EQ(post("Origin: null\r\n" + kTokenHeader), 403);  // a sandboxed frame, a file:// page
  EXPECT_EQ(post("Origin: https://127.0.0.1:" + port + "\r\n" + kTokenHeader), 403);  // not this scheme
  EXPECT_EQ(post("Origin: http://127.0.0.1:" + port + "\r\nContent-Type: text/plain\r\n"), 403);  // its own origin, no token
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(s.taken, 0);
  EXPECT_EQ(s.hub.stats().refused, 6u);
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = log.find(what); at != std::string::npos; at = log.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("origin 'http://127.0.0.1:" + std::to_string(s.port + 1) + "'"), 1u) << log;  // once, though refused twice
  EXPECT_EQ(count("origin 'http://evil.example'"), 1u) << log;
  EXPECT_EQ(count("\n"), 5u) << log;
  EXPECT_EQ(post("Origin: http://127.0.0.1:" + port + "\r\n" + kTokenHeader), 200);
  EXPECT_EQ(post("Origin: http://localhost:" + port + "\r\n" + kTokenHeader), 200);
  EXPECT_EQ(post(kTokenHeader), 200);  // no Origin: not a browser's cross-site request (tools/operator)
  EXPECT_EQ(s.taken, 3);
}

std::string upgrade(int port, const std::string& headers) {
  return http_exchange(port, "GET /ws HTTP/1.1\r\n" + own_host(port) + "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" + headers + "\r\n");
}

// Any page could open ws://127.0.0.1:PORT/ws, read the whole live state and, sixteen
// times over, lock the operator out. An upgrade needs the console's Origin (when it has
// one) and the token as a subprotocol; it is answered with the subprotocol rig-console.
TEST(ConsoleServer, WebSocketUpgradeNeedsItsOriginAndTheToken) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  const std::string port = std::to_string(s.port);
  const std::string own_origin = "Origin: http://127.0.0.1:" + port + "\r\n";
  const std::string with_token = std::string("Sec-WebSocket-Protocol: rig-console, rig-token.") + kToken + "\r\n";
  for (int i = 0; i < 20; ++i)  // more than the console takes clients: none is let in
    EXPECT_EQ(status_of(upgrade(s.port, "Origin: http://127.0.0.1:" + std::to_string(s.port + 1) + "\r\n" + with_token)), 403);
  EXPECT_EQ(status_of(upgrade(s.port, own_origin + "Sec-WebSocket-Protocol: rig-console\r\n")), 403);  // no token
  EXPECT_EQ(status_of(upgrade(s.port, own_origin)), 403);
  EXPECT_EQ(status_of(upgrade(s.port, own_origin + "Sec-WebSocket-Protocol: rig-console, rig-token.a-wrong-token-of-16-\r\n")), 403);
  EXPECT_EQ(status_of(upgrade(s.port, own_origin + kTokenHeader)), 403);  // the header is not how an upgrade presents it
  EXPECT_EQ(s.hub.stats().clients, 0u);
  EXPECT_EQ(s.hub.stats().refused, 24u);
  const std::string ok = upgrade(s.port, own_origin + with_token);
  EXPECT_EQ(status_of(ok), 101) << ok;
  EXPECT_NE(ok.find("Sec-WebSocket-Protocol: rig-console\r\n"), std::string::npos) << ok;
  EXPECT_EQ(ok.find(kToken), std::string::npos) << ok;  // never echoed
}

// Reading the live state needs the token as commands do, on the loopback too.
TEST(ConsoleServer, StatusAndWatchNeedTheToken) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", own_host(s.port)))), 403);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/watch", own_host(s.port)))), 403);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", own_host(s.port) + "X-Console-Token: " + kToken + "x\r\n"))), 403);
  EXPECT_EQ(status_of(http_exchange(s.port, request("POST", "/api/command", own_host(s.port) + "Content-Type: text/plain\r\n", "pause"))), 403);
  EXPECT_EQ(s.hub.stats().clients, 0u);
  EXPECT_EQ(s.taken, 0);
  EXPECT_EQ(status_of(http_exchange(s.port, request("GET", "/api/status", own_host(s.port) + kTokenHeader))), 200);
}

// CivetWeb matches handler patterns without regard to case, so the token check must not
// regard it either: every spelling that reaches a handler needs the token (a request that
// reaches none is a missing static file, 404, and takes nothing).
TEST(ConsoleServer, EverySpellingOfAnApiPathNeedsTheToken) {
  Served s;
  ASSERT_NE(s.port, 0) << "no free port";
  for (const char* path : {"/API/status", "/Api/Status", "/api/STATUS", "/WS", "//api/status", "/./api/status",
                           "/api/../api/status", "/%61pi/status"}) {
    const int status = status_of(http_exchange(s.port, request("GET", path, own_host(s.port))));
    EXPECT_TRUE(status == 403 || status == 404) << path << ": " << status;
  }
  for (const char* path : {"/API/command", "/api/COMMAND", "/%61pi/command", "//api/command"}) {
    const int status = status_of(http_exchange(
        s.port, request("POST", path, own_host(s.port) + "Content-Type: text/plain\r\n", "pause")));
    EXPECT_TRUE(status == 403 || status == 404) << path << ": " << status;
  }
  EXPECT_EQ(s.taken, 0);
  EXPECT_EQ(s.hub.stats().clients, 0u);
}

// A token file others can read is no secret: refused as link/auth.cpp refuses a key file,
// naming the file and the fix; so is a file whose first line is not a token.
TEST(ConsoleServer, TokenFileMustBePrivateAndHoldAToken) {
  const std::string path = private_file("mode", std::string(kToken) + "\n");
  std::string token;
  EXPECT_FALSE(read_token_file(path, token));
  EXPECT_EQ(token, kToken);
  ::chmod(path.c_str(), 0644);
  const auto err = read_token_file(path, token);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find(path), std::string::npos) << *err;
  EXPECT_NE(err->find("mode 0644"), std::string::npos) << *err;
  EXPECT_NE(err->find("chmod 600 " + path), std::string::npos) << *err;
  ::chmod(path.c_str(), 0640);
  EXPECT_TRUE(read_token_file(path, token));
  EXPECT_EQ(run_operator_command({"--console", "127.0.0.1:1", "--token-file", path, "pause"}), 4);
  ConsoleEndpoint c;
  ConsoleCliOptions o{.address = "127.0.0.1:1", .token_file = path, .token_out = "", .web_dir = RIG_CONSOLE_WEB_DIR};
  const auto refused = start_console(o, "{}", c, "");
  ASSERT_TRUE(refused);
  EXPECT_NE(refused->find("chmod 600"), std::string::npos) << *refused;
  EXPECT_TRUE(read_token_file(private_file("short", "too-short\n"), token));
  EXPECT_TRUE(read_token_file(private_file("spaces", "0123456789 abcdef 0123\n"), token));  // not a subprotocol name
  EXPECT_TRUE(read_token_file(::testing::TempDir(), token));                                 // a folder
  o.token_out = ::testing::TempDir() + "/console_server_test.unused";  // nothing to write with a given token
  const auto both = start_console(o, "{}", c, "");
  ASSERT_TRUE(both);
  EXPECT_NE(both->find("--console-token-out"), std::string::npos) << *both;
  ConsoleOptions none;
  none.web_dir = RIG_CONSOLE_WEB_DIR;
  EXPECT_TRUE(console_options_refusal(none));  // no token: not served, on the loopback neither
}

// Without --console-token-file the console makes its own token at start, writes it to a
// new 0600 file (replacing one of an earlier run) and takes it, from tools/operator too.
TEST(ConsoleServer, MakesARandomTokenIntoAPrivateFile) {
  const std::string out = ::testing::TempDir() + "/console_server_test.made.token";
  std::ofstream(out) << "an earlier run's token\n";
  ::chmod(out.c_str(), 0644);
  ConsoleEndpoint c;
  int port = 0;
  for (int p = 20000 + (getpid() + 7919) % 20000, tries = 0; tries < 50 && port == 0; ++p, ++tries) {
    ConsoleCliOptions o{.address = "127.0.0.1:" + std::to_string(p), .token_file = "", .token_out = out,
                        .web_dir = RIG_CONSOLE_WEB_DIR};
    if (!start_console(o, "{}", c, "unused")) port = p;
  }
  ASSERT_NE(port, 0) << "no free port";
  EXPECT_EQ(c.token_file, out);
  struct stat st{};
  ASSERT_EQ(::stat(out.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  std::string token;
  ASSERT_FALSE(read_token_file(out, token));
  EXPECT_EQ(token.size(), 32u);
  EXPECT_EQ(token.find_first_not_of("0123456789abcdef"), std::string::npos) << token;
  std::string again;
  ASSERT_FALSE(make_console_token(again));
  EXPECT_NE(again, token);
  EXPECT_EQ(run_operator_command({"--console", "127.0.0.1:" + std::to_string(port), "--token-file", out, "status"}), 0);
  c.http.stop();
  EXPECT_EQ(console_token_beside({"", "out/demo/trace.json", "x/y"}), "out/demo/console.token");
  EXPECT_EQ(console_token_beside({"trace.json"}), "console.token");
  EXPECT_EQ(console_token_beside({}), "console.token");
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
  const std::string req = "GET /api/watch HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\nX-Console-Token: " +
                          kToken + "\r\n\r\n";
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
  const std::string tok = private_file("slow.token", std::string(kToken) + "\n");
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
  const std::string tok = private_file("unreachable.token", std::string(kToken) + "\n");
  EXPECT_EQ(run_operator_command({"--console", "127.0.0.1:1", "--token-file", tok, "pause"}), 3);
  EXPECT_EQ(run_operator_command({"--console", "nowhere:1", "--token-file", tok, "pause"}), 1);
}

}  // namespace
}  // namespace rig::planning
