// foxglove_schemas: the JSON Schemas (encoding "jsonschema") of the Foxglove well-known
// message types run.mcap uses, written from their published field tables, and the rig's
// own two (rig.CanFrame, rig.DeqSnapshot). Messages are JSON (message encoding "json"):
// times as {sec, nsec}, bytes as base64 strings, enums as their numbers.
//
// SceneEntity's primitive lists that run.mcap never fills (arrows, spheres, cylinders,
// triangles, models) are declared as arrays of objects, not spelled out; every message
// carries them empty.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace rig::foxglove {

using Json = nlohmann::ordered_json;

// The schema (name and JSON Schema text) of one message type.
struct SchemaText {
  std::string name;  // e.g. "foxglove.PoseInFrame"
  std::string text;
};

SchemaText scene_update_schema();
SchemaText pose_in_frame_schema();
SchemaText poses_in_frame_schema();
SchemaText frame_transform_schema();
SchemaText raw_image_schema();
SchemaText log_schema();
SchemaText can_frame_schema();     // rig.CanFrame: one frame of the candump log
SchemaText deq_snapshot_schema();  // rig.DeqSnapshot: DEQ_P and DEQ_E after a trace event

// foxglove Log levels (the LogLevel enum).
enum class LogLevel : int { Unknown = 0, Debug = 1, Info = 2, Warning = 3, Error = 4, Fatal = 5 };

// {sec, nsec} of a time in nanoseconds.
Json time_json(std::uint64_t t_ns);
// A foxglove.Pose at (x, y, 0) [m] turned theta [rad] about +Z.
Json pose_json(double x_m, double y_m, double theta_rad);
Json color_json(double r, double g, double b, double a);
// A SceneEntity with every primitive list present and empty.
Json scene_entity(std::uint64_t t_ns, std::string_view frame_id, std::string_view id);

}  // namespace rig::foxglove
