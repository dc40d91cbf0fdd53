// CoreImage: what the control host keeps across a restart, as the PDP-12's magnetic core
// kept its contents with the power off — one fixed-size record, rewritten in place at every
// action event and every tick, and read back by a control host started again after it was
// killed or lost power. Where it is kept is a CoreStore: a small file on Linux
// (core_memory.hpp), the robot port's battery-backed RAM on the firmware (stream_port.hpp).
//
// Portable (Linux and the firmware), no heap. An image whose magic, version, size or
// checksum is wrong is torn or foreign and is never half-trusted; one that passes those but
// holds a field outside its range (core_image_problem: a bug, or a hand-edited or fuzzed
// image) is rejected as a whole and the host starts fresh, as with no core.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "link/messages.hpp"
#include "route/route.hpp"
#include "util/text_line.hpp"

namespace rig::control {

class Executive;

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

// Where the image is kept. write() stamps `writes` and `checksum` (core_stamp), then
// stores all sizeof(CoreImage) bytes; no allocation (it runs inside the tick). false when
// the store failed.
class CoreStore {
 public:
  virtual ~CoreStore() = default;
  virtual bool write(CoreImage& image) = 0;
};

std::uint32_t core_checksum(const CoreImage& image);
// Increments image.writes and sets its checksum: what every CoreStore::write does first.
void core_stamp(CoreImage& image);
// Why `image` is not an intact image of this version (bad magic, version, size or
// checksum), or nullopt.
std::optional<util::TextLine> core_image_damage(const CoreImage& image);
// The first field of `image` outside the range the control host can produce or use
// ("dp_x 70000 not in 0..65535"), or nullopt. Coordinates within the link's 0..65535,
// positions finite and on such a map, enums and flags in range, ids below 2048, the
// kept reports encodable. Pure.
std::optional<util::TextLine> core_image_problem(const CoreImage& image);

// The executive's present-state fields of `image` from `exec` (its estimate, dead-reckoned
// pose and odometry): what the owner writes every tick.
void core_fill_present(CoreImage& image, const Executive& exec);
// The executive's estimate as `image` left it, for Executive::restore_present.
route::ExecReport core_present_report(const CoreImage& image);

}  // namespace rig::control
