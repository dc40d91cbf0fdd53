#include "planning_host/console/console_server.hpp"

#include <civetweb.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "planning_host/console/console_json.hpp"

namespace rig::planning {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxClients = 16;
constexpr auto kAnswerWait = std::chrono::seconds(10);
constexpr auto kWriterPoll = std::chrono::milliseconds(500);
constexpr unsigned kWebSocketFeature = 16;  // mg_check_feature: WebSocket support compiled in
// The page offers both subprotocols; CivetWeb answers the first that is in this list, and
// the token one never is: it is read from the request's header instead (admission()).
constexpr const char* kWsProtocol = "rig-console";
constexpr std::string_view kWsTokenPrefix = "rig-token.";
constexpr std::size_t kMaxLoggedRefusals = 64;  // distinct origins/hosts logged; then counted only

void send_json(mg_connection* conn, int status, const char* reason, const std::string& body) {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
            "Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            status, reason, body.size());
  mg_write(conn, body.data(), body.size());
}

void send_error(mg_connection* conn, int status, const char* reason, const std::string& what) {
  send_json(conn, status, reason, console_json_text(json{{"error", what}}));
}

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return o;
}

// A header's value as it may appear in our log line: printable ASCII, at most 120 bytes.
std::string loggable(std::string_view v) {
  std::string o;
  for (char c : v.substr(0, 120)) o += (c >= 0x20 && c < 0x7f) ? c : '?';
  return o;
}

// The Host values this console answers to: its loopback names and the configured address,
// each with the port (a browser leaves out only :80).
std::vector<std::string> own_hosts(const ConsoleAddress& a) {
  std::vector<std::string> names{"127.0.0.1", "localhost"};
  if (std::find(names.begin(), names.end(), lower(a.host)) == names.end()) names.push_back(lower(a.host));
  std::vector<std::string> out;
  for (const auto& n : names) {
    out.push_back(n + ":" + std::to_string(a.port));
    if (a.port == 80) out.push_back(n);
  }
  return out;
}

// The token an upgrade presents among its subprotocols ("rig-console, rig-token.TOKEN").
std::string ws_token(const char* protocols) {
  std::string_view p = protocols ? protocols : "";
  while (!p.empty()) {
    const std::size_t comma = p.find(',');
    std::string_view item = p.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item.substr(0, kWsTokenPrefix.size()) == kWsTokenPrefix) return std::string(item.substr(kWsTokenPrefix.size()));
    if (comma == std::string_view::npos) break;
    p.remove_prefix(comma + 1);
  }
  return {};
}

// Everything but the page's static files: the API and the WebSocket.
// Everything but the page's files. CivetWeb matches handler patterns without regard to
// case ("/API/command" reaches on_command), so neither do these.
bool is_websocket_path(std::string_view uri) { return lower(uri.substr(0, 3)) == "/ws"; }
bool needs_token(std::string_view uri) { return lower(uri.substr(0, 4)) == "/api" || is_websocket_path(uri); }

bool valid_host(std::string_view h) {
  if (h == "localhost") return true;
  int parts = 0;
  std::size_t i = 0;
  while (i <= h.size()) {
    const std::size_t j = std::min(h.find('.', i), h.size());
    unsigned v = 0;
    const auto r = std::from_chars(h.data() + i, h.data() + j, v);
    if (j == i || r.ec != std::errc() || r.ptr != h.data() + j || v > 255 || j - i > 3) return false;
    ++parts;
    i = j + 1;
  }
  return parts == 4;
}

}  // namespace

std::variant<ConsoleAddress, std::string> parse_console_address(std::string_view text) {
  ConsoleAddress a;
  const std::string in(text);
  const auto colon = text.rfind(':');
  const std::string_view host = colon == std::string_view::npos ? text : text.substr(0, colon);
  if (colon != std::string_view::npos) {
    const std::string_view port = text.substr(colon + 1);
    int p = 0;
    const auto r = std::from_chars(port.data(), port.data() + port.size(), p);
    if (port.empty() || r.ec != std::errc() || r.ptr != port.data() + port.size() || p < 1 || p > 65535)
      return "console address '" + in + "': port must be 1..65535";
    a.port = p;
  }
  if (!host.empty()) {
    if (!valid_host(host)) return "console address '" + in + "': host must be an IPv4 address or localhost";
    a.host = std::string(host);
  }
  return a;
}

std::optional<std::string> console_options_refusal(const ConsoleOptions& o) {
  if (auto why = console_token_refusal(o.token)) return "the console needs a token on every address: " + *why;
  if (o.address.host == "0.0.0.0")
    return "console address 0.0.0.0: give the address clients use (it must be the Host of their requests)";
  return std::nullopt;
}

struct ConsoleServer::Impl {
  ConsoleHub& hub;
  ConsoleOptions options;
  mg_context* ctx = nullptr;

  struct WsClient {
    std::shared_ptr<ClientQueue> queue;
    std::thread writer;
  };

  std::vector<std::string> hosts;  // own_hosts(options.address)
  std::mutex log_mu;
  std::set<std::string> logged;  // the refusals' keys already logged

  explicit Impl(ConsoleHub& h) : hub(h) {}

  bool full() const { return hub.stats().clients >= kMaxClients; }

  struct Refusal {
    std::string why;  // to the client, and in the log line
    std::string key;  // logged once per key: "origin X", "host X", "token PATH"
  };

  std::optional<Refusal> admission(const mg_connection* conn) const {
    const mg_request_info* ri = mg_get_request_info(conn);
    const char* host = mg_get_header(conn, "Host");
    if (!host || std::find(hosts.begin(), hosts.end(), lower(host)) == hosts.end())
      return Refusal{"Host '" + loggable(host ? host : "") + "' is not this console's (" + hosts.front() + ")",
                     "host " + loggable(host ? host : "")};
    if (const char* origin = mg_get_header(conn, "Origin")) {
      const std::string o = lower(origin);
      const bool own = o.rfind("http://", 0) == 0 && std::find(hosts.begin(), hosts.end(), o.substr(7)) != hosts.end();
      if (!own)
        return Refusal{"origin '" + loggable(origin) + "' is not this console's (http://" + hosts.front() + ")",
                       "origin " + loggable(origin)};
    }
    const std::string_view uri = ri->local_uri ? ri->local_uri : "";
    if (needs_token(uri)) {
      const bool ws = is_websocket_path(uri);
      const char* header = ws ? nullptr : mg_get_header(conn, "X-Console-Token");
      const std::string presented = ws ? ws_token(mg_get_header(conn, "Sec-WebSocket-Protocol")) : header ? header : "";
      if (!token_matches(presented, options.token))
        return Refusal{std::string(presented.empty() ? "no" : "wrong") + " console token (" +
                           (ws ? "WebSocket subprotocol rig-token.TOKEN" : "header X-Console-Token") +
                           "; tools/demo prints the console's URL with it, tools/operator reads its file)",
                       "token " + loggable(uri)};
    }
    return std::nullopt;
  }

  void log_refusal(const mg_connection* conn, const Refusal& r) {
    std::lock_guard lock(log_mu);
    if (logged.size() > kMaxLoggedRefusals || logged.count(r.key)) return;
    const mg_request_info* ri = mg_get_request_info(conn);
    if (logged.size() == kMaxLoggedRefusals)
      std::fprintf(stderr, "console: %zu kinds of refused request logged; further ones are only counted\n", logged.size());
    else
      std::fprintf(stderr, "console: refused %s %s from %s: %s (refusals like it are counted, not logged)\n",
                   ri->request_method, loggable(ri->local_uri ? ri->local_uri : "").c_str(), ri->remote_addr,
                   r.why.c_str());
    logged.insert(r.key);
  }

  // CivetWeb's begin_request: every request, upgrades included, before any handler.
  static int on_request(mg_connection* conn) {
    auto& s = *static_cast<Impl*>(mg_get_request_info(conn)->user_data);
    const auto refused = s.admission(conn);
    if (!refused) return 0;  // CivetWeb goes on: a handler or a static file
    s.hub.count_refused();
    s.log_refusal(conn, *refused);
    send_error(conn, 403, "Forbidden", refused->why);
    return 403;
  }

  static int on_status(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    if (std::string_view(mg_get_request_info(conn)->request_method) != "GET") {
      send_error(conn, 405, "Method Not Allowed", "GET only");
      return 1;
    }
    const std::string snap = s.hub.latest_snapshot();
    send_json(conn, 200, "OK", snap.empty() ? console_json_text(json{{"type", "snapshot"}, {"planner", nullptr}}) : snap);
    return 1;
  }

  static int on_command(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    const mg_request_info* ri = mg_get_request_info(conn);
    if (std::string_view(ri->request_method) != "POST") {
      send_error(conn, 405, "Method Not Allowed", "POST a command line");
      return 1;
    }
    if (ri->content_length < 0 || static_cast<unsigned long long>(ri->content_length) > kMaxOperatorCommandBytes) {
      send_error(conn, 413, "Payload Too Large",
                 "the command must come with a Content-Length of at most " + std::to_string(kMaxOperatorCommandBytes) + " bytes");
      return 1;
    }
    std::string body(static_cast<std::size_t>(ri->content_length), '\0');
    std::size_t got = 0;
    while (got < body.size()) {
      const int n = mg_read(conn, body.data() + got, body.size() - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (got != body.size()) {
      send_error(conn, 400, "Bad Request", "the body ended after " + std::to_string(got) + " bytes");
      return 1;
    }
    auto parsed = parse_operator_command(body);
    if (auto* err = std::get_if<std::string>(&parsed)) {
      send_error(conn, 400, "Bad Request", *err);
      return 1;
    }
    OperatorCommand cmd = std::get<OperatorCommand>(std::move(parsed));
    auto pending = s.hub.submit(std::move(cmd), std::string("http ") + ri->remote_addr);
    if (!pending) {
      send_error(conn, 503, "Service Unavailable", "the planner's inbox is full; try again");
      return 1;
    }
    if (!ConsoleHub::wait_answer(*pending, kAnswerWait)) {
      send_error(conn, 504, "Gateway Timeout", "the planner did not answer within 10 s");
      return 1;
    }
    std::lock_guard lock(pending->mu);
    send_json(conn, 200, "OK", console_json_text(json{{"accepted", pending->accepted}, {"text", pending->text},
                                                      {"command", to_text(pending->command)}}));
    return 1;
  }

  static int on_watch(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    if (s.full()) {
      send_error(conn, 503, "Service Unavailable", "too many console clients");
      return 1;
    }
    auto q = s.hub.connect();
    mg_printf(conn, "HTTP/1.1 200 OK\r\nContent-Type: application/x-ndjson\r\nCache-Control: no-store\r\n"
                    "Connection: close\r\n\r\n");
    while (!q->closed()) {
      auto m = q->pop(kWriterPoll);
      // A blank line when idle: a client that has gone is noticed by the failed write.
      const std::string line = m ? *m + "\n" : std::string("\n");
      if (mg_write(conn, line.data(), line.size()) <= 0) break;
    }
    s.hub.disconnect(q);
    return 1;
  }

  static int on_ws_connect(const mg_connection*, void* self) {
    return static_cast<Impl*>(self)->full() ? 1 : 0;  // non-zero refuses
  }

  static void on_ws_ready(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    auto* c = new WsClient{s.hub.connect(), {}};
    c->writer = std::thread([conn, q = c->queue] {
      while (!q->closed()) {
        auto m = q->pop(kWriterPoll);
        if (m && mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, m->data(), m->size()) <= 0) break;
      }
    });
    mg_set_user_connection_data(conn, c);
  }

  static int on_ws_data(mg_connection*, int, char*, std::size_t, void*) { return 1; }  // push only

  static void on_ws_close(const mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    auto* c = static_cast<WsClient*>(mg_get_user_connection_data(conn));
    if (!c) return;
    s.hub.disconnect(c->queue);
    if (c->writer.joinable()) c->writer.join();
    delete c;
    mg_set_user_connection_data(conn, nullptr);
  }
};

ConsoleServer::ConsoleServer(ConsoleHub& hub) : impl_(std::make_unique<Impl>(hub)) {}
ConsoleServer::~ConsoleServer() { stop(); }

std::optional<std::string> ConsoleServer::start(const ConsoleOptions& o) {
  if (auto why = console_options_refusal(o)) return why;
  if (!mg_check_feature(kWebSocketFeature)) return std::string("this CivetWeb has no WebSocket support");
  if (!std::ifstream(o.web_dir + "/index.html")) return "console page " + o.web_dir + "/index.html not found";
  impl_->options = o;
  impl_->hosts = own_hosts(o.address);
  mg_init_library(0);
  const std::string ports = (o.address.host == "localhost" ? std::string("127.0.0.1") : o.address.host) + ":" +
                            std::to_string(o.address.port);
  const char* options[] = {"listening_ports", ports.c_str(), "document_root", o.web_dir.c_str(),
                           "num_threads", "24", "enable_directory_listing", "no",
                           "request_timeout_ms", "15000", "max_request_size", "8192", nullptr};
  mg_callbacks callbacks{};
  callbacks.begin_request = &Impl::on_request;
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };  // errors go back to start()
  impl_->ctx = mg_start(&callbacks, impl_.get(), options);
  if (!impl_->ctx) return "console: cannot listen on " + ports + " (address in use or not local?)";
  mg_set_request_handler(impl_->ctx, "/api/status$", &Impl::on_status, impl_.get());
  mg_set_request_handler(impl_->ctx, "/api/command$", &Impl::on_command, impl_.get());
  mg_set_request_handler(impl_->ctx, "/api/watch$", &Impl::on_watch, impl_.get());
  static const char* protocols[] = {kWsProtocol};
  static mg_websocket_subprotocols subprotocols{1, protocols};
  mg_set_websocket_handler_with_subprotocols(impl_->ctx, "/ws$", &subprotocols, &Impl::on_ws_connect, &Impl::on_ws_ready,
                                             &Impl::on_ws_data, &Impl::on_ws_close, impl_.get());
  return std::nullopt;
}

void ConsoleServer::stop() {
  if (!impl_ || !impl_->ctx) return;
  impl_->hub.shut_down();
  mg_stop(impl_->ctx);
  impl_->ctx = nullptr;
  mg_exit_library();
}

std::string ConsoleServer::url() const {
  return "http://" + impl_->options.address.host + ":" + std::to_string(impl_->options.address.port) + "/";
}

}  // namespace rig::planning
