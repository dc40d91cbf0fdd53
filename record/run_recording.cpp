#include "record/run_recording.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "camera_emu/camera_emu.hpp"
#include "firmware_sim/world.hpp"
#include "link/describe.hpp"
#include "record/foxglove_schemas.hpp"

namespace rig::record {

namespace {

constexpr double kCell_m = 0.5;  // [m] between cell centres (the truth log's world frame)
constexpr const char* kWorld = "world";

double cell_x_m(int cx) { return kCell_m * cx; }
double cell_y_m(int cy) { return -kCell_m * cy; }
double heading_rad(const std::string& dir) {
  if (dir == "E") return 0.0;
  if (dir == "N") return std::numbers::pi / 2;
  if (dir == "W") return std::numbers::pi;
  return -std::numbers::pi / 2;
}
Json state_pose(const Json& s) {
  return pose_json(cell_x_m(s.value("x", 0)), cell_y_m(s.value("y", 0)), heading_rad(s.value("dir", "S")));
}

std::string base64(std::span<const std::uint8_t> b) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((b.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < b.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t{b[i]} << 16) | (i + 1 < b.size() ? std::uint32_t{b[i + 1]} << 8 : 0) |
                            (i + 2 < b.size() ? b[i + 2] : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < b.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < b.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

// The recording's channels, registered once, each on its schema. Messages are held and
// written in log-time order by flush(), so the chunks' time ranges do not overlap and a
// viewer seeking to a moment reads one chunk.
class Channels {
 public:
  explicit Channels(McapWriter& w) : w_(w) {}
  std::uint16_t get(const std::string& topic, const SchemaText& schema) {
    const auto c = channels_.find(topic);
    if (c != channels_.end()) return c->second;
    auto s = schemas_.find(schema.name);
    if (s == schemas_.end()) s = schemas_.emplace(schema.name, w_.add_schema(schema.name, "jsonschema", schema.text)).first;
    return channels_[topic] = w_.add_channel(s->second, topic, "json");
  }
  // sort_ns: where it goes among the others (default its log time).
  void write(std::uint16_t channel, std::uint64_t t_ns, const Json& message, std::uint64_t sort_ns = 0) {
    held_.push_back({sort_ns ? sort_ns : t_ns, t_ns, channel, message.dump()});
  }
  void flush() {
    std::stable_sort(held_.begin(), held_.end(), [](const Held& a, const Held& b) { return a.sort_ns < b.sort_ns; });
    for (const Held& h : held_) w_.write(h.channel, h.t_ns, h.text);
    held_.clear();
  }

 private:
  struct Held { std::uint64_t sort_ns, t_ns; std::uint16_t channel; std::string text; };
  McapWriter& w_;
  std::vector<Held> held_;
  std::map<std::string, std::uint16_t> channels_, schemas_;
};

Json line_primitive(int type, double thickness_m, const Json& color) {
  return {{"type", type}, {"pose", pose_json(0, 0, 0)}, {"thickness", thickness_m}, {"scale_invariant", false},
          {"points", Json::array()}, {"color", color}, {"colors", Json::array()}, {"indices", Json::array()}};
}
Json point(double x_m, double y_m, double z_m = 0.0) { return {{"x", x_m}, {"y", y_m}, {"z", z_m}}; }

void write_map(const RecordingInputs& in, Channels& ch, std::uint64_t t_ns) {
  ch.write(ch.get("/map", scene_update_schema()), t_ns, map_update(in, t_ns));
}

// Camera frames of one robot rendered from its true pose on the real floor.
class CameraView {
 public:
  explicit CameraView(const RecordingInputs& in) : world_(in.map), camera_(camera::CameraConfig{}) {
    for (const route::Cell& b : in.true_blocks) {
      const auto r = world_.apply("block " + std::to_string(b.x) + " " + std::to_string(b.y));
      if (!r.ok) throw std::runtime_error("--block " + std::to_string(b.x) + "," + std::to_string(b.y) + ": " + r.message);
    }
    pixels_.resize(camera_.frame_bytes());
  }
  Json frame(std::uint64_t t_ns, const camera::Pose2& pose, std::uint64_t index, const std::string& frame_id) {
    camera_.render(world_.floor(), pose, pose, index, pixels_);
    const auto& g = camera_.config().geometry;
    return {{"timestamp", time_json(t_ns)}, {"frame_id", frame_id}, {"width", g.width_px},
            {"height", g.height_px}, {"encoding", "mono8"}, {"step", g.width_px}, {"data", base64(pixels_)}};
  }

 private:
  sim::World world_;
  camera::CameraEmu camera_;
  std::vector<std::uint8_t> pixels_;
};

std::uint64_t write_truth(const RecordingInputs& in, const RobotTruth& robot, Channels& ch, CameraView* camera) {
  const SimClock clock = align_truth(robot, in.can);
  const std::string prefix = in.robots.size() > 1 ? "/" + robot.name : "";
  const auto pose_channel = ch.get(prefix + "/truth/pose", pose_in_frame_schema());
  const auto tf_channel = ch.get("/tf", frame_transform_schema());
  const auto image_channel = camera ? ch.get(prefix + "/camera/image", raw_image_schema()) : 0;
  std::uint64_t ticks = 0, frames = 0;
  for (const sim::TruthEntry& e : robot.entries) {
    const std::uint64_t t_ns = clock.to_bus_ns(e.t_s);
    const Json pose = pose_json(e.pose.x_m, e.pose.y_m, e.pose.theta_rad);
    ch.write(pose_channel, t_ns, pose_message(t_ns, e.pose.x_m, e.pose.y_m, e.pose.theta_rad));
    ch.write(tf_channel, t_ns, {{"timestamp", time_json(t_ns)}, {"parent_frame_id", kWorld},
                                {"child_frame_id", robot.name}, {"translation", pose["position"]},
                                {"rotation", pose["orientation"]}});
    if (e.kind != sim::TruthEntry::Kind::Tick) continue;
    if (camera && ticks++ % static_cast<std::uint64_t>(in.camera_every_ticks) == 0)
      ch.write(image_channel, t_ns, camera->frame(t_ns, e.pose, frames++, robot.name));
  }
  return frames;
}

// In candump.log's order, which is not always its timestamps' (candump stamps a sent frame
// when it records it; a frame received 60 us earlier may come after it): each frame is
// placed at the latest time so far, so the channel's messages are the log's line by line.
void write_can(const RecordingInputs& in, Channels& ch) {
  const auto channel = ch.get("/can/frames", can_frame_schema());
  std::uint64_t latest_ns = 0;
  for (const CanLine& c : in.can) {
    latest_ns = std::max(latest_ns, c.t_ns);
    ch.write(channel, c.t_ns, can_message(c), latest_ns);
  }
}

void write_log(Channels& ch, std::uint64_t t_ns, LogLevel level, const std::string& name, const std::string& text) {
  ch.write(ch.get("/log", log_schema()), t_ns,
           {{"timestamp", time_json(t_ns)}, {"level", static_cast<int>(level)}, {"message", text},
            {"name", name}, {"file", ""}, {"line", 0}});
}

}  // namespace

namespace {

// DEQ_P and DEQ_E as the trace tells them (planning_host/TRACE.md), replayed event by event.
class PlannerReplay {
 public:
  explicit PlannerReplay(Channels& ch) : ch_(ch) {}
  void event(const Json& e);

 private:
  bool apply(const std::string& type, const Json& e);  // true: a queue changed
  void write_queues(std::uint64_t t_ns, std::uint64_t seq);
  void write_belief(std::uint64_t t_ns, const Json& state);

  Channels& ch_;
  std::deque<Json> deq_p_;  // states, oldest first
  std::vector<Json> deq_e_; // {id, state, action, target}
};

bool PlannerReplay::apply(const std::string& type, const Json& e) {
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

void PlannerReplay::write_queues(std::uint64_t t_ns, std::uint64_t seq) {
  Json chain = line_primitive(0, 0.08, color_json(0.2, 0.5, 1.0, 1));
  for (const auto& s : deq_p_) chain["points"].push_back(state_pose(s)["position"]);
  Json handed = line_primitive(2, 0.1, color_json(0.1, 0.8, 0.3, 1));
  Json deq_e = Json::array();
  for (const auto& x : deq_e_) {
    handed["points"].push_back(state_pose(x["state"])["position"]);
    handed["points"].push_back(state_pose(x["target"])["position"]);
    deq_e.push_back(x);
  }
  Json entity = scene_entity(t_ns, kWorld, "routes");
  entity["lines"] = {chain, handed};
  ch_.write(ch_.get("/routes", scene_update_schema()), t_ns, {{"deletions", Json::array()}, {"entities", {entity}}});
  ch_.write(ch_.get("/deq", deq_snapshot_schema()), t_ns,
            {{"timestamp", time_json(t_ns)}, {"seq", seq}, {"deq_p", Json(deq_p_)}, {"deq_e", deq_e}});
}

void PlannerReplay::write_belief(std::uint64_t t_ns, const Json& state) {
  ch_.write(ch_.get("/belief/pose", pose_in_frame_schema()), t_ns,
            {{"timestamp", time_json(t_ns)}, {"frame_id", kWorld}, {"pose", state_pose(state)}});
}

void PlannerReplay::event(const Json& e) {
  const std::string type = e["type"];
  const std::uint64_t t_ns = e["t_ns"];
  const bool failed = type == "exec" && e.value("result", "") == "fail";
  write_log(ch_, t_ns, failed || type == "unreachable" ? LogLevel::Warning : LogLevel::Info, "planner",
            type + " " + e.dump());
  if (type == "exec" && !failed) {
    const auto x = std::find_if(deq_e_.begin(), deq_e_.end(), [&](const auto& d) { return d["id"] == e["id"]; });
    if (x != deq_e_.end()) write_belief(t_ns, (*x)["target"]);
  }
  if ((type == "deq_p_push" && e["action"].is_null()) || type == "replan" || type == "goal") write_belief(t_ns, e["state"]);
  if (type == "estimate") {
    const auto& est = e["estimate"];
    write_belief(t_ns, est["best"]);
    ch_.write(ch_.get("/estimate/poses", poses_in_frame_schema()), t_ns,
              {{"timestamp", time_json(t_ns)}, {"frame_id", kWorld},
               {"poses", {state_pose(est["low"]), state_pose(est["best"]), state_pose(est["high"])}}});
  }
  if (apply(type, e)) write_queues(t_ns, e.value("seq", 0));
}

}  // namespace

Json map_update(const RecordingInputs& in, std::uint64_t t_ns) {
  Json e = scene_entity(t_ns, kWorld, "map");
  Json lines = line_primitive(2, 0.05, color_json(0.85, 0.85, 0.85, 1));
  for (int y = 0; y < in.map.height(); ++y)
    for (int x = 0; x < in.map.width(); ++x)
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (!in.map.is_route({x, y}) || !in.map.is_route({x + dx, y + dy})) continue;
        lines["points"].push_back(point(cell_x_m(x), cell_y_m(y)));
        lines["points"].push_back(point(cell_x_m(x + dx), cell_y_m(y + dy)));
      }
  e["lines"].push_back(lines);
  for (const route::Cell& b : in.true_blocks)
    e["cubes"].push_back({{"pose", pose_json(cell_x_m(b.x), cell_y_m(b.y), 0)},
                          {"size", point(0.3, 0.3, 0.2)}, {"color", color_json(0.8, 0.1, 0.1, 1)}});
  return {{"deletions", Json::array()}, {"entities", {e}}};
}

Json can_message(const CanLine& c) {
  Json data = Json::array();
  for (std::size_t i = 0; i < c.frame.len; ++i) data.push_back(c.frame.data[i]);
  const char* direction = c.direction == link::FrameDirection::Sent ? "T"
                          : c.direction == link::FrameDirection::Received ? "R" : "";
  return {{"timestamp", time_json(c.t_ns)}, {"interface", c.interface},
          {"id", c.frame.id}, {"extended", c.frame.extended}, {"remote", c.frame.remote},
          {"error", c.frame.error}, {"fd", c.frame.fd}, {"flags", c.frame.fd_flags},
          {"brs", (c.frame.fd_flags & 1) != 0}, {"esi", (c.frame.fd_flags & 2) != 0},
          {"direction", direction}, {"data", data}, {"text", link::describe_frame(c.frame)}};
}

Json pose_message(std::uint64_t t_ns, double x_m, double y_m, double theta_rad) {
  return {{"timestamp", time_json(t_ns)}, {"frame_id", kWorld}, {"pose", pose_json(x_m, y_m, theta_rad)}};
}

RecordingCounts write_recording(const RecordingInputs& in, McapWriter& out) {
  Channels ch(out);
  const std::uint64_t t0_ns = in.can.empty() ? 0 : in.can.front().t_ns;
  write_map(in, ch, t0_ns);
  RecordingCounts counts;
  std::unique_ptr<CameraView> camera;
  if (in.camera_every_ticks > 0) camera = std::make_unique<CameraView>(in);
  for (const RobotTruth& robot : in.robots) counts.camera_frames += write_truth(in, robot, ch, camera.get());
  if (in.trace) {
    PlannerReplay replay(ch);
    for (const auto& e : *in.trace) replay.event(e);
  }
  for (const TextLine& t : in.texts) write_log(ch, t.t_ns, LogLevel::Info, t.source, t.text);
  write_can(in, ch);
  ch.flush();
  if (!out.finish()) throw std::runtime_error("the MCAP file could not be written");
  counts.messages = out.message_count();
  counts.chunks = out.chunk_count();
  return counts;
}

}  // namespace rig::record
