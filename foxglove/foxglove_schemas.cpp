#include "foxglove/foxglove_schemas.hpp"

#include <cmath>

namespace rig::foxglove {

namespace {

Json object(std::string_view title, Json properties) {
  Json j = {{"title", title}, {"type", "object"}, {"properties", std::move(properties)}};
  return j;
}
Json number() { return {{"type", "number"}}; }
Json integer(std::int64_t minimum = 0) { return {{"type", "integer"}, {"minimum", minimum}}; }
Json string() { return {{"type", "string"}}; }
Json boolean() { return {{"type", "boolean"}}; }
Json array_of(Json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
Json bytes() { return {{"type", "string"}, {"contentEncoding", "base64"}}; }
Json time_schema(std::string_view title = "time") {
  Json nsec = integer();
  nsec["maximum"] = 999999999;
  return object(title, {{"sec", integer()}, {"nsec", nsec}});
}
Json vector3(std::string_view title) { return object(title, {{"x", number()}, {"y", number()}, {"z", number()}}); }
Json quaternion() {
  return object("foxglove.Quaternion", {{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
Json pose_schema() {
  return object("foxglove.Pose", {{"position", vector3("foxglove.Vector3")}, {"orientation", quaternion()}});
}
Json color_schema() {
  return object("foxglove.Color", {{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
Json enum_of(std::string_view title, std::initializer_list<std::pair<const char*, int>> values) {
  Json one_of = Json::array();
  for (const auto& [name, value] : values) one_of.push_back({{"title", name}, {"const", value}});
  return {{"title", title}, {"oneOf", one_of}};
}
SchemaText named(std::string name, Json schema) {
  schema["title"] = name;
  return {std::move(name), schema.dump()};
}

}  // namespace

Json time_json(std::uint64_t t_ns) {
  return {{"sec", t_ns / 1000000000u}, {"nsec", t_ns % 1000000000u}};
}

Json pose_json(double x_m, double y_m, double theta_rad) {
  return {{"position", {{"x", x_m}, {"y", y_m}, {"z", 0.0}}},
          {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(theta_rad / 2)}, {"w", std::cos(theta_rad / 2)}}}};
}

Json color_json(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

Json scene_entity(std::uint64_t t_ns, std::string_view frame_id, std::string_view id) {
  Json e = {{"timestamp", time_json(t_ns)}, {"frame_id", frame_id}, {"id", id},
            {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", false},
            {"metadata", Json::array()}};
  for (const char* list : {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[list] = Json::array();
  return e;
}

SchemaText scene_update_schema() {
  const Json line = object("foxglove.LinePrimitive", {
      {"type", enum_of("foxglove.LineType", {{"LINE_STRIP", 0}, {"LINE_LOOP", 1}, {"LINE_LIST", 2}})},
      {"pose", pose_schema()}, {"thickness", number()}, {"scale_invariant", boolean()},
      {"points", array_of(vector3("foxglove.Point3"))}, {"color", color_schema()},
      {"colors", array_of(color_schema())}, {"indices", array_of(integer())}});
  const Json cube = object("foxglove.CubePrimitive", {
      {"pose", pose_schema()}, {"size", vector3("foxglove.Vector3")}, {"color", color_schema()}});
  const Json text = object("foxglove.TextPrimitive", {
      {"pose", pose_schema()}, {"billboard", boolean()}, {"font_size", number()},
      {"scale_invariant", boolean()}, {"color", color_schema()}, {"text", string()}});
  Json entity = object("foxglove.SceneEntity", {
      {"timestamp", time_schema()}, {"frame_id", string()}, {"id", string()},
      {"lifetime", time_schema("duration")}, {"frame_locked", boolean()},
      {"metadata", array_of(object("foxglove.KeyValuePair", {{"key", string()}, {"value", string()}}))},
      {"arrows", array_of({{"type", "object"}})}, {"cubes", array_of(cube)},
      {"spheres", array_of({{"type", "object"}})}, {"cylinders", array_of({{"type", "object"}})},
      {"lines", array_of(line)}, {"triangles", array_of({{"type", "object"}})},
      {"texts", array_of(text)}, {"models", array_of({{"type", "object"}})}});
  const Json deletion = object("foxglove.SceneEntityDeletion", {
      {"timestamp", time_schema()},
      {"type", enum_of("foxglove.SceneEntityDeletionType", {{"MATCHING_ID", 0}, {"ALL", 1}})},
      {"id", string()}});
  return named("foxglove.SceneUpdate", object("", {{"deletions", array_of(deletion)}, {"entities", array_of(entity)}}));
}

SchemaText pose_in_frame_schema() {
  return named("foxglove.PoseInFrame", object("", {{"timestamp", time_schema()}, {"frame_id", string()}, {"pose", pose_schema()}}));
}

SchemaText poses_in_frame_schema() {
  return named("foxglove.PosesInFrame",
               object("", {{"timestamp", time_schema()}, {"frame_id", string()}, {"poses", array_of(pose_schema())}}));
}

SchemaText frame_transform_schema() {
  return named("foxglove.FrameTransform",
               object("", {{"timestamp", time_schema()}, {"parent_frame_id", string()}, {"child_frame_id", string()},
                           {"translation", vector3("foxglove.Vector3")}, {"rotation", quaternion()}}));
}

SchemaText raw_image_schema() {
  return named("foxglove.RawImage",
               object("", {{"timestamp", time_schema()}, {"frame_id", string()}, {"width", integer()},
                           {"height", integer()}, {"encoding", string()}, {"step", integer()}, {"data", bytes()}}));
}

SchemaText log_schema() {
  return named("foxglove.Log",
               object("", {{"timestamp", time_schema()},
                           {"level", enum_of("foxglove.LogLevel", {{"UNKNOWN", 0}, {"DEBUG", 1}, {"INFO", 2},
                                                                   {"WARNING", 3}, {"ERROR", 4}, {"FATAL", 5}})},
                           {"message", string()}, {"name", string()}, {"file", string()}, {"line", integer()}}));
}

SchemaText can_frame_schema() {
  return named("rig.CanFrame",
               object("", {{"timestamp", time_schema()}, {"interface", string()}, {"id", integer()},
                           {"extended", boolean()}, {"remote", boolean()}, {"error", boolean()}, {"fd", boolean()}, {"flags", integer()},
                           {"brs", boolean()}, {"esi", boolean()}, {"direction", string()},
                           {"data", array_of(integer())}, {"text", string()}}));
}

SchemaText deq_snapshot_schema() {
  const Json state = object("rig.State", {{"x", integer()}, {"y", integer()}, {"dir", string()}});
  const Json entry = object("rig.DeqEntry", {{"id", integer()}, {"state", state}, {"action", string()}, {"target", state}});
  return named("rig.DeqSnapshot", object("", {{"timestamp", time_schema()}, {"seq", integer()},
                                              {"deq_p", array_of(state)}, {"deq_e", array_of(entry)}}));
}

}  // namespace rig::foxglove
