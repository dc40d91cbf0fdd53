#include "planning_host/trace.hpp"

#include <cstdio>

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

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      out += b;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string json_state(State s) {
  return "{\"x\":" + std::to_string(s.x) + ",\"y\":" + std::to_string(s.y) + ",\"dir\":\"" + route::dir_letter(s.dir) + "\"}";
}
std::string json_cell(Cell c) { return "[" + std::to_string(c.x) + "," + std::to_string(c.y) + "]"; }

std::string json_estimate(const StateEstimate& e) {
  return "{\"from\":" + json_state(e.from) + ",\"along\":[" + std::to_string(e.along_lo) + "," +
         std::to_string(e.along_hi) + "],\"best\":" + json_state(e.best()) + ",\"low\":" + json_state(e.at(e.along_lo)) +
         ",\"high\":" + json_state(e.at(e.along_hi)) + ",\"trusted\":" + (e.trusted ? "true" : "false") + ",\"text\":" + json_string(e.to_string()) + "}";
}

std::string json_finding(const HistoryEntry& h) {
  return "{\"cell\":" + json_cell(h.cell) + ",\"from\":" + json_state(h.from) + ",\"along\":[" +
         std::to_string(h.along_lo) + "," + std::to_string(h.along_hi) + "],\"reason\":" +
         json_string(route::fail_reason_name(h.reason)) + ",\"distance_m\":" + num(h.distance_m) +
         ",\"when\":" + json_string(h.when) + ",\"source\":" + json_string(h.source) + "}";
}

std::string joined(const std::vector<std::string>& words, const char* sep, bool quote) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : sep) + (quote ? json_string(w) : w);
  return out;
}

std::string json_question(const OperatorQuestion& q) {
  return ",\"id\":" + std::to_string(q.id) + ",\"kind\":" + json_string(q.kind) + ",\"text\":" + json_string(q.text) +
         ",\"choices\":[" + joined(q.choices, ",", true) + "],\"automatic\":" + json_string(q.automatic);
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
           joined(e.question->choices, ", ", false);
      break;
    case TraceType::Answer: t += "#" + std::to_string(e.question->id) + " " + e.note; break;
  }
  return t;
}

std::string to_json(const std::vector<TraceEvent>& events) {
  std::string out = "[\n";
  for (std::size_t i = 0; i < events.size(); ++i) {
    const TraceEvent& e = events[i];
    std::string o = "{\"seq\":" + std::to_string(i) + ",\"type\":\"" + std::string(trace_type_name(e.type)) + "\"";
    switch (e.type) {
      case TraceType::Possibilities:
        o += ",\"state\":" + json_state(e.state) + ",\"subgoal\":" + json_state(e.other.value_or(e.state)) + ",\"ranked\":[";
        for (std::size_t k = 0; k < e.ranked.size(); ++k) {
          const auto& p = e.ranked[k];
          o += std::string(k ? "," : "") + "{\"rule\":" + json_string(p.rule) + ",\"action\":" +
               json_string(route::action_name(p.action)) + ",\"state\":" + json_state(p.state) + ",\"enters\":" +
               json_cell(p.enters) + ",\"reached\":" + json_state(p.reached) + ",\"score\":[" + num(p.score.v[0]) + "," +
               num(p.score.v[1]) + "," + num(p.score.v[2]) + "]}";
        }
        o += "]";
        break;
      case TraceType::DeqPPush:
        o += ",\"state\":" + json_state(e.state) + ",\"action\":" +
             (e.action ? json_string(route::action_name(*e.action)) : "null") + ",\"from\":" +
             (e.other ? json_state(*e.other) : "null");
        break;
      case TraceType::Transfer:
        o += ",\"id\":" + std::to_string(e.id) + ",\"state\":" + json_state(e.state) + ",\"action\":" +
             json_string(route::action_name(*e.action)) + ",\"target\":" + json_state(e.other.value_or(e.state));
        break;
      case TraceType::Exec:
        o += ",\"id\":" + std::to_string(e.id) + ",\"state\":" + json_state(e.state) + ",\"action\":" +
             json_string(route::action_name(*e.action)) + ",\"result\":\"" + (e.ok ? "ok" : "fail") + "\",\"reason\":" +
             json_string(route::fail_reason_name(e.report.reason)) + ",\"last_decision_point\":" +
             json_cell(e.report.last_decision_point) + ",\"heading\":\"" + route::dir_letter(e.report.heading) +
             "\",\"distance_m\":" + num(e.report.distance_since_dp_m) +
             ",\"position_trusted\":" + (e.report.position_trusted ? "true" : "false");
        break;
      case TraceType::Estimate: o += ",\"estimate\":" + json_estimate(*e.estimate); break;
      case TraceType::History: o += ",\"finding\":" + json_finding(*e.finding); break;
      case TraceType::Backtrack: o += ",\"state\":" + json_state(e.state); break;
      case TraceType::Cancel: o += ",\"id\":" + std::to_string(e.id) + ",\"note\":" + json_string(e.note); break;
      case TraceType::Replan: o += ",\"state\":" + json_state(e.state) + ",\"note\":" + json_string(e.note); break;
      case TraceType::Operator: o += ",\"note\":" + json_string(e.note); break;
      case TraceType::Goal: o += ",\"state\":" + json_state(e.state); break;
      case TraceType::Unreachable: o += ",\"note\":" + json_string(e.note); break;
      case TraceType::Question: o += ",\"state\":" + json_state(e.state) + json_question(*e.question); break;
      case TraceType::Answer:
        o += ",\"id\":" + std::to_string(e.question->id) + ",\"kind\":" + json_string(e.question->kind) +
             ",\"choice\":" + json_string(e.note) + ",\"automatic\":" + json_string(e.question->automatic) +
             ",\"state\":" + json_state(e.state);
        break;
    }
    out += "  " + o + "}" + (i + 1 < events.size() ? ",\n" : "\n");
  }
  return out + "]\n";
}

}  // namespace rig::planning
