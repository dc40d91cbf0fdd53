// run_recording: a finished run's artefacts (run_sources.hpp) as the channels of run.mcap:
// the planner's streams and /map as foxglove/planner_streams.hpp makes them (one code with
// the live view), and what only a finished run has:
//
//   [/NAME]/truth/pose  foxglove.PoseInFrame   the simulator's truth, every tick
//   /tf               foxglove.FrameTransform  world -> each robot's frame, every tick
//   [/NAME]/camera/image foxglove.RawImage   the robot's camera (mono8), every Nth tick
//   /log              foxglove.Log           also operator commands and answers
//   /can/frames       rig.CanFrame           every frame of candump.log, at its bus time
//
// A fleet run has no trace (fleet-serve writes none): its recording has no /routes, /deq,
// /belief and /estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "foxglove/foxglove_schemas.hpp"
#include "record/mcap_writer.hpp"
#include "record/run_sources.hpp"
#include "route/route_map.hpp"

namespace rig::record {

using foxglove::Json;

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

// Writes every channel above. Throws std::runtime_error naming what is wrong (a truth pose
// off the floor the camera cannot render is not an error: that frame is black).
RecordingCounts write_recording(const RecordingInputs& in, McapWriter& out);

}  // namespace rig::record
