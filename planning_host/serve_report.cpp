#include "planning_host/serve_report.hpp"

#include "util/json_text.hpp"

namespace rig::planning {

namespace {

using json::Json;

// The non-zero counters of an array indexed by an enum, by name, from index `first`.
template <class Enum, class Counters, class Name>
Json by_name(const Counters& counters, std::size_t count, std::size_t first, Name name) {
  Json out = Json::object();
  for (std::size_t i = first; i < count; ++i)
    if (counters[i]) out[std::string(name(static_cast<Enum>(i)))] = counters[i];
  return out;
}

Json transport_json(const link::SocketCanCounters& t) {
  return {{"frames_sent", t.frames_sent},
          {"send_would_block", t.send_would_block},
          {"send_failed", t.send_failed},
          {"receive_failed", t.receive_failed},
          {"frames_received", t.frames_received},
          {"error_frames", t.error_frames_received},
          {"error_classes", by_name<link::CanErrorClass>(t.error_classes, link::kCanErrorClassCount, 0,
                                                         link::can_error_class_name)},
          {"controller_rx_overflows", t.controller_rx_overflows},
          {"dropped_by_kernel", t.dropped_by_kernel}};
}

Json link_json(const link::LinkCounters& c) {
  return {{"frames_sent", c.frames_sent},
          {"frames_retransmitted", c.frames_retransmitted},
          {"frames_received", c.frames_received},
          {"messages_delivered", c.messages_delivered},
          {"duplicates_dropped", c.duplicates_dropped},
          {"link_up", c.link_up},
          {"link_down", c.link_down},
          {"peer_restarts", c.peer_restarts},
          {"auth_sent", c.auth_sent},
          {"auth_verified", c.auth_verified},
          // FrameError 0 is no error.
          {"frame_errors", by_name<link::FrameError>(c.frame_errors, link::kFrameErrorCount, 1, link::frame_error_name)}};
}

}  // namespace

std::string serve_report_json(const char* outcome, const Planner& planner, const PlannerLinkServer& server,
                              const link::SessionSnapshot& session, const link::SocketCanCounters& transport,
                              double elapsed_s) {
  const LinkServerStats& s = server.stats();
  Json history = Json::array();
  for (const auto& h : planner.history().entries())
    history.push_back({{"x", h.cell.x}, {"y", h.cell.y}, {"from", route::to_string(h.from)},
                       {"along", Json::array({h.along_lo, h.along_hi})}, {"reason", route::fail_reason_name(h.reason)}});
  Json wire_ids = Json::object();
  for (const auto& [id, wire] : server.wire_ids()) wire_ids[std::to_string(id)] = wire;
  const Json report = {
      {"outcome", outcome},
      {"goal", route::to_string(planner.goal())},
      {"present", route::to_string(planner.present_state())},
      {"elapsed_s", json::significant(elapsed_s)},
      {"unreachable_reason", planner.unreachable_reason()},
      {"planner",
       {{"requests", s.requests},
        {"assigns_sent", s.assigns_sent},
        {"assigns_resent", s.assigns_resent},
        {"reports", s.reports},
        {"failures", s.failures},
        {"duplicate_reports", s.duplicate_reports},
        {"cancels_sent", s.cancels_sent},
        {"cancelled", s.cancelled},
        {"peer_restarts", s.peer_restarts},
        {"resyncs", s.resyncs},
        {"global_expansions", planner.global_expansions()}}},
      {"history", std::move(history)},
      {"transport", transport_json(transport)},
      {"wire_ids", std::move(wire_ids)},
      {"link", link_json(session.counters)}};
  return json::text(report, 2) + "\n";
}

}  // namespace rig::planning
