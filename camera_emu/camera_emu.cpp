#include "camera_emu/camera_emu.hpp"

#include "util/png_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace rig::camera {

struct Floor::Image {
  cv::Mat grey;                    // CV_8UC1, rows = north to south
  mutable cv::Mat grey_t;          // its transpose, for views whose rows run north-south
  mutable bool grey_t_stale = true;
  // The transpose, remade after painting. Sampling a view whose image rows run along the
  // floor's columns reads it instead of grey, so that neighbouring samples share cache
  // lines and pages (a page per sample costs most under QEMU's software TLB).
  const cv::Mat& transposed() const {
    if (grey_t_stale) {
      cv::transpose(grey, grey_t);
      grey_t_stale = false;
    }
    return grey_t;
  }
};

namespace {

constexpr int kShift = 4;  // sub-pixel bits for cv drawing
constexpr double kShiftScale = 1 << kShift;

cv::Point to_fixed(const FloorExtent& e, double x_m, double y_m) {
  const double col = (x_m - e.min_x_m) * e.px_per_m - 0.5;
  const double row = (e.max_y_m - y_m) * e.px_per_m - 0.5;
  return {static_cast<int>(std::lround(col * kShiftScale)),
          static_cast<int>(std::lround(row * kShiftScale))};
}

cv::Matx33d to_matx(const std::array<double, 9>& a) {
  return cv::Matx33d(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]);
}

}  // namespace

Floor::Floor(const FloorExtent& extent, std::uint8_t grey)
    : extent_(extent), image_(std::make_unique<Image>()) {
  const int cols = std::max(1, static_cast<int>(std::ceil(extent.width_m * extent.px_per_m)));
  const int rows = std::max(1, static_cast<int>(std::ceil(extent.height_m * extent.px_per_m)));
  image_->grey = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(grey));
}
Floor::~Floor() = default;
Floor::Floor(Floor&&) noexcept = default;
Floor& Floor::operator=(Floor&&) noexcept = default;

void Floor::fill(std::uint8_t grey) {
  image_->grey.setTo(cv::Scalar(grey));
  image_->grey_t_stale = true;
}

void Floor::paint_segment(double x0_m, double y0_m, double x1_m, double y1_m, double width_m,
                          std::uint8_t grey) {
  // cv::line draws thick lines with round caps; thickness is whole pixels.
  const int thickness = std::max(1, static_cast<int>(std::lround(width_m * extent_.px_per_m)));
  cv::line(image_->grey, to_fixed(extent_, x0_m, y0_m), to_fixed(extent_, x1_m, y1_m),
           cv::Scalar(grey), thickness, cv::LINE_AA, kShift);
  image_->grey_t_stale = true;
}

void Floor::paint_square(double x_m, double y_m, double side_m, std::uint8_t grey) {
  const double h = 0.5 * side_m;
  std::array<cv::Point, 4> corners = {to_fixed(extent_, x_m - h, y_m + h),
                                      to_fixed(extent_, x_m + h, y_m + h),
                                      to_fixed(extent_, x_m + h, y_m - h),
                                      to_fixed(extent_, x_m - h, y_m - h)};
  cv::fillConvexPoly(image_->grey, corners.data(), 4, cv::Scalar(grey), cv::LINE_AA, kShift);
  image_->grey_t_stale = true;
}

void Floor::copy_from(const Floor& src) {
  src.image_->grey.copyTo(image_->grey);
  image_->grey_t_stale = true;
}

void Floor::copy_square_from(const Floor& src, double x_m, double y_m, double side_m) {
  const double ppm = extent_.px_per_m;
  const double h = 0.5 * side_m;
  const cv::Mat& from = src.image_->grey;
  cv::Mat& to = image_->grey;
  // The square's pixel box, widened by 2 px for the anti-aliased edge.
  const int c0 = std::max(0, static_cast<int>(std::floor((x_m - h - extent_.min_x_m) * ppm)) - 2);
  const int r0 = std::max(0, static_cast<int>(std::floor((extent_.max_y_m - y_m - h) * ppm)) - 2);
  const int c1 = std::min(to.cols, static_cast<int>(std::ceil((x_m + h - extent_.min_x_m) * ppm)) + 2);
  const int r1 = std::min(to.rows, static_cast<int>(std::ceil((extent_.max_y_m - y_m + h) * ppm)) + 2);
  if (c1 <= c0 || r1 <= r0 || from.size() != to.size()) return;
  const cv::Rect box(c0, r0, c1 - c0, r1 - r0);
  from(box).copyTo(to(box));
  image_->grey_t_stale = true;
}

std::array<double, 9> Floor::pixel_to_world() const {
  const double s = 1.0 / extent_.px_per_m;
  // Pixel centres: col c covers [c, c+1) / ppm, its centre at (c + 0.5) / ppm.
  return {s, 0.0, extent_.min_x_m + 0.5 * s, 0.0, -s, extent_.max_y_m - 0.5 * s, 0.0, 0.0, 1.0};
}

std::uint8_t Floor::grey_at(double x_m, double y_m) const {
  const int col = static_cast<int>(std::floor((x_m - extent_.min_x_m) * extent_.px_per_m));
  const int row = static_cast<int>(std::floor((extent_.max_y_m - y_m) * extent_.px_per_m));
  const cv::Mat& g = image_->grey;
  if (col < 0 || row < 0 || col >= g.cols || row >= g.rows) return 0;
  return g.at<std::uint8_t>(row, col);
}

namespace {

constexpr int kNoiseTableBits = 10;  // 1024 quantiles of N(0, sigma)
constexpr int kNoiseTableSize = 1 << kNoiseTableBits;
constexpr int kQ = 8;                // fixed point: grey levels * 2^kQ
constexpr int kPosQ = 16;            // fixed point: floor pixel positions * 2^kPosQ

// The p-quantile of the standard normal distribution, by bisection on erfc (60 steps:
// exact to double precision). Used to build the noise table once per camera.
double standard_normal_quantile(double p) {
  double lo = -10.0, hi = 10.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The floor image as the sampler reads it.
struct GreyImage {
  const std::uint8_t* data;
  std::size_t step;  // bytes per row
  std::int64_t cols, rows;
  int at(std::int64_t r, std::int64_t c) const {
    return r < 0 || c < 0 || r >= rows || c >= cols ? 0 : data[r * static_cast<std::int64_t>(step) + c];
  }
};

// Bilinear grey at the floor position (col_q, row_q) [px * 2^kPosQ, pixel centres at
// integers] in grey * 2^16; pixels outside the floor count as 0. Integer arithmetic only:
// cheap under QEMU's TCG, which emulates floating point and SIMD in software.
std::int32_t sample_bilinear_q16(const GreyImage& img, std::int64_t col_q, std::int64_t row_q) {
  const std::int64_t c = col_q >> kPosQ, r = row_q >> kPosQ;
  const int fc = static_cast<int>((col_q >> (kPosQ - 8)) & 255), fr = static_cast<int>((row_q >> (kPosQ - 8)) & 255);
  int p00, p01, p10, p11;
  if (c >= 0 && r >= 0 && c + 1 < img.cols && r + 1 < img.rows) {
    const std::uint8_t* q = img.data + r * static_cast<std::int64_t>(img.step) + c;
    p00 = q[0]; p01 = q[1]; p10 = q[img.step]; p11 = q[img.step + 1];
  } else {
    if (c < -1 || r < -1 || c >= img.cols || r >= img.rows) return 0;
    p00 = img.at(r, c); p01 = img.at(r, c + 1); p10 = img.at(r + 1, c); p11 = img.at(r + 1, c + 1);
  }
  const int top = p00 * (256 - fc) + p01 * fc, bottom = p10 * (256 - fc) + p11 * fc;
  return top * (256 - fr) + bottom * fr;
}

// One sub-pixel row of the view at image row vs: adds ss samples per camera pixel to
// acc[u] (grey * 2^16 each). The camera has no roll, so an image row is a straight line
// on the floor at one depth: floor position is affine in the image column, stepped in
// fixed point. O(width * ss).
void sample_row(const cv::Matx33d& m, double vs, int ss, double first, const GreyImage& img,
                std::int32_t* acc, int width) {
  const double w = m(2, 1) * vs + m(2, 2);  // m(2, 0) == 0 (checked by the caller)
  if (w <= 0.0) return;                     // at or above the horizon: nothing of the floor
  const double scale = std::ldexp(1.0, kPosQ) / w, step = 1.0 / ss;
  std::int64_t col_q = std::llround((m(0, 0) * first + m(0, 1) * vs + m(0, 2)) * scale);
  std::int64_t row_q = std::llround((m(1, 0) * first + m(1, 1) * vs + m(1, 2)) * scale);
  const std::int64_t dcol_q = std::llround(m(0, 0) * step * scale), drow_q = std::llround(m(1, 0) * step * scale);
  for (int u = 0; u < width; ++u)
    for (int i = 0; i < ss; ++i, col_q += dcol_q, row_q += drow_q) acc[u] += sample_bilinear_q16(img, col_q, row_q);
}

}  // namespace

struct CameraEmu::Scratch {
  std::vector<std::int32_t> view_q;    // width*height: the noiseless view, grey * 2^kQ
  std::vector<std::int32_t> acc;       // width: one row's sample sums, grey * 2^16
  std::vector<std::int16_t> noise_q;   // kNoiseTableSize quantiles of N(0, sigma), * 2^kQ
  cv::Mat blurred;                     // CV_32F, with motion blur only
};

CameraEmu::CameraEmu(const CameraConfig& config)
    : config_(config), scratch_(std::make_unique<Scratch>()) {
  config_.supersample = std::clamp(config_.supersample, 1, 8);
  const CameraGeometry& g = config_.geometry;
  scratch_->view_q.resize(static_cast<std::size_t>(std::max(0, g.width_px) * std::max(0, g.height_px)));
  scratch_->acc.resize(static_cast<std::size_t>(std::max(0, g.width_px)));
  if (config_.noise_sigma_grey > 0.0) {
    scratch_->noise_q.resize(kNoiseTableSize);
    for (int i = 0; i < kNoiseTableSize; ++i) {
      const double z = standard_normal_quantile((i + 0.5) / kNoiseTableSize);
      scratch_->noise_q[static_cast<std::size_t>(i)] =
          static_cast<std::int16_t>(std::clamp(std::lround(z * config_.noise_sigma_grey * (1 << kQ)), -32767l, 32767l));
    }
  }
}
CameraEmu::~CameraEmu() = default;

// The ground-plane view, sampled directly: each camera pixel is the mean of ss x ss
// bilinear samples of the floor at the sub-pixel points (u + (i + 0.5)/ss - 0.5,
// v + (j + 0.5)/ss - 0.5). This is what cv::warpPerspective at ss x the resolution
// followed by an INTER_AREA reduction computes (the unit test holds it to that oracle),
// without the intermediate images. Why not OpenCV: its vector kernels cost 9.6 ms a frame
// under QEMU's TCG, which emulates SIMD and floating point; this integer loop does not
// depend on either (issue 17). Returns false for a camera with roll (not modelled).
bool CameraEmu::sample_ground(const Floor& floor, const Pose2& pose) {
  const CameraGeometry& g = config_.geometry;
  const cv::Matx33d world_from_floor = to_matx(floor.pixel_to_world());
  const cv::Matx33d image_from_world = to_matx(ground_to_image(g, pose));
  cv::Matx33d m = (image_from_world * world_from_floor).inv();  // floor from image
  // A homography is defined up to scale; pick the sign that puts the image centre (which
  // sees the floor) in front of the camera, so w <= 0 means above the horizon.
  if (m(2, 1) * g.cy_px() + m(2, 2) < 0.0) m *= -1.0;
  if (std::abs(m(2, 0)) > 1e-12 * (std::abs(m(2, 1)) + std::abs(m(2, 2)))) return false;
  // Along an image row the floor position steps by (m00, m10) / w: mostly across columns
  // (read grey) or mostly down rows (read its transpose, with column and row swapped).
  const bool along_columns = std::abs(m(1, 0)) > std::abs(m(0, 0));
  const cv::Mat& grey = along_columns ? floor.image().transposed() : floor.image().grey;
  if (along_columns)
    m = cv::Matx33d(m(1, 0), m(1, 1), m(1, 2), m(0, 0), m(0, 1), m(0, 2), m(2, 0), m(2, 1), m(2, 2));
  const GreyImage img{grey.data, grey.step[0], grey.cols, grey.rows};
  const int ss = config_.supersample;
  const double first = 0.5 / ss - 0.5;
  Scratch& s = *scratch_;
  for (int v = 0; v < g.height_px; ++v) {
    std::fill(s.acc.begin(), s.acc.end(), 0);
    for (int j = 0; j < ss; ++j)
      sample_row(m, v + first + j * (1.0 / ss), ss, first, img, s.acc.data(), g.width_px);
    std::int32_t* out = &s.view_q[static_cast<std::size_t>(v) * static_cast<std::size_t>(g.width_px)];
    for (int u = 0; u < g.width_px; ++u) out[u] = (s.acc[static_cast<std::size_t>(u)] / (ss * ss)) >> (16 - kQ);
  }
  return true;
}

// Motion blur along the image motion of the frame centre's floor point over the exposure
// (a line kernel, cv::filter2D on a float copy of the view). No-op without motion.
void CameraEmu::blur(const Pose2& pose, const Pose2& pose_exposure_start) {
  const CameraGeometry& g = config_.geometry;
  const RowGround mid = row_ground(g, g.cy_px());
  if (!mid.valid) return;
  const double c = std::cos(pose.theta_rad), sn = std::sin(pose.theta_rad);
  const double fx = pose.x_m + mid.forward_m * c, fy = pose.y_m + mid.forward_m * sn;
  const auto now_px = project_ground(g, pose, fx, fy);
  const auto then_px = project_ground(g, pose_exposure_start, fx, fy);
  if (!now_px || !then_px) return;
  const double du = now_px->u - then_px->u, dv = now_px->v - then_px->v;
  const double len = std::hypot(du, dv);
  if (len < 0.5) return;
  const int k = std::min(15, 2 * static_cast<int>(std::ceil(0.5 * len)) + 1);
  cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
  const double half = 0.5 * (k - 1);
  cv::line(kernel,
           cv::Point(static_cast<int>(std::lround(half - 0.5 * du)), static_cast<int>(std::lround(half - 0.5 * dv))),
           cv::Point(static_cast<int>(std::lround(half + 0.5 * du)), static_cast<int>(std::lround(half + 0.5 * dv))),
           cv::Scalar(1.0), 1, cv::LINE_8);
  const double sum = cv::sum(kernel)[0];
  if (sum <= 0) return;
  kernel /= sum;
  Scratch& s = *scratch_;
  cv::Mat view(g.height_px, g.width_px, CV_32S, s.view_q.data());
  view.convertTo(s.blurred, CV_32F);
  cv::filter2D(s.blurred, s.blurred, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  s.blurred.convertTo(view, CV_32S);  // rounds to the nearest
}

bool CameraEmu::render(const Floor& floor, const Pose2& pose, const Pose2& pose_exposure_start,
                       std::uint64_t frame_index, std::span<std::uint8_t> out) {
  const CameraGeometry& g = config_.geometry;
  if (g.width_px <= 0 || g.height_px <= 0 || out.size() < frame_bytes()) return false;
  if (!sample_ground(floor, pose)) return false;
  if (config_.exposure_s > 0.0) blur(pose, pose_exposure_start);
  // Additive Gaussian noise from the quantile table, indexed by a splitmix64 stream
  // seeded by (seed, frame): 6 draws per 64-bit word. Then round and saturate.
  const Scratch& s = *scratch_;
  std::uint64_t state = config_.seed * 0x9E3779B97F4A7C15ull + frame_index + 1, bits = 0;
  int draws_left = 0;
  for (std::size_t i = 0; i < frame_bytes(); ++i) {
    std::int32_t q = s.view_q[i];
    if (!s.noise_q.empty()) {
      if (draws_left == 0) { bits = splitmix64(state); draws_left = 64 / kNoiseTableBits; }
      q += s.noise_q[bits & (kNoiseTableSize - 1)];
      bits >>= kNoiseTableBits;
      --draws_left;
    }
    out[i] = static_cast<std::uint8_t>(std::clamp((q + (1 << (kQ - 1))) >> kQ, 0, 255));
  }
  return true;
}

bool render_reference_view(const CameraConfig& config, const Floor& floor, const Pose2& pose,
                           std::span<std::uint8_t> out) {
  const CameraGeometry& g = config.geometry;
  if (g.width_px <= 0 || g.height_px <= 0 ||
      out.size() < static_cast<std::size_t>(g.width_px) * static_cast<std::size_t>(g.height_px))
    return false;
  const int ss = std::clamp(config.supersample, 1, 8);
  // floor pixel -> world -> camera pixel -> supersampled pixel (u_ss = ss*u + (ss-1)/2).
  const cv::Matx33d fine_from_image(ss, 0, 0.5 * (ss - 1), 0, ss, 0.5 * (ss - 1), 0, 0, 1);
  const cv::Matx33d h = fine_from_image * to_matx(ground_to_image(g, pose)) * to_matx(floor.pixel_to_world());
  cv::Mat fine;
  cv::warpPerspective(floor.image().grey, fine, cv::Mat(h), cv::Size(g.width_px * ss, g.height_px * ss),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat dst(g.height_px, g.width_px, CV_8UC1, out.data());
  cv::resize(fine, dst, dst.size(), 0, 0, cv::INTER_AREA);
  return true;
}

bool save_png(const std::string& path, std::span<const std::uint8_t> pixels, int width,
              int height, std::string* error) {
  return util::write_png(path, pixels, width, height, util::PngColour::Grey, error);
}

}  // namespace rig::camera
