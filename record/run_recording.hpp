// run_recording: a finished run's artefacts (run_sources.hpp) as the channels of run.mcap.
//
//   /map              foxglove.SceneUpdate   the map's route lines, the true obstacles
//   /routes           foxglove.SceneUpdate   DEQ_P's planned chain and DEQ_E's handed
//                                            actions, after every trace event changing them
//   /deq              rig.DeqSnapshot        the same two queues as data
//   /belief/pose      foxglove.PoseInFrame   the planner's present state, as the trace has it
//   /estimate/poses   foxglove.PosesInFrame  after a failure: low, best, high of S(?,y,d)
//   [/NAME]/truth/pose  foxglove.PoseInFrame   the simulator's truth, every tick
//   /tf               foxglove.FrameTransform  world -> each robot's frame, every tick
//   [/NAME]/camera/image foxglove.RawImage   the robot's camera (mono8), every Nth tick
//   /log              foxglove.Log           trace events, operator commands and answers
//   /can/frames       rig.CanFrame           every frame of candump.log, at its bus time
//
// All poses are in one frame, "world" (the truth log's: X east, Y north, metres; map cell
// (cx, cy) centred at (0.5 cx, -0.5 cy)). A fleet run has no trace (fleet-serve writes
// none): its recording has no /routes, /deq, /belief and /estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "record/foxglove_schemas.hpp"
#include "record/mcap_writer.hpp"
#include "record/run_sources.hpp"
#include "route/route_map.hpp"

namespace rig::record {

struct RecordingInputs {
  route::RouteMap map;
  std::vector<route::Cell> true_blocks;  // obstacles of the real world (tools/demo --block)
  std::vector<CanLine> can;
  std::vector<RobotTruth> robots;
  std::optional<nlohmann::ordered_json> trace;  // with "t_ns" (read_trace); none for a fleet
  std::vector<TextLine> texts;
  int camera_every_ticks = 4;            // 0 = no camera channel
};

struct RecordingCounts {
  std::uint64_t messages = 0;
  std::uint32_t chunks = 0;
  std::uint64_t camera_frames = 0;
};

// The payloads of /map, of one CAN frame and of one pose, as every channel above has them
// (shared with the live view, live_follow.hpp).
Json map_update(const RecordingInputs& in, std::uint64_t t_ns);
Json can_message(const CanLine& c);
Json pose_message(std::uint64_t t_ns, double x_m, double y_m, double theta_rad);

// Writes every channel above. Throws std::runtime_error naming what is wrong (a truth pose
// off the floor the camera cannot render is not an error: that frame is black).
RecordingCounts write_recording(const RecordingInputs& in, McapWriter& out);

}  // namespace rig::record
