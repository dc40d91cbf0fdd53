#include "planning_host/console/console_view.hpp"

#include <nlohmann/json.hpp>

#include "planning_host/console/console_json.hpp"
#include "planning_host/trace_json.hpp"

namespace rig::planning {

using nlohmann::json;

namespace {

constexpr std::size_t kRecentEntries = 24;   // finished DEQ_E entries shown
constexpr std::size_t kDeqPShown = 8;         // newest DEQ_P nodes shown
constexpr std::uint64_t kMaxSnapshotGap_us = 1'000'000;

json state_json(const route::State& s) { return {{"x", s.x}, {"y", s.y}, {"dir", std::string(1, route::dir_letter(s.dir))}}; }
json cell_json(const route::Cell& c) { return json::array({c.x, c.y}); }

const char* status_name(PlannerStatus s) {
  switch (s) {
    case PlannerStatus::Planning: return "planning";
    case PlannerStatus::AtGoal: return "goal";
    case PlannerStatus::Unreachable: return "unreachable";
  }
  return "planning";
}

json possibility_json(const RoutePossibility& p) {
  return {{"rule", p.rule}, {"action", std::string(route::action_name(p.action))}, {"state", state_json(p.state)},
          {"reached", state_json(p.reached)}, {"score", p.score.v}};
}

json deq_p_json(const RoutePss& pss) {
  json out = json::array();
  const auto& nodes = pss.deq_p().nodes;
  for (std::size_t i = 0; i < nodes.size() && i < kDeqPShown; ++i) {
    const auto& n = nodes[i];
    json untried = json::array();
    for (const auto& p : n.untried) untried.push_back(possibility_json(p));
    out.push_back({{"state", state_json(n.state)}, {"expanded", n.expanded}, {"untried", untried},
                   {"chosen", n.chosen ? possibility_json(*n.chosen) : json(nullptr)},
                   {"deq_e_id", n.deq_e_id}, {"retracting", n.retracting}});
  }
  return out;
}

// The planned route: DEQ_P's chain from the oldest (the robot) to the newest state.
json route_json(const RoutePss& pss) {
  json out = json::array();
  const auto& nodes = pss.deq_p().nodes;
  for (auto it = nodes.rbegin(); it != nodes.rend(); ++it) out.push_back(state_json(it->state));
  return out;
}

json link_json(const link::Session* ep, double fps_sent, double fps_received) {
  if (!ep) return {{"state", "none"}};
  const link::SessionSnapshot snap = ep->snapshot();
  const auto& c = snap.counters;
  json errors = json::object();
  for (std::size_t i = 1; i < link::kFrameErrorCount; ++i)
    if (c.frame_errors[i]) errors[std::string(link::frame_error_name(static_cast<link::FrameError>(i)))] = c.frame_errors[i];
  return {{"state", std::string(link::link_state_name(snap.state))}, {"epoch", snap.local_epoch},
          {"peer_epoch", snap.peer_epoch}, {"frames_sent", c.frames_sent}, {"frames_received", c.frames_received},
          {"frames_retransmitted", c.frames_retransmitted}, {"duplicates_dropped", c.duplicates_dropped},
          {"link_up", c.link_up}, {"link_down", c.link_down}, {"peer_restarts", c.peer_restarts},
          {"fps_sent", fps_sent}, {"fps_received", fps_received}, {"errors", errors}};
}

json server_json(const LinkServerStats& s) {
  return {{"requests", s.requests}, {"assigns_sent", s.assigns_sent}, {"assigns_resent", s.assigns_resent},
          {"reports", s.reports}, {"failures", s.failures}, {"cancels_sent", s.cancels_sent},
          {"cancelled", s.cancelled}, {"resyncs", s.resyncs}};
}

}  // namespace

std::string map_message(const route::RouteMap& map) {
  json routes = json::array(), points = json::array();
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x) {
      const route::Cell c{x, y};
      if (!map.is_route(c)) continue;
      routes.push_back(cell_json(c));
      if (map.is_decision_point(c)) points.push_back(cell_json(c));
    }
  return console_json_text(json{{"type", "map"}, {"width", map.width()}, {"height", map.height()}, {"routes", routes},
              {"decision_points", points}});
}

std::string answer_message(const OperatorCommand& c, bool accepted, const std::string& text) {
  return console_json_text(json{{"type", "answer"}, {"command", to_text(c)}, {"accepted", accepted}, {"text", text}});
}

void ConsoleView::take_events(const Planner& planner, ConsoleHub& hub) {
  const auto& trace = planner.trace();
  for (; events_seen_ < trace.size(); ++events_seen_) {
    const TraceEvent& e = trace[events_seen_];
    // Strings from files (a finding's when=, source=) that are not UTF-8 become U+FFFD when
    // the message is made text (console_json.hpp).
    const json ev = json(trace_event_json(e, events_seen_));
    json m = {{"type", "event"}, {"seq", events_seen_}, {"text", to_text(e)}, {"event", ev}};
    if (!robot_.empty()) m["robot"] = robot_;
    hub.publish(console_json_text(m));
    dirty_ = true;
    const auto target = [&] {
      for (const auto& [id, t] : targets_)
        if (id == e.id) return t;
      return e.state;
    };
    const auto finish = [&](const char* status) {
      recent_.push_back({e.id, e.state, target(), e.action.value_or(route::Action::GoAhead), status});
      if (recent_.size() > kRecentEntries) recent_.pop_front();
    };
    if (e.type == TraceType::Transfer && e.other) {
      targets_.emplace_back(e.id, *e.other);
      if (targets_.size() > 2 * link::kMaxUnreportedActions) targets_.pop_front();
    } else if (e.type == TraceType::Exec) {
      finish(e.ok ? "done" : "failed");
      if (e.ok) estimate_.reset();
    } else if (e.type == TraceType::Estimate) {
      estimate_ = e;
    } else if (e.type == TraceType::Cancel && e.note.rfind("confirmed", 0) == 0) {
      finish("cancelled");
    }
  }
}

void ConsoleView::note_rates(const link::Session* ep, std::uint64_t now_us) {
  if (!ep) return;
  const link::SessionSnapshot snap = ep->snapshot();
  const auto& c = snap.counters;
  if (rate_t_us_ == 0) {
    rate_t_us_ = now_us;
    rate_sent_ = c.frames_sent;
    rate_received_ = c.frames_received;
    return;
  }
  if (now_us - rate_t_us_ < kMaxSnapshotGap_us) return;
  const double dt = static_cast<double>(now_us - rate_t_us_) / 1e6;
  fps_sent_ = static_cast<double>(c.frames_sent - rate_sent_) / dt;
  fps_received_ = static_cast<double>(c.frames_received - rate_received_) / dt;
  rate_t_us_ = now_us;
  rate_sent_ = c.frames_sent;
  rate_received_ = c.frames_received;
  dirty_ = true;
}

namespace {
json truth_pose_json(const std::optional<TruthPose>& pose) {
  if (!pose) return nullptr;  // in map cells (x east, y south, as the page draws) and the heading
  return {{"t_s", pose->t_s}, {"x", pose->x_m / route::kCellPitch_m}, {"y", -pose->y_m / route::kCellPitch_m},
          {"theta_rad", pose->theta_rad}};
}

json world_json(const std::optional<WorldOffer>& world) {
  if (!world) return nullptr;  // the robot offers no world: the page shows no world panel
  json edits = json::array();
  for (const WorldEdit& e : world->edits) {
    json j = {{"kind", std::string(world_edit_kind_name(e.kind))}, {"x", e.x_cells}, {"y", e.y_cells}};
    if (e.kind == WorldEdit::Kind::Obstacle) {
      j["side_m"] = e.side_m;
      j["side_cells"] = e.side_m / route::kCellPitch_m;
    }
    edits.push_back(std::move(j));
  }
  return {{"revision", world->revision}, {"edits", edits}, {"dropped", world->dropped}};
}
}  // namespace

std::string ConsoleView::snapshot(const Planner& planner, const PlannerLinkServer& server,
                                  const link::Session* endpoint, const HubStats& hub, std::uint64_t now_us) const {
  const RoutePss& pss = planner.pss();
  json deq_e = json::array();
  for (const Recent& r : recent_)
    deq_e.push_back({{"id", r.id}, {"state", state_json(r.state)}, {"action", std::string(route::action_name(r.action))},
                     {"target", state_json(r.target)}, {"status", r.status}});
  bool first_on_wire = true;
  for (const auto& e : pss.deq_e()) {
    std::string status = "queued";
    if (e.status == pss::DeqEStatus::CancelRequested) status = "cancel-requested";
    else if (server.on_wire(e.id) && first_on_wire) status = "running";
    if (server.on_wire(e.id)) first_on_wire = false;
    const auto wire = server.on_wire(e.id);
    deq_e.push_back({{"id", e.id}, {"state", state_json(e.state)}, {"action", std::string(route::action_name(e.action))},
                     {"target", state_json(e.target)}, {"status", status}, {"wire", wire ? json(*wire) : json(nullptr)}});
  }
  json history = json::array();
  for (const auto& h : planner.history().entries())
    history.push_back({{"cell", cell_json(h.cell)}, {"from", state_json(h.from)}, {"along", {h.along_lo, h.along_hi}},
                       {"reason", std::string(route::fail_reason_name(h.reason))}, {"source", h.source}, {"when", h.when}});
  json rules = json::array();
  for (const auto& r : pss.rules().rules()) rules.push_back(r.name);
  json estimate = nullptr;
  if (estimate_ && estimate_->estimate) {
    const StateEstimate& s = *estimate_->estimate;
    estimate = {{"from", state_json(s.from)}, {"along", {s.along_lo, s.along_hi}}, {"best", state_json(s.best())},
                {"low", state_json(s.at(s.along_lo))}, {"high", state_json(s.at(s.along_hi))}, {"trusted", s.trusted},
                {"text", to_text(*estimate_)}};
  }
  json question = nullptr;
  if (const auto& q = planner.open_question())
    question = {{"id", q->id}, {"kind", q->kind}, {"text", q->text}, {"choices", q->choices}, {"automatic", q->automatic}};
  json j = {
      {"type", "snapshot"},
      {"truth", truth_pose_json(truth_.pose)},
      {"world", world_json(truth_.world)},
      {"t_ms", now_us / 1000},
      {"planner", {{"status", status_name(planner.status())}, {"present", state_json(planner.present_state())},
                   {"goal", state_json(planner.goal())}, {"mode", planner.mode() == PlanMode::Stream ? "stream" : "full"},
                   {"criterion", pss.criterion().name}, {"rules", rules}, {"paused", server.paused()},
                   {"plan_complete", planner.plan_complete()}, {"unreachable_reason", planner.unreachable_reason()},
                   {"estimate", estimate}, {"question", question}, {"ask_operator", planner.asks_operator()},
                   {"trace_events", planner.trace().size()}}},
      {"route", route_json(pss)},
      {"deq_p", deq_p_json(pss)},
      {"deq_e", deq_e},
      {"history", history},
      {"link", link_json(endpoint, fps_sent_, fps_received_)},
      {"server", server_json(server.stats())},
      {"console", {{"clients", hub.clients}, {"dropped", hub.dropped}, {"inbox_refused", hub.inbox_refused},
                   {"refused", hub.refused}}},
  };
  return console_json_text(j);
}

void ConsoleView::update(const Planner& planner, const PlannerLinkServer& server, const link::Session* endpoint,
                         std::uint64_t now_us, ConsoleHub& hub) {
  if (!pacer_.due(observe(planner, server, endpoint, now_us, hub), now_us)) return;
  hub.publish_snapshot(snapshot(planner, server, endpoint, hub.stats(), now_us));
  pacer_.sent(now_us);
  published();
}

bool SnapshotPacer::due(bool dirty, std::uint64_t now_us) const {
  const std::uint64_t gap = now_us - last_us_;
  return gap >= min_interval_us_ && (dirty || gap >= kMaxSnapshotGap_us);
}

bool ConsoleView::observe(const Planner& planner, const PlannerLinkServer& server, const link::Session* endpoint,
                          std::uint64_t now_us, ConsoleHub& hub) {
  take_events(planner, hub);
  note_rates(endpoint, now_us);
  const auto& st = server.stats();
  std::string key = std::to_string(st.assigns_sent) + " " + std::to_string(st.cancels_sent) + " " +
                    std::to_string(server.paused()) + " " +
                    (endpoint ? std::string(link::link_state_name(endpoint->state())) : std::string());
  if (key != last_key_) {
    last_key_ = std::move(key);
    dirty_ = true;
  }
  return dirty_;
}

}  // namespace rig::planning
