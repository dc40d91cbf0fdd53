// The live view (live_view.hpp) against a Foxglove WebSocket client (CivetWeb's): the §3.1
// run's streams as the client receives them equal those run.mcap's code makes of the same
// trace; the server's credential rules.
#include <civetweb.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <condition_variable>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "foxglove/foxglove_server.hpp"
#include "foxglove/planner_streams.hpp"
#include "planning_host/console/console_token.hpp"
#include "planning_host/live_view.hpp"
#include "planning_host/trace_json.hpp"
#include "test_support.hpp"

namespace rig::planning {
namespace {

using foxglove::Json;
using testing::load_map;
using route::Dir;
using route::State;

constexpr auto kPatience = std::chrono::seconds(60);  // a missing message fails; speed never does

int test_port(int offset) { return 20000 + static_cast<int>(getpid() % 20000) + offset; }

// A Foxglove client: keeps the channels advertised and the messages received per channel.
struct Client {
  std::mutex mu;
  std::condition_variable changed;
  std::map<std::string, std::uint32_t> channel_of;  // topic -> channel id
  std::map<std::uint32_t, std::vector<Json>> received;  // subscription id (= channel id) -> payloads
  bool server_info = false;
  mg_connection* conn = nullptr;

  static int on_data(mg_connection*, int bits, char* data, std::size_t size, void* self) {
    auto& c = *static_cast<Client*>(self);
    std::lock_guard lock(c.mu);
    if ((bits & 0x0F) == MG_WEBSOCKET_OPCODE_TEXT) {
      const auto j = Json::parse(data, data + size);
      if (j["op"] == "serverInfo") c.server_info = true;
      if (j["op"] == "advertise")
        for (const auto& ch : j["channels"]) c.channel_of[ch["topic"]] = ch["id"];
    } else if ((bits & 0x0F) == MG_WEBSOCKET_OPCODE_BINARY && size >= 13 && data[0] == 0x01) {
      std::uint32_t sub = 0;
      for (int i = 0; i < 4; ++i) sub |= std::uint32_t{static_cast<std::uint8_t>(data[1 + i])} << (8 * i);
      c.received[sub].push_back(Json::parse(data + 13, data + size));
    }
    c.changed.notify_all();
    return 1;
  }
  bool connect(int port, const std::string& path) {
    char error[256] = "";
    conn = mg_connect_websocket_client("127.0.0.1", port, 0, error, sizeof error, path.c_str(), nullptr, &on_data,
                                       nullptr, this);
    return conn != nullptr;
  }
  template <typename P> bool wait(P done) {
    std::unique_lock lock(mu);
    return changed.wait_for(lock, kPatience, [&] { return done(); });
  }
  void subscribe_all() {
    Json subs = Json::array();
    {
      std::lock_guard lock(mu);
      for (const auto& [topic, id] : channel_of) subs.push_back({{"id", id}, {"channelId", id}});
    }
    const std::string text = Json{{"op", "subscribe"}, {"subscriptions", subs}}.dump();
    mg_websocket_client_write(conn, MG_WEBSOCKET_OPCODE_TEXT, text.data(), text.size());
  }
  std::size_t count(const std::string& topic) {
    const auto c = channel_of.find(topic);
    return c == channel_of.end() ? 0 : received[c->second].size();
  }
  ~Client() {
    if (conn) mg_close_connection(conn);
  }
};

// run.mcap's side: the payloads PlannerStreams writes, per topic.
struct Collect final : foxglove::StreamSink {
  std::map<std::string, std::uint32_t> ids;
  std::map<std::uint32_t, std::vector<Json>> messages;
  std::uint32_t channel(const std::string& topic, const foxglove::SchemaText&) override {
    return ids.emplace(topic, static_cast<std::uint32_t>(ids.size() + 1)).first->second;
  }
  void write(std::uint32_t c, std::uint64_t, const Json& m) override { messages[c].push_back(m); }
};

// A payload without what depends on when it was sent: its timestamps (and a /log line's
// text, which holds the event's time).
Json timeless(Json j) {
  if (j.is_object()) {
    j.erase("timestamp");
    if (j.contains("level")) j.erase("message");
    for (auto& [k, v] : j.items()) v = timeless(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = timeless(v);
  }
  return j;
}

TEST(LiveView, ClientReceivesTheRunsStreamsAsRunMcapHasThem) {
  const route::RouteMap map = load_map("etl1975.map");
  PlannerLiveView live;
  const int port = test_port(0);
  ASSERT_EQ(live.start("127.0.0.1:" + std::to_string(port), "", map), std::nullopt);
  Client client;
  ASSERT_TRUE(client.connect(port, "/"));
  const std::vector<std::string> topics = {"/map", "/routes", "/deq", "/belief/pose", "/estimate/poses", "/log"};
  ASSERT_TRUE(client.wait([&] { return client.server_info && client.channel_of.size() == topics.size(); }));
  for (const auto& t : topics) EXPECT_TRUE(client.channel_of.contains(t)) << t;
  client.subscribe_all();
  // Nothing tells a client its subscription is in force but a message: /map comes each second.
  bool subscribed = false;
  for (auto until = std::chrono::steady_clock::now() + kPatience; !subscribed && std::chrono::steady_clock::now() < until;) {
    live.publish({});
    std::unique_lock lock(client.mu);
    subscribed = client.changed.wait_for(lock, std::chrono::milliseconds(200), [&] { return client.count("/map") >= 1; });
  }
  ASSERT_TRUE(subscribed);

  Planner planner(map, {}, PlannerConfig{}, testing::fixed_clock);
  const State start{3, 3, Dir::S}, goal{15, 3, Dir::N};
  ASSERT_FALSE(planner.start(start, goal));
  SimExecutor world(map, {{7, 9}}, start);
  const SimRun run = drive(planner, world, 2, [&](std::size_t) { live.publish(planner.trace()); });
  ASSERT_EQ(run.status, PlannerStatus::AtGoal);
  live.publish(planner.trace());

  Collect expected;
  foxglove::PlannerStreams streams(expected);
  for (std::size_t i = 0; i < planner.trace().size(); ++i) {
    Json e = trace_event_json(planner.trace()[i], i);
    e["t_ns"] = 0;
    streams.event(e);
  }
  ASSERT_TRUE(client.wait([&] {
    for (const auto& [topic, id] : expected.ids) if (client.count(topic) != expected.messages[id].size()) return false;
    return true;
  }));
  std::lock_guard lock(client.mu);
  // The run failed at (7,9) once: every stream has messages, the estimate one.
  EXPECT_EQ(expected.messages[expected.ids["/log"]].size(), planner.trace().size());
  EXPECT_EQ(expected.messages[expected.ids["/estimate/poses"]].size(), 1u);
  for (const auto& [topic, id] : expected.ids) {
    const auto& got = client.received[client.channel_of[topic]];
    const auto& want = expected.messages[id];
    ASSERT_EQ(got.size(), want.size()) << topic;
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(timeless(got[i]), timeless(want[i])) << topic << " #" << i;
  }
}

TEST(LiveView, RefusesAnAddressOtherThanLoopbackWithoutTheConsolesToken) {
  PlannerLiveView live;
  const auto err = live.start("192.0.2.1:" + std::to_string(test_port(1)), "", load_map("etl1975.map"));
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("--console"), std::string::npos) << *err;
  EXPECT_NE(err->find("?token=TOKEN"), std::string::npos) << *err;
  EXPECT_TRUE(live.start("127.0.0.1", "", load_map("etl1975.map")).has_value());  // no port
}

// With a console its token is needed on loopback too (the console's reads need it).
TEST(LiveView, WithAConsoleNeedsItsTokenOnLoopbackToo) {
  const std::string dir = ::testing::TempDir() + "live_view_token." + std::to_string(getpid());
  const std::string token = "fedcba9876543210fedcba9876543210";
  ASSERT_EQ(write_token_file(dir, token), std::nullopt);
  PlannerLiveView live;
  const int port = test_port(3);
  ASSERT_EQ(live.start("127.0.0.1:" + std::to_string(port), dir, load_map("etl1975.map")), std::nullopt);
  Client without;
  EXPECT_FALSE(without.connect(port, "/"));
  Client with;
  ASSERT_TRUE(with.connect(port, "/?token=" + token));
  EXPECT_TRUE(with.wait([&] { return with.server_info && with.channel_of.contains("/deq"); }));
  std::remove(dir.c_str());
}

TEST(FoxgloveServer, WithATokenServesOnlyAUrlThatCarriesIt) {
  foxglove::FoxgloveServer server;
  const std::string token = "0123456789abcdef0123456789abcdef";
  const int port = test_port(2);
  ASSERT_EQ(server.start({.host = "127.0.0.1", .port = port, .token = token}), std::nullopt);
  for (const std::string& path : std::vector<std::string>{"/", "/?token=0123456789abcdef0123456789abcdee", "/?token=" + token.substr(1)}) {
    Client refused;
    EXPECT_FALSE(refused.connect(port, path)) << path;
  }
  EXPECT_EQ(server.refused(), 3u);
  Client client;
  ASSERT_TRUE(client.connect(port, "/?x=1&token=" + token));
  ASSERT_TRUE(client.wait([&] { return client.server_info; }));
  // A channel added while a client is connected is advertised to it.
  const auto id = server.add_channel({"/late", "rig.Late", "{}"});
  ASSERT_TRUE(client.wait([&] { return client.channel_of.contains("/late"); }));
  EXPECT_EQ(client.channel_of["/late"], id);
  EXPECT_EQ(server.refused(), 3u);
  EXPECT_EQ(foxglove::access_refusal({.host = "192.0.2.1", .port = port, .token = ""}).has_value(), true);
  EXPECT_EQ(foxglove::access_refusal({.host = "192.0.2.1", .port = port, .token = token}), std::nullopt);
}

}  // namespace
}  // namespace rig::planning
