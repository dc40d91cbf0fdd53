// The firmware's bench: the executive and its line vision on a synthetic robot, the same
// code on the board (firmware_main.cpp) and on Linux (reference_main.cpp), so a host test
// can hold the two runs' reports line by line against each other (tests/firmware_test.py).
//
// The synthetic robot (BenchPort) is a lockstep HardwarePort: a differential drive that
// follows its wheel commands (limited by the datasheet's acceleration), and a camera that
// renders a painted line on a uniform floor through hal/camera_geometry's row model, with
// seeded noise. It is simple on purpose — firmware_sim is the real simulator (OpenCV, heap)
// — and deterministic: the same seed gives the same frames on every target (each vision
// case prints its frame's CRC-32, so the comparison shows the inputs were the same).
//
// Memory: the bench owns nothing big; the caller gives the executive, its frame buffer and
// the vision case's LineVision (firmware: static storage, in the map by name).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "control_host/action_source.hpp"
#include "control_host/executive.hpp"
#include "control_host/line_vision.hpp"
#include "hal/hardware_port.hpp"

namespace rig::firmware {

// What the floor shows, in world coordinates (X east, Y north, as the executive's
// odometry; route cell (x, y) has its centre at (x * 0.5 m, -y * 0.5 m)).
struct Scene {
  float line_begin_x_m = 0.0f;   // the line runs along Y = 0 from here ...
  float line_end_x_m = 1.5f;     // ... to here
  float line_half_width_m = 0.025f;
  bool branch = false;           // a side line from (branch_x_m, 0) towards +Y (north)
  float branch_x_m = 0.0f;
  float branch_length_m = 0.5f;
  bool obstacle = false;         // a dark disc
  float obstacle_x_m = 0.0f, obstacle_y_m = 0.0f, obstacle_radius_m = 0.06f;
  std::uint8_t floor_grey = 70, line_grey = 190, obstacle_grey = 12;
  int noise_grey = 6;            // uniform noise in [-noise, +noise] per pixel
};

// The camera's rows on the floor (hal/camera_geometry's row_ground, once per camera: it
// costs two double-precision cosines a row, slow in software floating point).
struct CameraRows {
  static constexpr std::size_t kMaxRows = 48;  // the bench camera's height
  int width = 0, height = 0;
  float cx = 0.0f;
  bool valid[kMaxRows]{};
  float forward_m[kMaxRows]{};
  float m_per_px[kMaxRows]{};
  void build(const camera::CameraGeometry& cam);
};

// Renders `scene` seen from `pose` into frame (width*height bytes). Each row is painted by
// the spans of lateral position where it crosses the line, the branch and the obstacle
// (a few float operations a row, not a pixel), then the noise is added from `seed` alone.
void render_frame(const CameraRows& rows, const camera::Pose2& pose, const Scene& scene,
                  std::uint32_t seed, std::span<std::uint8_t> frame);

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

class BenchPort final : public control::HardwarePort {
 public:
  BenchPort(const Scene& scene, const camera::Pose2& start, std::span<std::uint8_t> frame_buffer);
  control::BodyDescription describe() const override { return body_; }
  bool read_camera_frame(std::span<std::uint8_t> buffer, control::FrameInfo& info) override;
  control::EncoderCounts read_encoders() override;
  void set_wheel_command(const control::WheelCommand& c) override { command_ = c; }
  std::uint64_t now_us() override { return now_us_; }
  // Moves the body to t (1 ms steps), then renders the frame at t into the bound buffer
  // (the executive's: no second frame in RAM).
  void wait_until_us(std::uint64_t t_us) override;
  const camera::Pose2& pose() const { return pose_; }

 private:
  control::BodyDescription body_;
  CameraRows rows_;
  Scene scene_;
  camera::Pose2 pose_;
  std::span<std::uint8_t> frame_;
  control::WheelCommand command_{};
  double left_mps_ = 0.0, right_mps_ = 0.0;
  double left_m_ = 0.0, right_m_ = 0.0;  // [m] rim travel
  std::uint64_t now_us_ = 0;
  std::uint32_t sequence_ = 0;
};

// A fixed list of actions; the reports are kept in a fixed array.
class ListSource final : public control::ActionSource {
 public:
  static constexpr std::size_t kMaxActions = 8;
  explicit ListSource(std::span<const control::ActionItem> actions);
  std::size_t request_actions(std::span<control::ActionItem> out) override;
  void on_action_finished(std::uint16_t id, const route::ExecReport& report) override;
  void on_action_discarded(std::uint16_t id) override;
  bool exhausted() const override { return next_ == count_; }

  struct Outcome {
    std::uint16_t id = 0;
    bool discarded = false;
    route::ExecReport report{};
  };
  std::span<const Outcome> outcomes() const { return {outcomes_, done_}; }

 private:
  control::ActionItem actions_[kMaxActions]{};
  std::size_t count_ = 0, next_ = 0;
  Outcome outcomes_[kMaxActions]{};
  std::size_t done_ = 0;
};

using LineSink = void (*)(std::string_view line);
using Hook = void (*)();

// Where the bench's objects live: the caller's (static storage in the firmware).
struct BenchMemory {
  control::LineVision& vision;            // for the vision cases
  std::span<std::uint8_t> frame;          // >= the bench camera's width * height
};

// The vision cases: each a scene, a pose and a seed; each prints one VISION line.
// `between_cases` runs before each (the firmware kicks its watchdog there).
void run_vision_cases(BenchMemory& memory, LineSink out, Hook between_cases);
// Room for the executive run's three objects, constructed in place by run_executive (the
// firmware keeps it in .bss, so the map names it and the stack does not carry it).
struct ExecutiveBenchStorage {
  alignas(BenchPort) std::byte port[sizeof(BenchPort)];
  alignas(ListSource) std::byte source[sizeof(ListSource)];
  alignas(control::Executive) std::byte executive[sizeof(control::Executive)];
  // Each tick's work [us], saturated at 65 535 (the worst is the executive's own max): the
  // run's median. Room for more ticks than the route takes (300 at 20 Hz); ticks beyond
  // it are not sampled (counted in the TIMING line, and the host test fails on them).
  static constexpr std::size_t kTimedTicks = 384;
  std::uint16_t tick_work_us[kTimedTicks];
};

// The executive on BenchPort through a route (go-ahead, turn-around, go-ahead): prints an
// ACTION line per action and an EXEC line of the run's counters (and, with print_timing, a
// TIMING line: ticks, overruns, worst, mean and median work per tick on this target's clock). `between_ticks` runs
// between ticks (the firmware kicks its watchdog there). Returns true when every action
// ended ok.
bool run_executive(BenchMemory& memory, ExecutiveBenchStorage& storage, Hook between_ticks,
                   LineSink out, bool print_timing);

// The link's freestanding SipHash-2-4 (link/siphash.hpp) on the paper's test vector and a
// seeded 64-byte frame: one SIPHASH line (the host test holds siphash24 to libsodium).
void run_siphash_check(LineSink out);

// The bench camera (the datasheet camera of hal/hardware_port.hpp: 64 x 48).
inline constexpr std::size_t kBenchFrameBytes = 64 * 48;

}  // namespace rig::firmware
