// FoxgloveServer: channels served live over the Foxglove WebSocket protocol (subprotocol
// "foxglove.websocket.v1", the one Foxglove and Lichtblick require), on CivetWeb:
//   on connect   the server sends serverInfo, then advertise (every channel: id, topic,
//                encoding "json", schemaName, schema, schemaEncoding "jsonschema");
//   client       {"op":"subscribe","subscriptions":[{"id":S,"channelId":C}]} and
//                {"op":"unsubscribe","subscriptionIds":[S]} (text frames);
//   server       each message on a subscribed channel as one binary frame: opcode 0x01,
//                uint32 subscription id, uint64 log time [ns], payload (little-endian).
// Binds loopback only (127.0.0.0/8 or localhost): it takes no credential, so it is not
// offered on other addresses. Channels are fixed before start(). publish() writes to every
// subscriber in the caller's thread (a slow client slows the publisher: for tools, not for
// a real-time loop). Thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace rig::record {

struct LiveChannel {
  std::string topic, schema_name, schema;  // schema: JSON Schema text
};

class FoxgloveServer {
 public:
  FoxgloveServer();
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;
  std::uint32_t add_channel(LiveChannel channel);  // ids 1, 2, ...; before start()
  // Listens on host:port (host 127.x.y.z or localhost); an error message if it cannot.
  std::optional<std::string> start(const std::string& host, int port);
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string_view payload);
  std::size_t clients() const;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rig::record
