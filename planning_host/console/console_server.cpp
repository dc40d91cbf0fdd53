#include "planning_host/console/console_server.hpp"

#include <civetweb.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace rig::planning {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxClients = 16;
constexpr auto kAnswerWait = std::chrono::seconds(10);
constexpr auto kWriterPoll = std::chrono::milliseconds(500);
constexpr unsigned kWebSocketFeature = 16;  // mg_check_feature: WebSocket support compiled in

void send_json(mg_connection* conn, int status, const char* reason, const std::string& body) {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
            "Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            status, reason, body.size());
  mg_write(conn, body.data(), body.size());
}

void send_error(mg_connection* conn, int status, const char* reason, const std::string& what) {
  send_json(conn, status, reason, json{{"error", what}}.dump());
}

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

std::optional<std::string> read_token_file(const std::string& path, std::string& token) {
  std::ifstream f(path);
  if (!f) return path + ": cannot read the console token file";
  std::string line;
  std::getline(f, line);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r' || line.back() == '\t')) line.pop_back();
  if (line.size() < 16) return path + ":1: the token must be at least 16 characters";
  token = line;
  return std::nullopt;
}

std::optional<std::string> console_options_refusal(const ConsoleOptions& o) {
  if (!o.address.loopback() && o.token.empty())
    return "console address " + o.address.host + " is not 127.0.0.1: serving it needs --console-token-file";
  return std::nullopt;
}

bool token_matches(std::string_view presented, std::string_view expected) {
  unsigned diff = presented.size() == expected.size() ? 0u : 1u;
  for (std::size_t i = 0; i < expected.size(); ++i)
    diff |= static_cast<unsigned>(static_cast<unsigned char>(expected[i]) ^
                                  static_cast<unsigned char>(i < presented.size() ? presented[i] : 0));
  return diff == 0;
}

struct ConsoleServer::Impl {
  ConsoleHub& hub;
  ConsoleOptions options;
  mg_context* ctx = nullptr;

  struct WsClient {
    std::shared_ptr<ClientQueue> queue;
    std::thread writer;
  };

  explicit Impl(ConsoleHub& h) : hub(h) {}

  bool full() const { return hub.stats().clients >= kMaxClients; }

  static int on_status(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    if (std::string_view(mg_get_request_info(conn)->request_method) != "GET") {
      send_error(conn, 405, "Method Not Allowed", "GET only");
      return 1;
    }
    const std::string snap = s.hub.latest_snapshot();
    send_json(conn, 200, "OK", snap.empty() ? json{{"type", "snapshot"}, {"planner", nullptr}}.dump() : snap);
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
    if (changes_plan(cmd.verb) && !s.options.token.empty()) {
      const char* t = mg_get_header(conn, "X-Console-Token");
      if (!t || !token_matches(t, s.options.token)) {
        send_error(conn, 403, "Forbidden", std::string(t ? "wrong" : "no") + " console token: '" + to_text(cmd) +
                                               "' changes the plan (send X-Console-Token)");
        return 1;
      }
    }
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
    send_json(conn, 200, "OK", json{{"accepted", pending->accepted}, {"text", pending->text},
                                    {"command", to_text(pending->command)}}.dump());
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
  mg_init_library(0);
  const std::string ports = (o.address.host == "localhost" ? std::string("127.0.0.1") : o.address.host) + ":" +
                            std::to_string(o.address.port);
  const char* options[] = {"listening_ports", ports.c_str(), "document_root", o.web_dir.c_str(),
                           "num_threads", "24", "enable_directory_listing", "no",
                           "request_timeout_ms", "15000", "max_request_size", "8192", nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };  // errors go back to start()
  impl_->ctx = mg_start(&callbacks, impl_.get(), options);
  if (!impl_->ctx) return "console: cannot listen on " + ports + " (address in use or not local?)";
  mg_set_request_handler(impl_->ctx, "/api/status$", &Impl::on_status, impl_.get());
  mg_set_request_handler(impl_->ctx, "/api/command$", &Impl::on_command, impl_.get());
  mg_set_request_handler(impl_->ctx, "/api/watch$", &Impl::on_watch, impl_.get());
  mg_set_websocket_handler(impl_->ctx, "/ws$", &Impl::on_ws_connect, &Impl::on_ws_ready, &Impl::on_ws_data,
                           &Impl::on_ws_close, impl_.get());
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
