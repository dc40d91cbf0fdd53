#include "planning_host/live_view.hpp"

#include <chrono>
#include <map>
#include <variant>

#include "foxglove/foxglove_server.hpp"
#include "foxglove/planner_streams.hpp"
#include "planning_host/console/console_server.hpp"
#include "planning_host/console/console_token.hpp"
#include "planning_host/trace_json.hpp"

namespace rig::planning {

namespace {

constexpr std::chrono::seconds kMapPeriod{1};  // between /map messages

std::uint64_t realtime_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

// The streams' channels on the server, each made when its first message comes.
class LiveSink final : public foxglove::StreamSink {
 public:
  explicit LiveSink(foxglove::FoxgloveServer& server) : server_(server) {}
  std::uint32_t channel(const std::string& topic, const foxglove::SchemaText& schema) override {
    const auto c = ids_.find(topic);
    if (c != ids_.end()) return c->second;
    return ids_[topic] = server_.add_channel({topic, schema.name, schema.text});
  }
  void write(std::uint32_t channel, std::uint64_t t_ns, const foxglove::Json& message) override {
    server_.publish(channel, t_ns, message.dump());
  }

 private:
  foxglove::FoxgloveServer& server_;
  std::map<std::string, std::uint32_t> ids_;
};

}  // namespace

struct PlannerLiveView::Impl {
  foxglove::FoxgloveServer server;
  LiveSink sink{server};
  foxglove::PlannerStreams streams{sink};
  std::optional<route::RouteMap> map;
  std::size_t published = 0;  // trace events so far
  std::chrono::steady_clock::time_point last_map{};
  std::string url;
};

void add_live_view_option(CLI::App& app, std::string& address) {
  app.add_option("--foxglove", address,
                 "also serve the planner's streams live over the Foxglove WebSocket protocol\n"
                 "(foxglove.websocket.v1; Foxglove or Lichtblick): /map, /routes, /deq,\n"
                 "/belief/pose, /estimate/poses, /log as run.mcap has them (record/README.md).\n"
                 "With --console it needs the console's token on every address, given in the\n"
                 "URL: ws://ADDR:PORT/?token=TOKEN; without, it serves loopback only, to anyone")
      ->type_name("ADDR:PORT");
}

PlannerLiveView::PlannerLiveView() : impl_(std::make_unique<Impl>()) {}
PlannerLiveView::~PlannerLiveView() { impl_->server.stop(); }

std::optional<std::string> PlannerLiveView::start(const std::string& address, const std::string& console_token_file,
                                                  const route::RouteMap& map) {
  const auto parsed = parse_console_address(address);
  if (const auto* e = std::get_if<std::string>(&parsed)) return "--foxglove: " + *e;
  const auto& a = std::get<ConsoleAddress>(parsed);
  if (address.find(':') == std::string::npos) return "--foxglove '" + address + "': expected ADDR:PORT";
  foxglove::ServerAccess access{.host = a.host, .port = a.port, .token = ""};
  // The console's rule (issue 26): with a console, reading the run's state needs its token
  // on every address, loopback included; without one only loopback is served.
  if (!console_token_file.empty()) {
    if (auto err = read_token_file(console_token_file, access.token)) return "--foxglove: " + *err;
  } else if (!a.loopback() && a.host.rfind("127.", 0) != 0) {
    return "--foxglove " + address + ": an address other than loopback needs a credential, the console's token: "
           "add --console (clients then connect to ws://" + address + "/?token=TOKEN)";
  }
  if (auto err = impl_->server.start(access)) return "--foxglove " + *err;
  impl_->map = map;
  impl_->sink.channel("/map", foxglove::scene_update_schema());
  impl_->streams.declare_channels();
  impl_->url = "ws://" + address + "/" + (access.token.empty() ? "" : "?token=TOKEN");
  return std::nullopt;
}

void PlannerLiveView::publish(const std::vector<TraceEvent>& trace) {
  const auto now = std::chrono::steady_clock::now();
  if (now - impl_->last_map >= kMapPeriod) {
    const std::uint64_t t_ns = realtime_ns();
    impl_->sink.write(impl_->sink.channel("/map", foxglove::scene_update_schema()), t_ns,
                      foxglove::map_update(*impl_->map, {}, t_ns));
    impl_->last_map = now;
  }
  for (; impl_->published < trace.size(); ++impl_->published) {
    foxglove::Json e = trace_event_json(trace[impl_->published], impl_->published);
    e["t_ns"] = realtime_ns();
    impl_->streams.event(e);
  }
}

std::string PlannerLiveView::url() const { return impl_->url; }

}  // namespace rig::planning
