#include "planning_host/fleet/fleet_report.hpp"

#include "util/json_text.hpp"

namespace rig::planning::fleet {

std::string fleet_report_json(const char* outcome, const FleetServer& fleet, const link::FleetSessions& link,
                              bool authenticated, double elapsed_s) {
  using json::Json;
  const FleetServeStats& f = fleet.stats();
  Json robots = Json::array();
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    const FleetRobotSpec& s = fleet.spec(i);
    const auto& st = fleet.server(i).stats();
    const link::Session* ep = link.session(s.node);
    const link::LinkCounters c = ep ? ep->snapshot().counters : link::LinkCounters{};
    robots.push_back({{"name", s.name},
                      {"node", int{s.node}},
                      {"goal", to_string(s.goal)},
                      {"at_goal", fleet.at_goal(i)},
                      {"present", route::to_string(fleet.planner(i).present_state())},
                      {"reports", st.reports},
                      {"left", fleet.left(i)},
                      {"failures", st.failures},
                      {"peer_restarts", st.peer_restarts},
                      {"frames_retransmitted", c.frames_retransmitted},
                      {"auth_sent", c.auth_sent},
                      {"auth_verified", c.auth_verified},
                      {"bad_mac", c.frame_errors[static_cast<std::size_t>(link::FrameError::BadMac)]},
                      {"in_conflict", link.in_conflict(s.node)}});
  }
  const Json report = {{"outcome", outcome},
                       {"elapsed_s", json::significant(elapsed_s)},
                       {"authenticated", authenticated},
                       {"fleet_plans", f.plans},
                       {"steps_started", f.steps_started},
                       {"waits_for_others", f.waits_for_others},
                       {"findings_shared", f.findings_shared},
                       {"leaves", f.leaves},
                       {"rejoins", f.rejoins},
                       {"robots", std::move(robots)}};
  return json::text(report, 2) + "\n";
}

}  // namespace rig::planning::fleet
