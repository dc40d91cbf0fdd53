#include "camera_emu/camera_emu.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace rig::camera {

struct Floor::Image {
  cv::Mat grey;  // CV_8UC1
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

void Floor::fill(std::uint8_t grey) { image_->grey.setTo(cv::Scalar(grey)); }

void Floor::paint_segment(double x0_m, double y0_m, double x1_m, double y1_m, double width_m,
                          std::uint8_t grey) {
  // cv::line draws thick lines with round caps; thickness is whole pixels.
  const int thickness = std::max(1, static_cast<int>(std::lround(width_m * extent_.px_per_m)));
  cv::line(image_->grey, to_fixed(extent_, x0_m, y0_m), to_fixed(extent_, x1_m, y1_m),
           cv::Scalar(grey), thickness, cv::LINE_AA, kShift);
}

void Floor::paint_square(double x_m, double y_m, double side_m, std::uint8_t grey) {
  const double h = 0.5 * side_m;
  std::array<cv::Point, 4> corners = {to_fixed(extent_, x_m - h, y_m + h),
                                      to_fixed(extent_, x_m + h, y_m + h),
                                      to_fixed(extent_, x_m + h, y_m - h),
                                      to_fixed(extent_, x_m - h, y_m - h)};
  cv::fillConvexPoly(image_->grey, corners.data(), 4, cv::Scalar(grey), cv::LINE_AA, kShift);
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

struct CameraEmu::Scratch {
  cv::Mat fine;     // supersampled render, CV_8UC1
  cv::Mat coarse;   // at the camera resolution, CV_8UC1
  cv::Mat signal;   // CV_32F, signal + noise before saturation
  cv::Mat noise;    // CV_32F
};

CameraEmu::CameraEmu(const CameraConfig& config)
    : config_(config), scratch_(std::make_unique<Scratch>()) {
  config_.supersample = std::clamp(config_.supersample, 1, 8);
}
CameraEmu::~CameraEmu() = default;

bool CameraEmu::render(const Floor& floor, const Pose2& pose, const Pose2& pose_exposure_start,
                       std::uint64_t frame_index, std::span<std::uint8_t> out) {
  const CameraGeometry& g = config_.geometry;
  if (g.width_px <= 0 || g.height_px <= 0 || out.size() < frame_bytes()) return false;
  const int ss = config_.supersample;
  // floor pixel -> world -> camera pixel -> supersampled pixel (u_ss = ss*u + (ss-1)/2).
  const cv::Matx33d world_from_floor = to_matx(floor.pixel_to_world());
  const cv::Matx33d image_from_world = to_matx(ground_to_image(g, pose));
  const cv::Matx33d fine_from_image(ss, 0, 0.5 * (ss - 1), 0, ss, 0.5 * (ss - 1), 0, 0, 1);
  const cv::Matx33d h = fine_from_image * image_from_world * world_from_floor;
  Scratch& s = *scratch_;
  const cv::Size fine_size(g.width_px * ss, g.height_px * ss);
  cv::warpPerspective(floor.image().grey, s.fine, cv::Mat(h), fine_size, cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  if (ss > 1)
    cv::resize(s.fine, s.coarse, cv::Size(g.width_px, g.height_px), 0, 0, cv::INTER_AREA);
  else
    s.fine.copyTo(s.coarse);
  s.coarse.convertTo(s.signal, CV_32F);

  if (config_.exposure_s > 0.0) {
    // Blur along the image motion of the frame centre's floor point over the exposure.
    const RowGround mid = row_ground(g, g.cy_px());
    if (mid.valid) {
      const double c = std::cos(pose.theta_rad), sn = std::sin(pose.theta_rad);
      const double fx = pose.x_m + mid.forward_m * c, fy = pose.y_m + mid.forward_m * sn;
      const auto now_px = project_ground(g, pose, fx, fy);
      const auto then_px = project_ground(g, pose_exposure_start, fx, fy);
      if (now_px && then_px) {
        const double du = now_px->u - then_px->u, dv = now_px->v - then_px->v;
        const double len = std::hypot(du, dv);
        if (len >= 0.5) {
          const int k = std::min(15, 2 * static_cast<int>(std::ceil(0.5 * len)) + 1);
          cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
          const double half = 0.5 * (k - 1);
          cv::line(kernel,
                   cv::Point(static_cast<int>(std::lround(half - 0.5 * du)),
                             static_cast<int>(std::lround(half - 0.5 * dv))),
                   cv::Point(static_cast<int>(std::lround(half + 0.5 * du)),
                             static_cast<int>(std::lround(half + 0.5 * dv))),
                   cv::Scalar(1.0), 1, cv::LINE_8);
          const double sum = cv::sum(kernel)[0];
          if (sum > 0) {
            kernel /= sum;
            cv::filter2D(s.signal, s.signal, -1, kernel, cv::Point(-1, -1), 0,
                         cv::BORDER_REPLICATE);
          }
        }
      }
    }
  }

  if (config_.noise_sigma_grey > 0.0) {
    // cv::randn saturates to the destination type, so the noise lives in a float image.
    cv::RNG rng(config_.seed * 0x9E3779B97F4A7C15ull + frame_index + 1);
    s.noise.create(s.signal.size(), CV_32F);
    rng.fill(s.noise, cv::RNG::NORMAL, 0.0, config_.noise_sigma_grey);
    s.signal += s.noise;
  }
  cv::Mat dst(g.height_px, g.width_px, CV_8UC1, out.data());
  s.signal.convertTo(dst, CV_8U);  // rounds and saturates to 0..255
  return true;
}

bool save_png(const std::string& path, std::span<const std::uint8_t> pixels, int width,
              int height, std::string* error) {
  if (width <= 0 || height <= 0 ||
      pixels.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    if (error) *error = path + ": frame buffer smaller than " + std::to_string(width) + "x" +
                        std::to_string(height);
    return false;
  }
  const cv::Mat img(height, width, CV_8UC1, const_cast<std::uint8_t*>(pixels.data()));
  try {
    if (cv::imwrite(path, img)) return true;
    if (error) *error = path + ": cannot write PNG";
  } catch (const cv::Exception& e) {
    if (error) *error = path + ": " + e.what();
  }
  return false;
}

}  // namespace rig::camera
