// planner_streams: the payloads of the rig's channels, one code for run.mcap
// (record/run_recording.hpp, from a finished run's files) and the live view (planning_host
// serve --foxglove, record/live_follow.hpp), written to a StreamSink:
//
//   /map              foxglove.SceneUpdate   the map's route lines, the true obstacles
//   /routes           foxglove.SceneUpdate   DEQ_P's planned chain and DEQ_E's handed
//                                            actions, after every trace event changing them
//   /deq              rig.DeqSnapshot        the same two queues as data
//   /belief/pose      foxglove.PoseInFrame   the planner's present state, as the trace has it
//   /estimate/poses   foxglove.PosesInFrame  after a failure: low, best, high of S(?,y,d)
//   /log              foxglove.Log           trace events (and the run's own log lines)
//
// All poses are in one frame, "world" (the truth log's: X east, Y north, metres; map cell
// (cx, cy) centred at (0.5 cx, -0.5 cy)).
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <vector>

#include "foxglove/foxglove_schemas.hpp"
#include "link/can_frame.hpp"
#include "link/candump_log.hpp"
#include "route/route_map.hpp"

namespace rig::foxglove {

inline constexpr const char* kWorldFrame = "world";

// Where messages go: a channel per topic (made on first use, on its schema), then messages
// on it at a log time [ns since epoch].
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  virtual std::uint32_t channel(const std::string& topic, const SchemaText& schema) = 0;
  virtual void write(std::uint32_t channel, std::uint64_t t_ns, const Json& message) = 0;
};

// The centre of map cell (cx, cy) and a direction's heading in the world frame.
double cell_x_m(int cx);
double cell_y_m(int cy);
// A trace state {x, y, dir} (planning_host/TRACE.md) as a foxglove.Pose.
Json state_pose(const Json& state);

Json map_update(const route::RouteMap& map, std::span<const route::Cell> true_blocks, std::uint64_t t_ns);
Json pose_message(std::uint64_t t_ns, double x_m, double y_m, double theta_rad);
Json log_message(std::uint64_t t_ns, LogLevel level, const std::string& name, const std::string& text);
// One candump frame (its bus time, interface, direction) as rig.CanFrame.
Json can_message(std::uint64_t t_ns, const std::string& interface, const link::CanFrame& frame,
                 link::FrameDirection direction);
// A foxglove LinePrimitive (type 0 strip, 2 list) with no points yet.
Json line_primitive(int type, double thickness_m, const Json& color);
Json point(double x_m, double y_m, double z_m = 0.0);

// The planner's streams (/routes, /deq, /belief/pose, /estimate/poses, /log) from its trace
// events in their --trace-json form, each with its time as "t_ns": DEQ_P and DEQ_E replayed
// event by event. Events come in the trace's order; the sink is written in the caller's
// thread.
class PlannerStreams {
 public:
  explicit PlannerStreams(StreamSink& sink) : sink_(sink) {}
  // Makes every channel above now (a live view advertises them before the first event;
  // run.mcap makes only those it writes).
  void declare_channels();
  void event(const Json& e);

 private:
  bool apply(const std::string& type, const Json& e);  // true: a queue changed
  void write_queues(std::uint64_t t_ns, std::uint64_t seq);
  void write_belief(std::uint64_t t_ns, const Json& state);
  std::uint32_t routes() { return sink_.channel("/routes", scene_update_schema()); }
  std::uint32_t deq() { return sink_.channel("/deq", deq_snapshot_schema()); }
  std::uint32_t belief() { return sink_.channel("/belief/pose", pose_in_frame_schema()); }
  std::uint32_t estimate() { return sink_.channel("/estimate/poses", poses_in_frame_schema()); }
  std::uint32_t log() { return sink_.channel("/log", log_schema()); }

  StreamSink& sink_;
  std::deque<Json> deq_p_;   // states, oldest first
  std::vector<Json> deq_e_;  // {id, state, action, target}
};

}  // namespace rig::foxglove
