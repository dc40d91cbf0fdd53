#include "foxglove/planner_streams.hpp"

#include <algorithm>
#include <numbers>

#include "link/describe.hpp"

namespace rig::foxglove {

namespace {

constexpr double kCell_m = 0.5;  // [m] between cell centres (the truth log's world frame)

double heading_rad(const std::string& dir) {
  if (dir == "E") return 0.0;
  if (dir == "N") return std::numbers::pi / 2;
  if (dir == "W") return std::numbers::pi;
  return -std::numbers::pi / 2;
}

}  // namespace

double cell_x_m(int cx) { return kCell_m * cx; }
double cell_y_m(int cy) { return -kCell_m * cy; }
Json state_pose(const Json& s) {
  return pose_json(cell_x_m(s.value("x", 0)), cell_y_m(s.value("y", 0)), heading_rad(s.value("dir", "S")));
}

Json line_primitive(int type, double thickness_m, const Json& color) {
  return {{"type", type}, {"pose", pose_json(0, 0, 0)}, {"thickness", thickness_m}, {"scale_invariant", false},
          {"points", Json::array()}, {"color", color}, {"colors", Json::array()}, {"indices", Json::array()}};
}
Json point(double x_m, double y_m, double z_m) { return {{"x", x_m}, {"y", y_m}, {"z", z_m}}; }

Json log_message(std::uint64_t t_ns, LogLevel level, const std::string& name, const std::string& text) {
  return {{"timestamp", time_json(t_ns)}, {"level", static_cast<int>(level)}, {"message", text},
          {"name", name}, {"file", ""}, {"line", 0}};
}

Json map_update(const route::RouteMap& map, std::span<const route::Cell> true_blocks, std::uint64_t t_ns) {
  Json e = scene_entity(t_ns, kWorldFrame, "map");
  Json lines = line_primitive(2, 0.05, color_json(0.85, 0.85, 0.85, 1));
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x)
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (!map.is_route({x, y}) || !map.is_route({x + dx, y + dy})) continue;
        lines["points"].push_back(point(cell_x_m(x), cell_y_m(y)));
        lines["points"].push_back(point(cell_x_m(x + dx), cell_y_m(y + dy)));
      }
  e["lines"].push_back(lines);
  for (const route::Cell& b : true_blocks)
    e["cubes"].push_back({{"pose", pose_json(cell_x_m(b.x), cell_y_m(b.y), 0)},
                          {"size", point(0.3, 0.3, 0.2)}, {"color", color_json(0.8, 0.1, 0.1, 1)}});
  return {{"deletions", Json::array()}, {"entities", {e}}};
}

Json can_message(std::uint64_t t_ns, const std::string& interface, const link::CanFrame& frame,
                 link::FrameDirection direction) {
  Json data = Json::array();
  for (std::size_t i = 0; i < frame.len; ++i) data.push_back(frame.data[i]);
  const char* dir = direction == link::FrameDirection::Sent ? "T"
                    : direction == link::FrameDirection::Received ? "R" : "";
  return {{"timestamp", time_json(t_ns)}, {"interface", interface},
          {"id", frame.id}, {"extended", frame.extended}, {"remote", frame.remote},
          {"error", frame.error}, {"fd", frame.fd}, {"flags", frame.fd_flags},
          {"brs", (frame.fd_flags & 1) != 0}, {"esi", (frame.fd_flags & 2) != 0},
          {"direction", dir}, {"data", data}, {"text", link::describe_frame(frame)}};
}

Json pose_message(std::uint64_t t_ns, double x_m, double y_m, double theta_rad) {
  return {{"timestamp", time_json(t_ns)}, {"frame_id", kWorldFrame}, {"pose", pose_json(x_m, y_m, theta_rad)}};
}

bool PlannerStreams::apply(const std::string& type, const Json& e) {
  if (type == "deq_p_push") {
    if (e["action"].is_null()) deq_p_.clear();
    deq_p_.push_back(e["state"]);
  } else if (type == "backtrack") {
    if (!deq_p_.empty()) deq_p_.pop_back();
  } else if (type == "transfer") {
    if (!deq_p_.empty() && deq_p_.front() == e["state"]) deq_p_.pop_front();
    deq_e_.push_back({{"id", e["id"]}, {"state", e["state"]}, {"action", e["action"]}, {"target", e["target"]}});
  } else if (type == "replan") {
    deq_p_.clear();
  } else if (type == "exec" || (type == "cancel" && e.value("note", "").starts_with("confirmed"))) {
    std::erase_if(deq_e_, [&](const Json& x) { return x["id"] == e["id"]; });
  } else {
    return false;
  }
  return true;
}

void PlannerStreams::write_queues(std::uint64_t t_ns, std::uint64_t seq) {
  Json chain = line_primitive(0, 0.08, color_json(0.2, 0.5, 1.0, 1));
  for (const auto& s : deq_p_) chain["points"].push_back(state_pose(s)["position"]);
  Json handed = line_primitive(2, 0.1, color_json(0.1, 0.8, 0.3, 1));
  Json deq_e = Json::array();
  for (const auto& x : deq_e_) {
    handed["points"].push_back(state_pose(x["state"])["position"]);
    handed["points"].push_back(state_pose(x["target"])["position"]);
    deq_e.push_back(x);
  }
  Json entity = scene_entity(t_ns, kWorldFrame, "routes");
  entity["lines"] = {chain, handed};
  sink_.write(routes(), t_ns,
              {{"deletions", Json::array()}, {"entities", {entity}}});
  sink_.write(deq(), t_ns,
              {{"timestamp", time_json(t_ns)}, {"seq", seq}, {"deq_p", Json(deq_p_)}, {"deq_e", deq_e}});
}

void PlannerStreams::write_belief(std::uint64_t t_ns, const Json& state) {
  sink_.write(belief(), t_ns,
              {{"timestamp", time_json(t_ns)}, {"frame_id", kWorldFrame}, {"pose", state_pose(state)}});
}

void PlannerStreams::declare_channels() {
  routes();
  deq();
  belief();
  estimate();
  log();
}

void PlannerStreams::event(const Json& e) {
  const std::string type = e["type"];
  const std::uint64_t t_ns = e["t_ns"];
  const bool failed = type == "exec" && e.value("result", "") == "fail";
  sink_.write(log(), t_ns,
              log_message(t_ns, failed || type == "unreachable" ? LogLevel::Warning : LogLevel::Info, "planner",
                          type + " " + e.dump()));
  if (type == "exec" && !failed) {
    const auto x = std::find_if(deq_e_.begin(), deq_e_.end(), [&](const auto& d) { return d["id"] == e["id"]; });
    if (x != deq_e_.end()) write_belief(t_ns, (*x)["target"]);
  }
  if ((type == "deq_p_push" && e["action"].is_null()) || type == "replan" || type == "goal") write_belief(t_ns, e["state"]);
  if (type == "estimate") {
    const auto& est = e["estimate"];
    write_belief(t_ns, est["best"]);
    sink_.write(estimate(), t_ns,
                {{"timestamp", time_json(t_ns)}, {"frame_id", kWorldFrame},
                 {"poses", {state_pose(est["low"]), state_pose(est["best"]), state_pose(est["high"])}}});
  }
  if (apply(type, e)) write_queues(t_ns, e.value("seq", 0));
}

}  // namespace rig::foxglove
