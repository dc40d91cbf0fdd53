#include "planning_host/trace.hpp"

#include <cstdio>

#include "planning_host/trace_json.hpp"
#include "util/json_text.hpp"

namespace rig::planning {

using route::Cell;
using route::State;

std::string_view trace_type_name(TraceType t) {
  switch (t) {
    case TraceType::Possibilities: return "possibilities";
    case TraceType::DeqPPush: return "deq_p_push";
    case TraceType::Transfer: return "transfer";
    case TraceType::Exec: return "exec";
    case TraceType::Estimate: return "estimate";
    case TraceType::History: return "history";
    case TraceType::Backtrack: return "backtrack";
    case TraceType::Cancel: return "cancel";
    case TraceType::Replan: return "replan";
    case TraceType::Operator: return "operator";
    case TraceType::Goal: return "goal";
    case TraceType::Unreachable: return "unreachable";
    case TraceType::Question: return "question";
    case TraceType::Answer: return "answer";
  }
  return "invalid";
}

namespace {

std::string cell_text(Cell c) { return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")"; }

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

using json::Json;

Json json_state(State s) { return {{"x", s.x}, {"y", s.y}, {"dir", std::string(1, route::dir_letter(s.dir))}}; }
Json json_cell(Cell c) { return Json::array({c.x, c.y}); }
Json json_along(int lo, int hi) { return Json::array({lo, hi}); }

Json json_estimate(const StateEstimate& e) {
  return {{"from", json_state(e.from)}, {"along", json_along(e.along_lo, e.along_hi)}, {"best", json_state(e.best())},
          {"low", json_state(e.at(e.along_lo))}, {"high", json_state(e.at(e.along_hi))}, {"trusted", e.trusted},
          {"text", e.to_string()}};
}

Json json_finding(const HistoryEntry& h) {
  return {{"cell", json_cell(h.cell)}, {"from", json_state(h.from)}, {"along", json_along(h.along_lo, h.along_hi)},
          {"reason", route::fail_reason_name(h.reason)}, {"distance_m", json::significant(h.distance_m)},
          {"when", h.when}, {"source", h.source}};
}

std::string joined(const std::vector<std::string>& words, const char* sep) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : sep) + w;
  return out;
}

Json json_possibility(const RankedPossibility& p) {
  return {{"rule", p.rule}, {"action", route::action_name(p.action)}, {"state", json_state(p.state)},
          {"enters", json_cell(p.enters)}, {"reached", json_state(p.reached)},
          {"score", Json::array({json::significant(p.score.v[0]), json::significant(p.score.v[1]),
                                 json::significant(p.score.v[2])})}};
}

// The event's fields after seq and type, in TRACE.md's order.
void add_fields(const TraceEvent& e, Json& o) {
  switch (e.type) {
    case TraceType::Possibilities: {
      o["state"] = json_state(e.state);
      o["subgoal"] = json_state(e.other.value_or(e.state));
      Json ranked = Json::array();
      for (const auto& p : e.ranked) ranked.push_back(json_possibility(p));
      o["ranked"] = std::move(ranked);
      break;
    }
    case TraceType::DeqPPush:
      o["state"] = json_state(e.state);
      o["action"] = e.action ? Json(route::action_name(*e.action)) : Json(nullptr);
      o["from"] = e.other ? json_state(*e.other) : Json(nullptr);
      break;
    case TraceType::Transfer:
      o["id"] = e.id;
      o["state"] = json_state(e.state);
      o["action"] = route::action_name(*e.action);
      o["target"] = json_state(e.other.value_or(e.state));
      break;
    case TraceType::Exec:
      o["id"] = e.id;
      o["state"] = json_state(e.state);
      o["action"] = route::action_name(*e.action);
      o["result"] = e.ok ? "ok" : "fail";
      o["reason"] = route::fail_reason_name(e.report.reason);
      o["last_decision_point"] = json_cell(e.report.last_decision_point);
      o["heading"] = std::string(1, route::dir_letter(e.report.heading));
      o["distance_m"] = json::significant(e.report.distance_since_dp_m);
      o["position_trusted"] = e.report.position_trusted;
      break;
    case TraceType::Estimate: o["estimate"] = json_estimate(*e.estimate); break;
    case TraceType::History: o["finding"] = json_finding(*e.finding); break;
    case TraceType::Backtrack: o["state"] = json_state(e.state); break;
    case TraceType::Cancel:
      o["id"] = e.id;
      o["note"] = e.note;
      break;
    case TraceType::Replan:
      o["state"] = json_state(e.state);
      o["note"] = e.note;
      break;
    case TraceType::Operator: o["note"] = e.note; break;
    case TraceType::Goal: o["state"] = json_state(e.state); break;
    case TraceType::Unreachable: o["note"] = e.note; break;
    case TraceType::Question:
      o["state"] = json_state(e.state);
      o["id"] = e.question->id;
      o["kind"] = e.question->kind;
      o["text"] = e.question->text;
      o["choices"] = e.question->choices;
      o["automatic"] = e.question->automatic;
      break;
    case TraceType::Answer:
      o["id"] = e.question->id;
      o["kind"] = e.question->kind;
      o["choice"] = e.note;
      o["automatic"] = e.question->automatic;
      o["state"] = json_state(e.state);
      break;
  }
}

}  // namespace

std::string to_text(const TraceEvent& e) {
  std::string t = std::string(trace_type_name(e.type));
  t.resize(14, ' ');
  switch (e.type) {
    case TraceType::Possibilities: {
      t += "at " + route::to_string(e.state);
      if (e.other) t += " subgoal " + route::to_string(*e.other);
      t += ":";
      for (std::size_t i = 0; i < e.ranked.size(); ++i) {
        const auto& p = e.ranked[i];
        t += (i ? ", " : " ") + cell_text(p.enters) + " " + p.rule + " -> " + route::to_string(p.reached);
      }
      if (e.ranked.empty()) t += " none";
      break;
    }
    case TraceType::DeqPPush:
      t += route::to_string(e.state);
      if (e.action) t += "  (" + std::string(route::action_name(*e.action)) + " from " + route::to_string(*e.other) + ")";
      else t += "  (present state)";
      break;
    case TraceType::Transfer:
      t += "#" + std::to_string(e.id) + " " + route::to_string(e.state) + " " + std::string(route::action_name(*e.action));
      break;
    case TraceType::Exec:
      t += "#" + std::to_string(e.id) + " " + std::string(route::action_name(*e.action)) + " from " +
           route::to_string(e.state) + ": " + (e.ok ? "ok" : "FAIL " + std::string(route::fail_reason_name(e.report.reason)) +
                                                                  " at " + num(e.report.distance_since_dp_m) + " m along from " +
                                                                  cell_text(e.report.last_decision_point) +
                                                                  (e.report.position_trusted ? "" : " (position untrusted)"));
      break;
    case TraceType::Estimate: t += e.estimate->to_string() + " (planning from " + route::to_string(e.estimate->best()) + ")"; break;
    case TraceType::History: t += "blocked " + cell_text(e.finding->cell) + " (" + std::string(route::fail_reason_name(e.finding->reason)) + ", " + e.finding->source + ")"; break;
    case TraceType::Backtrack: t += "pop " + route::to_string(e.state); break;
    case TraceType::Cancel: t += "#" + std::to_string(e.id) + " " + e.note; break;
    case TraceType::Replan: t += "from " + route::to_string(e.state) + ": " + e.note; break;
    case TraceType::Operator: t += e.note; break;
    case TraceType::Goal: t += "reached " + route::to_string(e.state); break;
    case TraceType::Unreachable: t += e.note; break;
    case TraceType::Question:
      t += "#" + std::to_string(e.question->id) + " (" + e.question->kind + ") " + e.question->text + "; choices: " +
           joined(e.question->choices, ", ");
      break;
    case TraceType::Answer: t += "#" + std::to_string(e.question->id) + " " + e.note; break;
  }
  return t;
}

nlohmann::ordered_json trace_event_json(const TraceEvent& e, std::size_t seq) {
  Json o = {{"seq", seq}, {"type", trace_type_name(e.type)}};
  add_fields(e, o);
  return o;
}

std::string to_json(const std::vector<TraceEvent>& events) {
  // One event per line (compact), as TRACE.md shows them.
  std::string out = "[\n";
  for (std::size_t i = 0; i < events.size(); ++i)
    out += "  " + json::text(trace_event_json(events[i], i)) + (i + 1 < events.size() ? ",\n" : "\n");
  return out + "]\n";
}

}  // namespace rig::planning
