// json_text: how the rig's JSON documents (traces, run reports, statistics) are made text.
// They are built with nlohmann's ordered_json (fields in the order they are set), never by
// hand, so every string is escaped one way. Link rig_json; the real-time code (the control
// host's executive and link rings) does not.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

namespace rig::json {

using Json = nlohmann::ordered_json;

// j as text: compact (indent < 0: no spaces) or indented by `indent` spaces per level.
// Bytes that are not UTF-8 (a name from the command line, a note from a file) become
// U+FFFD instead of dump()'s exception.
inline std::string text(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

// v rounded to `digits` significant digits, the value "%.*g" printed (the documents' old
// numbers, unchanged); a whole value is an integer (5, not 5.0); NaN and infinities, which
// are no JSON numbers, are null.
inline Json significant(double v, int digits = 6) {
  if (!std::isfinite(v)) return nullptr;
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  const double r = std::strtod(b, nullptr);
  if (r == std::floor(r) && std::fabs(r) < 1e15) return static_cast<std::int64_t>(r);
  return r;
}

// v rounded to 6 decimals, the value std::to_string printed ("%f").
inline Json decimals6(double v) {
  if (!std::isfinite(v)) return nullptr;
  char b[400];
  std::snprintf(b, sizeof b, "%.6f", v);
  const double r = std::strtod(b, nullptr);
  if (r == std::floor(r) && std::fabs(r) < 1e15) return static_cast<std::int64_t>(r);
  return r;
}

}  // namespace rig::json
