#include "control_host/core_image.hpp"

#include <cmath>
#include <cstddef>
#include <cstring>

#include "control_host/executive.hpp"

namespace rig::control {

std::uint32_t core_checksum(const CoreImage& image) {
  const auto* p = reinterpret_cast<const unsigned char*>(&image);
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < offsetof(CoreImage, checksum); ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

namespace {

using Problem = std::optional<util::TextLine>;

// Writes "field v not in lo..hi" into t; true (the problem was found) for chaining.
bool range_text(util::TextLine& t, const char* field, double v, double lo, double hi) {
  t.str(field).str(" ").real(v).str(" not in ").real(lo).str("..").real(hi);
  return true;
}

// The first problem of `m` into `t`. One TextLine for all the checks: the stack frame of
// a chain of optional<TextLine> returns was several KB, past the firmware's 3 KB stack.
bool find_problem(const CoreImage& m, util::TextLine& t) {
  const double max_coord = link::kMaxCoord;
  // A robot on a map of at most 65536 cells a side stands within it (one cell of slack
  // for overshoot at the edge); its displacement from a decision point is at most a side.
  const auto coord = [&](const char* f, std::int32_t v) {
    return (v < 0 || v > static_cast<std::int64_t>(link::kMaxCoord)) && range_text(t, f, v, 0, max_coord);
  };
  const auto real = [&](const char* f, double v, double lo, double hi) {
    return !(v >= lo && v <= hi) && range_text(t, f, v, lo, hi);  // NaN fails too
  };
  const auto small = [&](const char* f, unsigned v, unsigned hi) { return v > hi && range_text(t, f, v, 0, hi); };
  const double side_m = (max_coord + 1.0) * route::kCellPitch_m;
  constexpr double kPi = 3.14159265358979323846;
  if (coord("dp_x", m.dp_x) || coord("dp_y", m.dp_y) || small("heading", m.heading, 3) ||
      small("have_started", m.have_started, 1) || small("running", m.running, 1))
    return true;
  if (m.running && !m.have_started) return t.str("running without have_started"), true;
  if (small("running_action", m.running_action, route::kActionCount - 1) ||
      small("last_started_id", m.last_started_id, link::kActionIdModulus - 1))
    return true;
  if ((m.flags & ~CoreImage::kFlagPositionUntrusted) != 0)
    return range_text(t, "flags", m.flags, 0, CoreImage::kFlagPositionUntrusted);
  if (coord("running_from_x", m.running_from_x) || coord("running_from_y", m.running_from_y) ||
      real("distance_since_dp_m", m.distance_since_dp_m, -side_m, side_m) ||
      real("pos_x_cells", m.pos_x_cells, -1.0, max_coord + 1.0) ||
      real("pos_y_cells", m.pos_y_cells, -1.0, max_coord + 1.0) ||
      real("odo_x_cells", m.odo_x_cells, -1.0, max_coord + 1.0) ||
      real("odo_y_cells", m.odo_y_cells, -1.0, max_coord + 1.0) ||
      real("odo_theta_rad", m.odo_theta_rad, -kPi - 1e-6, kPi + 1e-6) ||
      small("report_count", m.report_count, CoreImage::kReports))
    return true;
  for (std::size_t i = 0; i < m.report_count; ++i) {
    // A bool read from a file may hold any byte, and loading one that is neither 0 nor 1
    // is undefined (found by fuzz_core_memory): look at the byte, not the bool.
    std::uint8_t untrusted_byte = 0;
    std::memcpy(&untrusted_byte, &m.reports[i].position_untrusted, 1);
    if (untrusted_byte > 1)
      return t.str("reports[").unum(i).str("].position_untrusted is ").unum(untrusted_byte).str(", want 0 or 1"), true;
    link::CanFrame f;
    if (link::encode_app(m.reports[i], link::Direction::Up, 1, {}, f) != link::EncodeError::None)
      return t.str("reports[").unum(i).str("] cannot be sent (a field out of range)"), true;
  }
  return false;
}

}  // namespace

Problem core_image_problem(const CoreImage& m) {
  Problem p(std::in_place);
  if (!find_problem(m, *p)) p.reset();
  return p;
}

void core_stamp(CoreImage& image) {
  ++image.writes;
  image.checksum = core_checksum(image);
}

Problem core_image_damage(const CoreImage& image) {
  util::TextLine t;
  if (image.magic != CoreImage::kMagic) return t.str("bad magic ").hex(image.magic);
  if (image.version != CoreImage::kVersion)
    return t.str("version ").unum(image.version).str(", want ").unum(CoreImage::kVersion);
  if (image.size != sizeof image) return t.str("size ").unum(image.size).str(", want ").unum(sizeof image);
  if (image.checksum != core_checksum(image)) return t.str("bad checksum");
  return std::nullopt;
}

void core_fill_present(CoreImage& image, const Executive& exec) {
  const route::ExecReport present = exec.present_report();
  const OdometryEstimate odo = exec.odometry();
  image.dp_x = present.last_decision_point.x;
  image.dp_y = present.last_decision_point.y;
  image.heading = static_cast<std::uint8_t>(present.heading);
  image.distance_since_dp_m = present.distance_since_dp_m;
  image.flags = present.position_trusted ? 0 : CoreImage::kFlagPositionUntrusted;
  image.pos_x_cells = exec.position_x_cells();
  image.pos_y_cells = exec.position_y_cells();
  image.odo_x_cells = odo.x_cells;
  image.odo_y_cells = odo.y_cells;
  image.odo_theta_rad = odo.theta_rad;
}

route::ExecReport core_present_report(const CoreImage& image) {
  return {.ok = true, .reason = route::FailReason::None,
          .last_decision_point = {image.dp_x, image.dp_y},
          .heading = static_cast<route::Dir>(image.heading),
          .distance_since_dp_m = image.distance_since_dp_m,
          .position_trusted = (image.flags & CoreImage::kFlagPositionUntrusted) == 0};
}

}  // namespace rig::control
