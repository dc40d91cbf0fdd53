#include "control_host/core_memory.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>

namespace rig::control {

std::uint32_t core_checksum(const CoreImage& image) {
  const auto* p = reinterpret_cast<const unsigned char*>(&image);
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < offsetof(CoreImage, checksum); ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

namespace {

std::string range_text(const char* field, double v, double lo, double hi) {
  char b[160];
  std::snprintf(b, sizeof b, "%s %g not in %g..%g", field, v, lo, hi);
  return b;
}

}  // namespace

std::optional<std::string> core_image_problem(const CoreImage& m) {
  const double max_coord = link::kMaxCoord;
  // A robot on a map of at most 65536 cells a side stands within it (one cell of slack
  // for overshoot at the edge); its displacement from a decision point is at most a side.
  const auto coord = [&](const char* f, std::int32_t v) -> std::optional<std::string> {
    if (v < 0 || v > static_cast<std::int64_t>(link::kMaxCoord)) return range_text(f, v, 0, max_coord);
    return std::nullopt;
  };
  const auto real = [&](const char* f, double v, double lo, double hi) -> std::optional<std::string> {
    if (!(v >= lo && v <= hi)) return range_text(f, v, lo, hi);  // NaN fails too
    return std::nullopt;
  };
  const auto flag = [&](const char* f, std::uint8_t v) -> std::optional<std::string> {
    if (v > 1) return range_text(f, v, 0, 1);
    return std::nullopt;
  };
  const double side_m = (max_coord + 1.0) * route::kCellPitch_m;
  constexpr double kPi = 3.14159265358979323846;
  if (auto e = coord("dp_x", m.dp_x)) return e;
  if (auto e = coord("dp_y", m.dp_y)) return e;
  if (m.heading > 3) return range_text("heading", m.heading, 0, 3);
  if (auto e = flag("have_started", m.have_started)) return e;
  if (auto e = flag("running", m.running)) return e;
  if (m.running && !m.have_started) return std::string("running without have_started");
  if (m.running_action >= route::kActionCount)
    return range_text("running_action", m.running_action, 0, route::kActionCount - 1);
  if (m.last_started_id >= link::kActionIdModulus)
    return range_text("last_started_id", m.last_started_id, 0, link::kActionIdModulus - 1);
  if ((m.flags & ~CoreImage::kFlagPositionUntrusted) != 0)
    return range_text("flags", m.flags, 0, CoreImage::kFlagPositionUntrusted);
  if (auto e = coord("running_from_x", m.running_from_x)) return e;
  if (auto e = coord("running_from_y", m.running_from_y)) return e;
  if (auto e = real("distance_since_dp_m", m.distance_since_dp_m, -side_m, side_m)) return e;
  if (auto e = real("pos_x_cells", m.pos_x_cells, -1.0, max_coord + 1.0)) return e;
  if (auto e = real("pos_y_cells", m.pos_y_cells, -1.0, max_coord + 1.0)) return e;
  if (auto e = real("odo_x_cells", m.odo_x_cells, -1.0, max_coord + 1.0)) return e;
  if (auto e = real("odo_y_cells", m.odo_y_cells, -1.0, max_coord + 1.0)) return e;
  if (auto e = real("odo_theta_rad", m.odo_theta_rad, -kPi - 1e-6, kPi + 1e-6)) return e;
  if (m.report_count > CoreImage::kReports)
    return range_text("report_count", m.report_count, 0, CoreImage::kReports);
  for (std::size_t i = 0; i < m.report_count; ++i) {
    // A bool read from a file may hold any byte, and loading one that is neither 0 nor 1
    // is undefined (found by fuzz_core_memory): look at the byte, not the bool.
    std::uint8_t untrusted_byte = 0;
    std::memcpy(&untrusted_byte, &m.reports[i].position_untrusted, 1);
    if (untrusted_byte > 1)
      return "reports[" + std::to_string(i) + "].position_untrusted is " + std::to_string(untrusted_byte) +
             ", want 0 or 1";
    link::CanFrame f;
    if (link::encode_app(m.reports[i], link::Direction::Up, 1, {}, f) != link::EncodeError::None)
      return "reports[" + std::to_string(i) + "] cannot be sent (a field out of range)";
  }
  return std::nullopt;
}

CoreMemory::~CoreMemory() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::string> CoreMemory::open(const std::string& path,
                                            std::optional<CoreImage>* previous,
                                            std::string* rejected) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) return path + ": cannot open core memory file: " + std::strerror(errno);
  struct stat st {};
  ::fstat(fd_, &st);
  if (previous) previous->reset();
  if (rejected) rejected->clear();
  if (st.st_size == 0) return std::nullopt;  // a fresh core
  CoreImage image;
  if (st.st_size != static_cast<off_t>(sizeof image) ||
      ::pread(fd_, &image, sizeof image, 0) != static_cast<ssize_t>(sizeof image))
    return path + ": not a core memory image of this version (" + std::to_string(st.st_size) +
           " bytes, want " + std::to_string(sizeof image) + "); delete it to start afresh";
  if (image.magic != CoreImage::kMagic || image.version != CoreImage::kVersion ||
      image.size != sizeof image || image.checksum != core_checksum(image))
    return path + ": core memory image is damaged or foreign (bad magic, version or checksum)";
  if (auto problem = core_image_problem(image)) {
    if (rejected) *rejected = path + ": core memory image rejected: " + *problem + "; starting afresh";
    return std::nullopt;
  }
  if (previous) *previous = image;
  return std::nullopt;
}

bool CoreMemory::write(CoreImage& image) {
  if (fd_ < 0) return false;
  ++image.writes;
  image.checksum = core_checksum(image);
  return ::pwrite(fd_, &image, sizeof image, 0) == static_cast<ssize_t>(sizeof image);
}

}  // namespace rig::control
