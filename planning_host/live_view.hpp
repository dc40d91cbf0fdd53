// The planner's live view (issue 31 point 2): `planning_host serve --foxglove ADDR:PORT`
// serves, over the Foxglove WebSocket protocol (foxglove/foxglove_server.hpp), the planner's
// streams as run.mcap has them (foxglove/planner_streams.hpp: /routes, /deq, /belief/pose,
// /estimate/poses, /log from the trace events, one code) and /map once a second (a viewer
// that joins late still gets it). Each trace event is stamped with CLOCK_REALTIME [ns] when
// the planner's thread takes it, the clock candump stamps the bus with.
//
// Credential, the console's rules (console_server.hpp; issue 26: reading the state needs
// the token as much as commands do): with --console the view needs the console's token on
// every address, loopback included, which the client puts in the URL,
// ws://ADDR:PORT/?token=TOKEN, as a Foxglove client cannot send a header. Without a
// console there is no token: the view is served on loopback only, to anyone who reaches it
// there (read only, it takes no command), and any other address is refused.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "planning_host/trace.hpp"
#include "route/route_map.hpp"
#include "util/cli.hpp"

namespace rig::planning {

// --foxglove ADDR:PORT.
void add_live_view_option(CLI::App& app, std::string& address);

class PlannerLiveView {
 public:
  PlannerLiveView();
  ~PlannerLiveView();
  // Listens on `address` ("ADDR:PORT"); `console_token_file` "" without a console. An error
  // naming --foxglove if it cannot (bad address, non-loopback without a token, port in use).
  std::optional<std::string> start(const std::string& address, const std::string& console_token_file,
                                   const route::RouteMap& map);
  // On the planner's thread, each round: publishes the events of `trace` not yet published.
  void publish(const std::vector<TraceEvent>& trace);
  std::string url() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rig::planning
