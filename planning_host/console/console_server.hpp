// ConsoleServer: the operator console's HTTP/WebSocket endpoint, served by CivetWeb
// (Debian libcivetweb-dev) on its own threads. Everything it receives is checked here
// and only parsed commands reach the planner (through ConsoleHub's inbox):
//   GET  /                 the page (static files of `web_dir`; no build step)
//   GET  /ws               WebSocket: the hub's messages to this client (push only)
//   GET  /api/status       the latest snapshot (JSON)
//   GET  /api/watch        the hub's messages as a stream of JSON lines (tools/operator watch)
//   POST /api/command      one command line (operator_command.hpp) as the body, at most
//                          kMaxOperatorCommandBytes; answer {"accepted", "text"} or
//                          {"error"} with 400 (does not parse), 403 (no/wrong token),
//                          413 (too long), 503 (inbox full), 504 (no answer in time)
// With a token, commands that change the plan need the header `X-Console-Token: TOKEN`.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "planning_host/console/console_hub.hpp"

namespace rig::planning {

constexpr int kDefaultConsolePort = 8470;

struct ConsoleAddress {
  std::string host = "127.0.0.1";
  int port = kDefaultConsolePort;
  bool loopback() const { return host == "127.0.0.1" || host == "localhost"; }
};
// "ADDR:PORT", "ADDR" (default port) or ":PORT"; IPv4 dotted quad or "localhost".
std::variant<ConsoleAddress, std::string> parse_console_address(std::string_view text);

struct ConsoleOptions {
  ConsoleAddress address;
  std::string web_dir;  // the page's files
  std::string token;    // empty: no token (loopback only)
};
// Reads the token (the file's first line, trimmed, at least 16 characters) into `token`;
// an error naming the file otherwise.
std::optional<std::string> read_token_file(const std::string& path, std::string& token);
// Why these options may not be served (a non-loopback address without a token), if so.
std::optional<std::string> console_options_refusal(const ConsoleOptions& o);
// Constant-time comparison of a presented token with the expected one.
bool token_matches(std::string_view presented, std::string_view expected);

class ConsoleServer {
 public:
  explicit ConsoleServer(ConsoleHub& hub);
  ~ConsoleServer();
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  // Binds and starts serving; an error message if it cannot (port in use, bad dir).
  std::optional<std::string> start(const ConsoleOptions& o);
  void stop();  // idempotent; closes every client
  std::string url() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace rig::planning
