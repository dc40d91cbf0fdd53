#include "record/run_recording.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>

#include "camera_emu/camera_emu.hpp"
#include "firmware_sim/world.hpp"
#include "foxglove/planner_streams.hpp"

namespace rig::record {

using namespace foxglove;

namespace {

using foxglove::cell_x_m;
using foxglove::cell_y_m;
using foxglove::kWorldFrame;
using foxglove::line_primitive;
using foxglove::point;
using foxglove::StreamSink;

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
class Channels final : public StreamSink {
 public:
  explicit Channels(McapWriter& w) : w_(w) {}
  std::uint32_t channel(const std::string& topic, const SchemaText& schema) override { return get(topic, schema); }
  void write(std::uint32_t channel, std::uint64_t t_ns, const Json& message) override {
    write(static_cast<std::uint16_t>(channel), t_ns, message, 0);
  }
  std::uint16_t get(const std::string& topic, const SchemaText& schema) {
    const auto c = channels_.find(topic);
    if (c != channels_.end()) return c->second;
    auto s = schemas_.find(schema.name);
    if (s == schemas_.end()) s = schemas_.emplace(schema.name, w_.add_schema(schema.name, "jsonschema", schema.text)).first;
    return channels_[topic] = w_.add_channel(s->second, topic, "json");
  }
  // sort_ns: where it goes among the others (default its log time).
  void write(std::uint16_t channel, std::uint64_t t_ns, const Json& message, std::uint64_t sort_ns) {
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

void write_map(const RecordingInputs& in, Channels& ch, std::uint64_t t_ns) {
  ch.write(ch.get("/map", scene_update_schema()), t_ns, foxglove::map_update(in.map, in.true_blocks, t_ns));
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
    ch.write(pose_channel, t_ns, foxglove::pose_message(t_ns, e.pose.x_m, e.pose.y_m, e.pose.theta_rad));
    ch.write(tf_channel, t_ns, {{"timestamp", time_json(t_ns)}, {"parent_frame_id", kWorldFrame},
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
    ch.write(channel, c.t_ns, foxglove::can_message(c.t_ns, c.interface, c.frame, c.direction), latest_ns);
  }
}

}  // namespace

RecordingCounts write_recording(const RecordingInputs& in, McapWriter& out) {
  Channels ch(out);
  const std::uint64_t t0_ns = in.can.empty() ? 0 : in.can.front().t_ns;
  write_map(in, ch, t0_ns);
  RecordingCounts counts;
  std::unique_ptr<CameraView> camera;
  if (in.camera_every_ticks > 0) camera = std::make_unique<CameraView>(in);
  for (const RobotTruth& robot : in.robots) counts.camera_frames += write_truth(in, robot, ch, camera.get());
  if (in.trace) {
    foxglove::PlannerStreams planner(ch);
    for (const auto& e : *in.trace) planner.event(e);
  }
  for (const TextLine& t : in.texts)
    ch.write(ch.get("/log", log_schema()), t.t_ns, foxglove::log_message(t.t_ns, LogLevel::Info, t.source, t.text));
  write_can(in, ch);
  ch.flush();
  if (!out.finish()) throw std::runtime_error("the MCAP file could not be written");
  counts.messages = out.message_count();
  counts.chunks = out.chunk_count();
  return counts;
}

}  // namespace rig::record
