// LineVision: reads a route line from one grey camera frame — the data flow's first stage
// (frame -> line estimate -> control law -> wheel commands).
//
// Method: a per-frame threshold from the grey histogram (median = floor, 99th percentile =
// line); each image row is searched for the bright run nearest the predicted line; rows
// are converted to floor metres with tables built once from the camera geometry; rows are
// grouped into kBands bands whose centroids give, by least squares, the line's lateral
// offset at the axle and its heading. A row whose run is much wider than a line and reaches
// out sideways is a side branch; rows with no line beyond the farthest line row mean the
// line ends ahead; dark pixels in a corridor round the line are an obstacle.
//
// Memory: fixed tables for frames up to kMaxFrameWidth x kMaxFrameHeight (sizeof(LineVision)
// bytes, no heap). analyse() is O(width * height) and never allocates.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hal/camera_geometry.hpp"

namespace rig::control {

constexpr int kMaxFrameWidth = 160;
constexpr int kMaxFrameHeight = 120;
constexpr std::size_t kMaxFrameBytes = static_cast<std::size_t>(kMaxFrameWidth) * kMaxFrameHeight;
constexpr int kBands = 6;

struct VisionParams {
  float line_width_m = 0.05f;        // [m] painted width the robot expects
  int min_contrast_grey = 40;        // line minus floor below this: no line in view
  int dark_margin_grey = 30;         // this far below the floor level: obstacle
  float obstacle_corridor_m = 0.15f; // [m] half-width searched round the line
  float obstacle_min_run_m = 0.03f;  // [m] dark run that makes a row an obstacle row
  float branch_arm_m = 0.10f;        // [m] run reaching this far past the line centre
  float track_gate_m = 0.06f;        // [m] row-to-row jump allowed while tracking
};

struct LineObservation {
  bool line_seen = false;       // the band fit exists (line in >= 2 bands)
  bool near_line = false;       // line present in the nearest band
  float offset_m = 0.0f;        // [m] line lateral position at the axle, left positive
  float heading_rad = 0.0f;     // [rad] line direction relative to the robot, CCW positive
  std::int16_t rows_seen = 0;   // rows where the line (or a branch) was found
  bool end_ahead = false;       // the line stops inside the view
  float end_forward_m = 0.0f;   // [m] ahead of the axle: farthest line row
  bool branch_left = false;     // a side branch (nearest one in view)
  bool branch_right = false;
  float branch_forward_m = 0.0f;  // [m] ahead of the axle
  bool obstacle = false;
  float obstacle_forward_m = 0.0f;  // [m] nearest obstacle row ahead of the axle
  std::uint8_t floor_grey = 0;
  std::uint8_t line_threshold = 0;  // 255 when no line contrast
};

class LineVision {
 public:
  // Builds the row tables. false if the frame exceeds the fixed tables or no row sees the
  // floor. Not real-time (called once).
  bool configure(const camera::CameraGeometry& camera, const VisionParams& params);

  // `frame` is width*height grey bytes, row-major. The hint is the previous estimate of
  // the line (offset [m], heading [rad]); it only chooses among candidate runs.
  LineObservation analyse(std::span<const std::uint8_t> frame, float offset_hint_m,
                          float heading_hint_rad);

  int width() const { return width_; }
  int height() const { return height_; }
  float nearest_forward_m() const { return forward_m_[static_cast<std::size_t>(height_ - 1)]; }
  float farthest_forward_m() const { return forward_m_[static_cast<std::size_t>(first_row_)]; }

 private:
  float lateral(int row, float col) const {
    return (cx_ - col) * m_per_px_[static_cast<std::size_t>(row)];
  }
  float column(int row, float lateral_m) const {
    return cx_ - lateral_m / m_per_px_[static_cast<std::size_t>(row)];
  }

  VisionParams params_;
  int width_ = 0;
  int height_ = 0;
  int first_row_ = 0;  // topmost row that sees the floor
  float cx_ = 0.0f;
  std::array<float, kMaxFrameHeight> forward_m_{};  // [m] ahead of the axle, per row
  std::array<float, kMaxFrameHeight> m_per_px_{};   // [m/px] lateral scale, per row
  std::array<std::uint32_t, 256> histogram_{};
};

}  // namespace rig::control
