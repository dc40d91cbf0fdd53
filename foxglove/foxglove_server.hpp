// FoxgloveServer: channels served live over the Foxglove WebSocket protocol (subprotocol
// "foxglove.websocket.v1", the one Foxglove and Lichtblick require), on CivetWeb:
//   on connect   the server sends serverInfo, then advertise (every channel: id, topic,
//                encoding "json", schemaName, schema, schemaEncoding "jsonschema");
//                a channel added later is advertised to every client when it is added;
//   client       {"op":"subscribe","subscriptions":[{"id":S,"channelId":C}]} and
//                {"op":"unsubscribe","subscriptionIds":[S]} (text frames);
//   server       each message on a subscribed channel as one binary frame: opcode 0x01,
//                uint32 subscription id, uint64 log time [ns], payload (little-endian).
//
// Who may connect (a Foxglove client cannot send a header, so a credential travels in the
// URL): with no token the server binds loopback only (127.0.0.0/8 or localhost) and
// serves anyone who reaches it there (read only: it takes no command); with a token
// (planning_host/console/console_token.hpp's form) it binds any address and refuses, with
// 403 before the upgrade, every connection whose URL is not ws://ADDR:PORT/?token=TOKEN.
// publish() writes to every subscriber in the caller's thread (a slow client slows the
// publisher by its socket's buffer). Thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace rig::foxglove {

struct LiveChannel {
  std::string topic, schema_name, schema;  // schema: JSON Schema text
};

struct ServerAccess {
  std::string host = "127.0.0.1";  // dotted quad or "localhost"
  int port = 0;
  std::string token;  // "": loopback only, no credential
};

// Why `a` may not be served, if so (a non-loopback address without a token).
std::optional<std::string> access_refusal(const ServerAccess& a);

class FoxgloveServer {
 public:
  FoxgloveServer();
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;
  std::uint32_t add_channel(LiveChannel channel);  // ids 1, 2, ...; before or after start()
  // Listens; an error message if it cannot (access_refusal, address in use).
  std::optional<std::string> start(const ServerAccess& access);
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string_view payload);
  std::size_t clients() const;
  std::uint64_t refused() const;  // connections refused for a missing or wrong token
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rig::foxglove
