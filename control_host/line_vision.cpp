#include "control_host/line_vision.hpp"

#include <algorithm>
#include <cmath>

namespace rig::control {

bool LineVision::configure(const camera::CameraGeometry& camera, const VisionParams& params) {
  if (camera.width_px < 8 || camera.height_px < 8 || camera.width_px > kMaxFrameWidth ||
      camera.height_px > kMaxFrameHeight)
    return false;
  params_ = params;
  width_ = camera.width_px;
  height_ = camera.height_px;
  cx_ = static_cast<float>(camera.cx_px());
  first_row_ = height_;
  for (int r = height_ - 1; r >= 0; --r) {
    const camera::RowGround g = camera::row_ground(camera, r);
    if (!g.valid || g.forward_m > 5.0) break;  // beyond 5 m the line is sub-pixel: unused
    forward_m_[static_cast<std::size_t>(r)] = static_cast<float>(g.forward_m);
    m_per_px_[static_cast<std::size_t>(r)] = static_cast<float>(g.lateral_m_per_px);
    first_row_ = r;
  }
  return height_ - first_row_ >= 2 * kBands;
}

LineObservation LineVision::analyse(std::span<const std::uint8_t> frame, float offset_hint_m,
                                    float heading_hint_rad) {
  LineObservation obs;
  const std::size_t w = static_cast<std::size_t>(width_);
  if (frame.size() < w * static_cast<std::size_t>(height_)) return obs;

  // Threshold from the histogram of the floor-seeing rows.
  histogram_.fill(0);
  const std::size_t first = static_cast<std::size_t>(first_row_) * w;
  const std::size_t total = static_cast<std::size_t>(height_ - first_row_) * w;
  for (std::size_t i = first; i < first + total; ++i) ++histogram_[frame[i]];
  int median = 0, p99 = 0;
  std::size_t acc = 0;
  for (int g = 0; g < 256; ++g) {
    acc += histogram_[static_cast<std::size_t>(g)];
    if (acc * 2 < total) median = g + 1;
    if (acc * 100 < total * 99) p99 = g + 1;
  }
  obs.floor_grey = static_cast<std::uint8_t>(std::min(median, 255));
  const bool contrast = p99 - median >= params_.min_contrast_grey;
  const int bright = contrast ? median + (p99 - median) / 2 : 256;
  const int dark = median - params_.dark_margin_grey;
  obs.line_threshold = static_cast<std::uint8_t>(std::min(bright, 255));

  const float line_w = params_.line_width_m;
  const float tan_hint = std::tan(std::clamp(heading_hint_rad, -1.2f, 1.2f));
  // Band sums for the fit.
  std::array<float, kBands> band_f{}, band_l{};
  std::array<int, kBands> band_n{};
  const int rows = height_ - first_row_;
  const int band_rows = rows / kBands;
  float residual = 0.0f;  // tracked line minus the hinted line [m]
  bool tracking = false;
  int far_row = -1;            // farthest (smallest index) row with the line
  int empty_beyond = 0;        // rows scanned after far_row without the line
  int branch_rows = 0, branch_gap = 0;
  bool branch_done = false;
  float branch_sum_f = 0.0f;
  int obstacle_rows = 0;
  float last_pred_col = 0.0f;

  for (int r = height_ - 1; r >= first_row_; --r) {
    const std::size_t ri = static_cast<std::size_t>(r);
    const std::uint8_t* px = frame.data() + ri * w;
    const float f = forward_m_[ri];
    const float scale = m_per_px_[ri];
    const float pred_lat = offset_hint_m + tan_hint * f + residual;
    const float pred_col = column(r, pred_lat);
    last_pred_col = pred_col;

    // Bright runs: pick the one whose centre is nearest the prediction.
    int best_l = -1, best_r = -1;
    float best_d = 1e9f;
    if (contrast) {
      int u = 0;
      while (u < width_) {
        if (px[u] < bright) { ++u; continue; }
        const int l = u;
        while (u < width_ && px[u] >= bright) ++u;
        const int rr = u - 1;
        const float c = 0.5f * static_cast<float>(l + rr);
        // Distance from the prediction to the run (0 when the run covers it).
        const float d = pred_col < static_cast<float>(l)    ? static_cast<float>(l) - pred_col
                        : pred_col > static_cast<float>(rr) ? pred_col - static_cast<float>(rr)
                                                            : 0.0f;
        const float dd = d * 4.0f + std::fabs(c - pred_col) * 0.01f;
        if (dd < best_d) { best_d = dd; best_l = l; best_r = rr; }
      }
    }
    bool found = false;
    if (best_l >= 0) {
      const float centre = lateral(r, 0.5f * static_cast<float>(best_l + best_r));
      const float left_edge = lateral(r, static_cast<float>(best_l) - 0.5f);
      const float right_edge = lateral(r, static_cast<float>(best_r) + 0.5f);
      const float width_m = left_edge - right_edge;
      const float gate = params_.track_gate_m + 2.0f * scale;
      const bool near_pred = !tracking || (left_edge + gate >= pred_lat && right_edge - gate <= pred_lat);
      if (near_pred) {
        found = true;
        if (width_m <= 2.2f * line_w + 2.0f * scale) {
          residual += centre - pred_lat;
          tracking = true;
          const int b = std::min(kBands - 1, (height_ - 1 - r) / std::max(1, band_rows));
          band_f[static_cast<std::size_t>(b)] += f;
          band_l[static_cast<std::size_t>(b)] += centre;
          ++band_n[static_cast<std::size_t>(b)];
          if (branch_rows > 0 && ++branch_gap > 1) branch_done = true;
        } else if (!branch_done) {
          // Wide run: does it reach out sideways past the line centre?
          const float room_left = lateral(r, -0.5f) - pred_lat;
          const float room_right = pred_lat - lateral(r, static_cast<float>(width_) - 0.5f);
          const float need_l = std::max(1.5f * line_w, std::min(params_.branch_arm_m, 0.8f * room_left));
          const float need_r = std::max(1.5f * line_w, std::min(params_.branch_arm_m, 0.8f * room_right));
          const bool arm_l = left_edge - pred_lat >= need_l;
          const bool arm_r = pred_lat - right_edge >= need_r;
          if (arm_l || arm_r) {
            obs.branch_left |= arm_l;
            obs.branch_right |= arm_r;
            branch_sum_f += f;
            ++branch_rows;
            branch_gap = 0;
          }
        }
      }
    }
    if (found) {
      ++obs.rows_seen;
      far_row = r;
      empty_beyond = 0;
    } else if (far_row >= 0) {
      ++empty_beyond;
    }

    // Obstacle: the longest dark run inside the corridor round the predicted line.
    const int c0 = std::max(0, static_cast<int>(std::floor(column(r, pred_lat + params_.obstacle_corridor_m))));
    const int c1 = std::min(width_ - 1, static_cast<int>(std::ceil(column(r, pred_lat - params_.obstacle_corridor_m))));
    int run = 0, longest = 0;
    for (int u = c0; u <= c1; ++u) {
      run = px[u] <= dark ? run + 1 : 0;
      longest = std::max(longest, run);
    }
    if (longest >= 2 && static_cast<float>(longest) * scale >= params_.obstacle_min_run_m) {
      if (obstacle_rows++ == 0) obs.obstacle_forward_m = f;
    }
  }

  // Least-squares line through the band centroids, weighted by rows.
  const int min_rows = std::max(1, band_rows / 3);
  float sw = 0, sf = 0, sl = 0, sff = 0, sfl = 0;
  int bands_used = 0;
  for (int b = 0; b < kBands; ++b) {
    const std::size_t bi = static_cast<std::size_t>(b);
    if (band_n[bi] < min_rows) continue;
    const float n = static_cast<float>(band_n[bi]);
    const float mf = band_f[bi] / n, ml = band_l[bi] / n;
    sw += n; sf += n * mf; sl += n * ml; sff += n * mf * mf; sfl += n * mf * ml;
    ++bands_used;
  }
  obs.near_line = band_n[0] >= min_rows;
  if (bands_used >= 2) {
    const float det = sw * sff - sf * sf;
    if (det > 1e-9f) {
      const float slope = (sw * sfl - sf * sl) / det;
      obs.offset_m = (sl - slope * sf) / sw;
      obs.heading_rad = std::atan(slope);
      obs.line_seen = true;
    }
  }
  // The line ends ahead if it was seen and several farther rows lack it while its
  // predicted course stays inside the image (otherwise it merely left the view sideways).
  if (far_row >= 0 && empty_beyond >= 3 && last_pred_col >= 0.0f &&
      last_pred_col <= static_cast<float>(width_ - 1)) {
    obs.end_ahead = true;
    obs.end_forward_m = forward_m_[static_cast<std::size_t>(far_row)];
  }
  if (branch_rows > 0) obs.branch_forward_m = branch_sum_f / static_cast<float>(branch_rows);
  obs.obstacle = obstacle_rows >= 2;
  return obs;
}

}  // namespace rig::control
