#include "record/run_sources.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "link/messages.hpp"

namespace rig::record {

namespace {

// The first bus time of each (node, action id) among frames of one application type.
std::map<std::pair<int, int>, std::uint64_t> first_frames(const std::vector<CanLine>& can, link::MsgType type) {
  std::map<std::pair<int, int>, std::uint64_t> first;
  for (const CanLine& c : can) {
    link::DecodedFrame d;
    if (link::decode_frame(c.frame, d) != link::FrameError::None || d.type != type) continue;
    const auto* app = std::get_if<link::AppMessage>(&d.body);
    if (!app) continue;
    int id = -1;
    if (const auto* r = std::get_if<link::ExecReportMsg>(app)) id = r->action_id;
    if (const auto* a = std::get_if<link::ActionAssignMsg>(app)) id = a->action_id;
    if (id >= 0) first.try_emplace({d.node, id}, c.t_ns);
  }
  return first;
}

}  // namespace

std::uint64_t SimClock::to_bus_ns(double sim_s) const {
  if (anchors_.empty()) return first_ns_ + static_cast<std::uint64_t>(std::llround(std::max(0.0, sim_s) * 1e9));
  if (anchors_.size() == 1) return anchors_.front().bus_ns;
  // Between two anchors linear; outside, the nearest segment's rate goes on (in lockstep
  // the simulation runs faster than the wall), held within the bus's first and last frame.
  auto hi = std::upper_bound(anchors_.begin(), anchors_.end(), sim_s,
                             [](double s, const Anchor& a) { return s < a.sim_s; });
  hi = std::clamp(hi, anchors_.begin() + 1, anchors_.end() - 1);
  const auto lo = hi - 1;
  const double rate = static_cast<double>(hi->bus_ns - lo->bus_ns) / std::max(1e-9, hi->sim_s - lo->sim_s);
  // The offset in doubles, the epoch time in integers: doubles near 1.8e18 ns step by 256.
  const auto offset_ns = static_cast<std::int64_t>(std::llround((sim_s - lo->sim_s) * rate));
  const auto ns = static_cast<std::int64_t>(lo->bus_ns) + offset_ns;
  return static_cast<std::uint64_t>(
      std::clamp(ns, static_cast<std::int64_t>(first_ns_), static_cast<std::int64_t>(last_ns_)));
}

std::optional<std::vector<CanLine>> read_can_lines(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) { *error = path + ": cannot read the candump log"; return std::nullopt; }
  link::CandumpReader reader(in, path);
  std::vector<CanLine> lines;
  link::CandumpRecord r;
  while (reader.next(r))
    lines.push_back({r.timestamp_us * 1000, std::string(r.interface), r.frame, r.direction});
  if (!reader.error().empty()) { *error = reader.error(); return std::nullopt; }
  return lines;
}

SimClock align_truth(const RobotTruth& robot, const std::vector<CanLine>& can) {
  SimClock clock;
  if (!can.empty()) clock.set_bus_span(can.front().t_ns, can.back().t_ns);
  const auto reports = first_frames(can, link::MsgType::ExecReport);
  std::uint64_t last_ns = 0;
  for (const sim::TruthEntry& e : robot.entries) {
    if (e.kind != sim::TruthEntry::Kind::ActionEnded) continue;
    const auto r = reports.find({robot.node, e.action_id});
    // Anchors keep both clocks' order: a report seen out of order (a resent one) is left
    // out, and so is a sim moment already anchored (an action ended twice, after a restart).
    if (r == reports.end() || r->second <= last_ns) continue;
    if (clock.anchors() > 0 && e.t_s <= clock.last_sim_s()) continue;
    clock.add_anchor(e.t_s, r->second);
    last_ns = r->second;
  }
  return clock;
}

std::optional<nlohmann::ordered_json> read_trace(const std::string& path, const std::vector<CanLine>& can,
                                         std::string* error) {
  std::ifstream in(path);
  if (!in) { *error = path + ": cannot read the trace"; return std::nullopt; }
  nlohmann::ordered_json trace = nlohmann::ordered_json::parse(in, nullptr, false);
  if (trace.is_discarded() || !trace.is_array()) {
    *error = path + ":1: not a JSON array (planning_host/TRACE.md)";
    return std::nullopt;
  }
  const auto reports = first_frames(can, link::MsgType::ExecReport);
  const auto assigns = first_frames(can, link::MsgType::ActionAssign);
  std::uint64_t t_ns = can.empty() ? 0 : can.front().t_ns;
  // The planner's ids are not the wire's: after each failed report what it hands out is
  // numbered kFailureIdGap further on (planning_host/link_server.cpp; PROTOCOL.md).
  std::uint32_t id_skip = 0;
  std::map<int, int> wire_id;  // trace id -> wire id, from the transfer
  for (std::size_t i = 0; i < trace.size(); ++i) {
    nlohmann::ordered_json& e = trace[i];
    if (!e.is_object() || !e.contains("type") || !e["type"].is_string()) {
      *error = path + ": event " + std::to_string(i) + ": no \"type\"";
      return std::nullopt;
    }
    const std::string type = e["type"];
    const bool has_id = e.contains("id") && e["id"].is_number_integer();
    if (type == "transfer" && has_id)
      wire_id[e["id"].get<int>()] = static_cast<int>((e["id"].get<std::uint32_t>() + id_skip) % 2048);
    if ((type == "exec" || type == "transfer") && has_id && wire_id.contains(e["id"].get<int>())) {
      const auto& frames = type == "exec" ? reports : assigns;
      const auto f = frames.find({1, wire_id[e["id"].get<int>()]});
      if (f != frames.end()) t_ns = std::max(t_ns, f->second);
    }
    if (type == "exec" && e.value("result", "") == "fail") id_skip += link::kFailureIdGap;
    e["t_ns"] = t_ns;
  }
  return trace;
}

std::optional<std::vector<TextLine>> read_operator_log(const std::string& path, std::string* error) {
  std::vector<TextLine> lines;
  std::ifstream in(path);
  if (!in) return lines;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string kind;
    double epoch_s = 0;
    if (!(fields >> kind >> epoch_s)) {
      *error = path + ":" + std::to_string(number) + ": expected KIND EPOCH_SECONDS TEXT";
      return std::nullopt;
    }
    std::string rest;
    std::getline(fields >> std::ws, rest);
    lines.push_back({static_cast<std::uint64_t>(std::llround(epoch_s * 1e9)), "operator", kind + " " + rest});
  }
  return lines;
}

}  // namespace rig::record
