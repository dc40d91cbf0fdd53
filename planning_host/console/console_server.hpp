// ConsoleServer: the operator console's HTTP/WebSocket endpoint, served by CivetWeb
// (Debian libcivetweb-dev) on its own threads. Everything it receives is checked here
// and only parsed commands reach the planner (through ConsoleHub's inbox):
//   GET  /                 the page (static files of `web_dir`; no build step)
//   GET  /ws               WebSocket: the hub's messages to this client (push only)
//   GET  /api/status       the latest snapshot (JSON)
//   GET  /api/watch        the hub's messages as a stream of JSON lines (tools/operator watch)
//   POST /api/command      one command line (operator_command.hpp) as the body, at most
//                          kMaxOperatorCommandBytes; answer {"accepted", "text"} or
//                          {"error"} with 400 (does not parse), 403 (refused, below),
//                          413 (too long), 503 (inbox full), 504 (no answer in time)
//
// Who may use it (the console obeys only its own page and its own operator): before any
// handler runs, every request and every WebSocket upgrade is refused with 403 when
//   - its Host is not one of the console's own: 127.0.0.1:PORT, localhost:PORT or the
//     configured ADDR:PORT (a DNS-rebinding page has the attacker's name there);
//   - it has an Origin that is not http:// and one of those (a page of another site or
//     port: a browser sends Origin on every POST and WebSocket upgrade, and the no-cors
//     fetch or form POST it cannot stop from being sent carries one);
//   - it is not one of the page's static files and lacks the token (console_token.hpp):
//     the header `X-Console-Token: TOKEN`, or on /ws, where a browser cannot set headers,
//     the WebSocket subprotocols "rig-console" and "rig-token.TOKEN" (the server answers
//     "rig-console"). Reading the state needs it as much as commands do.
// Each refusal is counted (HubStats::refused, in every snapshot) and the first of each
// origin or host is logged to stderr.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "planning_host/console/console_hub.hpp"
#include "planning_host/console/console_token.hpp"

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
  std::string token;    // required, on every address (console_token.hpp)
};
// Why these options may not be served (no usable token), if so.
std::optional<std::string> console_options_refusal(const ConsoleOptions& o);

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
