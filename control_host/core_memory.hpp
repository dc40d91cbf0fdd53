// CoreMemory: what the control host keeps across a restart, as the PDP-12's magnetic core
// kept its contents with the power off. One fixed-size CoreImage, rewritten in place in a
// small file at every action event and every tick, and read back by a control host started
// with the same --core file after it was killed.
//
// Contract: write() is one pwrite of sizeof(CoreImage) bytes at offset 0 — no allocation,
// no fsync (a killed process loses nothing the kernel has; a power cut may lose the last
// ticks). open() refuses an image whose magic, version, size or checksum is wrong, so a
// torn or foreign file is reported, never half-trusted; and an image that passes those but
// holds a field outside its range (core_image_problem: a bug, or a hand-edited or fuzzed
// file) is rejected as a whole and the host starts fresh, as with no core.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>

#include "link/messages.hpp"
#include "route/route.hpp"

namespace rig::control {

struct CoreImage {
  static constexpr std::uint32_t kMagic = 0x43474952;  // "RIGC"
  // 2: distance_since_dp_m is a signed displacement, flags added.
  static constexpr std::uint16_t kVersion = 2;
  static constexpr std::uint16_t kFlagPositionUntrusted = 1;  // bit of `flags`
  static constexpr std::size_t kReports = 16;

  std::uint32_t magic = kMagic;
  std::uint16_t version = kVersion;
  std::uint16_t size = sizeof(CoreImage);
  std::uint32_t writes = 0;              // incremented by every write

  // The executive's present-state estimate and dead-reckoned pose.
  std::int32_t dp_x = 0, dp_y = 0;       // last decision point [cells]
  std::uint8_t heading = 0;              // route::Dir
  std::uint8_t have_started = 0;         // an action has been started in this run
  std::uint8_t running = 0;              // running_id was started and has not ended
  std::uint8_t running_action = 0;       // route::Action
  std::uint16_t last_started_id = 0;     // link action id
  std::uint16_t flags = 0;               // kFlag* bits; others must be 0
  std::int32_t running_from_x = 0, running_from_y = 0;  // the running action's cell
  double distance_since_dp_m = 0.0;      // [m] signed, along heading (route::ExecReport)
  double pos_x_cells = 0.0, pos_y_cells = 0.0;    // [cells]
  double odo_x_cells = 0.0, odo_y_cells = 0.0, odo_theta_rad = 0.0;  // [cells, cells, rad]

  // The last reports, oldest first, sent again after a restart.
  std::uint8_t report_count = 0;
  std::array<link::ExecReportMsg, kReports> reports{};

  std::uint32_t checksum = 0;            // over every byte before it (FNV-1a)
};
static_assert(std::is_trivially_copyable_v<CoreImage>);

class CoreMemory {
 public:
  CoreMemory() = default;
  ~CoreMemory();
  CoreMemory(const CoreMemory&) = delete;
  CoreMemory& operator=(const CoreMemory&) = delete;

  // Opens (creating) `path`. If it holds a valid image, *previous receives it. Returns an
  // error message ("path: ...") when the file cannot be opened or holds something else.
  // An image with a field out of range is not an error: *previous stays empty, *rejected
  // (if given) says which field ("path: core memory image rejected: ..."), and the caller
  // starts fresh; its first write() replaces the image.
  std::optional<std::string> open(const std::string& path, std::optional<CoreImage>* previous,
                                  std::string* rejected = nullptr);
  // Stamps writes and checksum, then writes. false when the write failed.
  bool write(CoreImage& image);
  bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

std::uint32_t core_checksum(const CoreImage& image);
// The first field of `image` outside the range the control host can produce or use
// ("dp_x 70000 not in 0..65535"), or nullopt. Coordinates within the link's 0..65535,
// positions finite and on such a map, enums and flags in range, ids below 2048, the
// kept reports encodable. Pure.
std::optional<std::string> core_image_problem(const CoreImage& image);

}  // namespace rig::control
