#include "planning_host/fleet/fleet_console.hpp"

#include <nlohmann/json.hpp>

#include "planning_host/console/console_json.hpp"

#include "util/fleet_colours.hpp"

namespace rig::planning::fleet {

using nlohmann::json;

namespace {

json state_json(const route::State& s) { return {{"x", s.x}, {"y", s.y}, {"dir", std::string(1, route::dir_letter(s.dir))}}; }

const link::Session* endpoint_of(const link::FleetSessions* link, const FleetServer& fleet, std::size_t i) {
  return link ? link->session(fleet.spec(i).node) : nullptr;
}

json robot_head(const FleetServer& fleet, std::size_t i) {
  return {{"name", fleet.spec(i).name}, {"node", fleet.spec(i).node}, {"colour", util::hex(util::fleet_colour(i))}};
}

// Robot i's place in the fleet plan.
json progress_json(const FleetServer& fleet, const link::FleetSessions* link, std::size_t i) {
  const FleetServer::RobotProgress p = fleet.progress(i);
  json waits = json::array();
  for (const StepRef& d : p.waits_for)
    waits.push_back({{"robot", fleet.spec(static_cast<std::size_t>(d.robot)).name}, {"step", d.step}});
  json current = nullptr;
  if (p.current)
    current = {{"motion", motion_name(p.current->motion)}, {"from", state_json(p.current->from)},
               {"to", state_json(p.current->to)}};
  return {{"step", p.step},      {"steps", p.steps},         {"phase", p.phase},
          {"current", current},  {"waits_for", waits},       {"at_goal", fleet.at_goal(i)},
          {"goal", to_string(fleet.spec(i).goal)},
          {"in_conflict", link && link->in_conflict(fleet.spec(i).node)}};
}

json history_json(const HistoryMap& h) {
  json out = json::array();
  for (const auto& e : h.entries())
    out.push_back({{"cell", json::array({e.cell.x, e.cell.y})}, {"from", state_json(e.from)},
                   {"along", {e.along_lo, e.along_hi}}, {"reason", std::string(route::fail_reason_name(e.reason))},
                   {"source", e.source}, {"when", e.when}});
  return out;
}

}  // namespace

std::string fleet_map_message(const route::RouteMap& map, const FleetServer& fleet) {
  json m = json::parse(map_message(map));
  json robots = json::array();
  for (std::size_t i = 0; i < fleet.size(); ++i) robots.push_back(robot_head(fleet, i));
  m["robots"] = robots;
  return console_json_text(m);
}

FleetConsoleView::FleetConsoleView(const FleetServer& fleet, std::uint64_t min_interval_us) : pacer_(min_interval_us) {
  views_.reserve(fleet.size());
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    views_.emplace_back(min_interval_us);
    views_.back().set_robot(fleet.spec(i).name);
  }
}

std::string FleetConsoleView::snapshot(const FleetServer& fleet, const link::FleetSessions* link, const HubStats& hub,
                                       std::uint64_t now_us) const {
  json robots = json::array();
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    json r = robot_head(fleet, i);
    r["robot"] = json::parse(views_[i].snapshot(fleet.planner(i), fleet.server(i), endpoint_of(link, fleet, i), hub, now_us));
    r["fleet"] = progress_json(fleet, link, i);
    robots.push_back(std::move(r));
  }
  const FleetServeStats& st = fleet.stats();
  json f = {{"plans", st.plans},
            {"steps_started", st.steps_started},
            {"waits_for_others", st.waits_for_others},
            {"findings_shared", st.findings_shared},
            {"replan_due", fleet.replan_due()},
            {"unreachable_reason", fleet.unreachable_reason()},
            {"finished", fleet.finished()},
            {"history", history_json(fleet.history())}};
  return console_json_text(json{{"type", "snapshot"},
              {"t_ms", now_us / 1000},
              {"robots", robots},
              {"fleet", f},
              {"console", {{"clients", hub.clients}, {"dropped", hub.dropped}, {"inbox_refused", hub.inbox_refused},
                   {"refused", hub.refused}}}});
}

void FleetConsoleView::update(const FleetServer& fleet, const link::FleetSessions* link, std::uint64_t now_us,
                              ConsoleHub& hub) {
  std::string key = fleet.status_line() + " " + std::to_string(fleet.stats().plans) + " " +
                    std::to_string(fleet.replan_due());
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    dirty_ = views_[i].observe(fleet.planner(i), fleet.server(i), endpoint_of(link, fleet, i), now_us, hub) || dirty_;
    key += " " + std::to_string(fleet.progress(i).waits_for.size());
  }
  if (key != last_key_) {
    last_key_ = std::move(key);
    dirty_ = true;
  }
  if (!pacer_.due(dirty_, now_us)) return;
  hub.publish_snapshot(snapshot(fleet, link, hub.stats(), now_us));
  pacer_.sent(now_us);
  for (ConsoleView& v : views_) v.published();
  dirty_ = false;
}

}  // namespace rig::planning::fleet
