#include "foxglove/foxglove_server.hpp"

#include <civetweb.h>

#include <map>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "util/constant_time.hpp"

namespace rig::foxglove {

namespace {
constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kMessageData = 0x01;  // the protocol's binary opcode for a message

bool loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0; }

// The token of a request's query string ("token=..." among &-separated fields), or "".
std::string_view query_token(const char* query) {
  std::string_view q = query ? query : "";
  while (!q.empty()) {
    const auto amp = q.find('&');
    const std::string_view field = q.substr(0, amp);
    if (field.starts_with("token=")) return field.substr(6);
    q = amp == std::string_view::npos ? std::string_view{} : q.substr(amp + 1);
  }
  return {};
}

nlohmann::json channel_json(std::size_t id, const LiveChannel& c) {
  return {{"id", id}, {"topic", c.topic}, {"encoding", "json"}, {"schemaName", c.schema_name},
          {"schema", c.schema}, {"schemaEncoding", "jsonschema"}};
}
}  // namespace

std::optional<std::string> access_refusal(const ServerAccess& a) {
  if (a.token.empty() && !loopback(a.host))
    return a.host + ": the live view serves other addresses than loopback (127.0.0.1) only with a token "
           "(clients then connect to ws://" + a.host + ":PORT/?token=TOKEN)";
  if (a.host == "0.0.0.0") return "0.0.0.0: give the address clients use";
  return std::nullopt;
}

struct FoxgloveServer::Impl {
  struct Client {
    std::map<std::uint32_t, std::uint32_t> subscription_of;  // channel id -> subscription id
  };
  mutable std::mutex mu;                      // channels, clients and their subscriptions
  std::vector<LiveChannel> channels;
  std::map<mg_connection*, Client> clients;
  std::string token;
  std::uint64_t refused = 0;
  mg_context* ctx = nullptr;

  std::string advertise(std::size_t first) const {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = first; i < channels.size(); ++i) list.push_back(channel_json(i + 1, channels[i]));
    return nlohmann::json{{"op", "advertise"}, {"channels", list}}.dump();
  }

  // Before the upgrade: a token, when there is one, in the URL's query (403 otherwise).
  static int on_connect(const mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    if (s.token.empty() || util::equal_constant_time(query_token(mg_get_request_info(conn)->query_string), s.token))
      return 0;
    {
      std::lock_guard lock(s.mu);
      ++s.refused;
    }
    mg_send_http_error(const_cast<mg_connection*>(conn), 403, "%s",
                       "the live view needs its token: ws://HOST:PORT/?token=TOKEN\n");
    return 1;
  }

  static void send_text(mg_connection* conn, const std::string& text) {
    mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, text.data(), text.size());
  }

  static void on_ready(mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    std::lock_guard lock(s.mu);
    s.clients[conn] = {};
    send_text(conn, nlohmann::json{{"op", "serverInfo"}, {"name", "rig run"}, {"capabilities", nlohmann::json::array()},
                                   {"supportedEncodings", nlohmann::json::array()},
                                   {"metadata", nlohmann::json::object()}}.dump());
    send_text(conn, s.advertise(0));
  }

  // Text frames: subscribe / unsubscribe; anything else is ignored (the protocol's other
  // operations are capabilities this server does not announce).
  static int on_data(mg_connection* conn, int bits, char* data, std::size_t size, void* self) {
    auto& s = *static_cast<Impl*>(self);
    if ((bits & 0x0F) == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
    if ((bits & 0x0F) != MG_WEBSOCKET_OPCODE_TEXT) return 1;
    const auto j = nlohmann::json::parse(data, data + size, nullptr, false);
    if (!j.is_object()) return 1;
    std::lock_guard lock(s.mu);
    auto c = s.clients.find(conn);
    if (c == s.clients.end()) return 1;
    const std::string op = j.value("op", "");
    if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
      for (const auto& sub : j["subscriptions"])
        if (sub.is_object() && sub.value("channelId", 0u) >= 1 && sub.value("channelId", 0u) <= s.channels.size())
          c->second.subscription_of[sub.value("channelId", 0u)] = sub.value("id", 0u);
    } else if (op == "unsubscribe" && j.contains("subscriptionIds") && j["subscriptionIds"].is_array()) {
      for (const auto& id : j["subscriptionIds"])
        std::erase_if(c->second.subscription_of, [&](const auto& kv) { return id.is_number() && kv.second == id.get<std::uint32_t>(); });
    }
    return 1;
  }

  static void on_close(const mg_connection* conn, void* self) {
    auto& s = *static_cast<Impl*>(self);
    std::lock_guard lock(s.mu);
    s.clients.erase(const_cast<mg_connection*>(conn));
  }
};

FoxgloveServer::FoxgloveServer() : impl_(std::make_unique<Impl>()) {}
FoxgloveServer::~FoxgloveServer() { stop(); }

std::uint32_t FoxgloveServer::add_channel(LiveChannel channel) {
  std::lock_guard lock(impl_->mu);
  impl_->channels.push_back(std::move(channel));
  const std::string text = impl_->advertise(impl_->channels.size() - 1);
  for (auto& [conn, client] : impl_->clients) Impl::send_text(conn, text);
  return static_cast<std::uint32_t>(impl_->channels.size());
}

std::optional<std::string> FoxgloveServer::start(const ServerAccess& access) {
  if (auto why = access_refusal(access)) return why;
  if (!mg_check_feature(16)) return std::string("this CivetWeb has no WebSocket support");
  impl_->token = access.token;
  mg_init_library(0);
  const std::string ports =
      (access.host == "localhost" ? std::string("127.0.0.1") : access.host) + ":" + std::to_string(access.port);
  const char* options[] = {"listening_ports", ports.c_str(), "num_threads", "8", nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };
  impl_->ctx = mg_start(&callbacks, impl_.get(), options);
  if (!impl_->ctx) return "cannot listen on " + ports + " (address in use?)";
  static const char* protocols[] = {kSubprotocol};
  static mg_websocket_subprotocols subprotocols{1, protocols};
  mg_set_websocket_handler_with_subprotocols(impl_->ctx, "/$", &subprotocols, &Impl::on_connect, &Impl::on_ready,
                                             &Impl::on_data, &Impl::on_close, impl_.get());
  return std::nullopt;
}

void FoxgloveServer::publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string_view payload) {
  std::lock_guard lock(impl_->mu);
  for (auto& [conn, client] : impl_->clients) {
    const auto sub = client.subscription_of.find(channel_id);
    if (sub == client.subscription_of.end()) continue;
    std::string frame(1 + 4 + 8, '\0');
    frame[0] = static_cast<char>(kMessageData);
    for (int i = 0; i < 4; ++i) frame[1 + i] = static_cast<char>(sub->second >> (8 * i));
    for (int i = 0; i < 8; ++i) frame[5 + i] = static_cast<char>(log_time_ns >> (8 * i));
    frame.append(payload);
    mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_BINARY, frame.data(), frame.size());
  }
}

std::size_t FoxgloveServer::clients() const {
  std::lock_guard lock(impl_->mu);
  return impl_->clients.size();
}

std::uint64_t FoxgloveServer::refused() const {
  std::lock_guard lock(impl_->mu);
  return impl_->refused;
}

void FoxgloveServer::stop() {
  if (impl_->ctx) mg_stop(impl_->ctx);
  impl_->ctx = nullptr;
}

}  // namespace rig::foxglove
