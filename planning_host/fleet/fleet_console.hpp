// FleetConsoleView: the operator console's messages for a fleet (planning_host fleet-serve
// --console; the page is the one of planning_host/console/web, which draws a fleet when
// the messages say so). Runs on the planning host's loop thread, as ConsoleView:
//   welcome  {"type":"map", ..., "robots":[{name, node, colour}]}: the map once, and every
//            robot's colour (util/fleet_colours.hpp, run.png's);
//   event    each robot's trace events at once, with "robot": NAME;
//   snapshot {"type":"snapshot", "t_ms", "robots":[{name, node, colour, "robot": the
//            robot's own snapshot (ConsoleView's: present state, route, DEQ_E, DEQ_P top,
//            link of its node, truth), "fleet": its step of the fleet plan, phase, the
//            steps it waits for, at_goal, goal, in_conflict}], "fleet": {plans, waits,
//            findings, replan_due, unreachable, finished, history (the shared map)},
//            "console"} when anything changed, at most every 50 ms, at least every second.
// Cost per update: O(robots) ConsoleView updates; a snapshot is O(robots x one snapshot).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "link/fleet_link.hpp"
#include "planning_host/console/console_hub.hpp"
#include "planning_host/console/console_view.hpp"
#include "planning_host/fleet/fleet_serve.hpp"

namespace rig::planning::fleet {

std::string fleet_map_message(const route::RouteMap& map, const FleetServer& fleet);

class FleetConsoleView {
 public:
  explicit FleetConsoleView(const FleetServer& fleet, std::uint64_t min_interval_us = 50'000);
  // `link` may be null (no bus yet): every robot's link shows "none".
  void update(const FleetServer& fleet, const link::FleetSessions* link, std::uint64_t now_us, ConsoleHub& hub);
  // What the robot process offers of robot i's truth (its pose; the world is one for all).
  void set_truth(std::size_t i, TruthOffer truth) { views_[i].set_truth(std::move(truth)); }
  std::string snapshot(const FleetServer& fleet, const link::FleetSessions* link, const HubStats& hub,
                       std::uint64_t now_us) const;

 private:
  std::vector<ConsoleView> views_;  // one per robot: its events, its DEQ_E's finished entries
  SnapshotPacer pacer_;
  std::string last_key_;  // the fleet's state last seen
  bool dirty_ = true;     // it changed since the last snapshot
};

}  // namespace rig::planning::fleet
