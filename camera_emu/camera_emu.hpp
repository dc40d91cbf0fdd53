// CameraEmu: renders what the on-board camera sees of a Floor — ground-plane projection
// (H = K [r1 r2 t]; each pixel the mean of supersample^2 bilinear floor samples),
// additive Gaussian sensor noise, optional motion blur — into a caller's 8-bit grey
// buffer. Deterministic: the noise of frame k depends only on (seed, k).
//
// Cost: width*height*supersample^2 integer samples a frame; no allocation after the
// constructor except with motion blur (OpenCV temporaries). It runs on the simulator's
// side of the hardware port, never inside the control host's tick.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "hal/camera_geometry.hpp"
#include "camera_emu/floor.hpp"

namespace rig::camera {

struct CameraConfig {
  CameraGeometry geometry;
  double noise_sigma_grey = 5.0;  // [grey levels] per-pixel Gaussian noise; 0 = none
  double exposure_s = 0.0;        // [s] motion blur over this exposure; 0 = no blur
  int supersample = 2;            // render at this factor, then area-average down
  std::uint64_t seed = 1;
};

class CameraEmu {
 public:
  explicit CameraEmu(const CameraConfig& config);
  ~CameraEmu();

  const CameraConfig& config() const { return config_; }
  std::size_t frame_bytes() const {
    return static_cast<std::size_t>(config_.geometry.width_px) * config_.geometry.height_px;
  }

  // Renders frame number `frame_index` seen from `pose` into out (row-major,
  // width*height bytes; smaller buffers are an error returning false). pose_exposure_start
  // is where the robot was exposure_s earlier (ignored without blur).
  bool render(const Floor& floor, const Pose2& pose, const Pose2& pose_exposure_start,
              std::uint64_t frame_index, std::span<std::uint8_t> out);

 private:
  struct Scratch;  // work buffers, allocated in the constructor and reused frame to frame
  bool sample_ground(const Floor& floor, const Pose2& pose);  // the noiseless view
  void blur(const Pose2& pose, const Pose2& pose_exposure_start);
  CameraConfig config_;
  std::unique_ptr<Scratch> scratch_;
};

// The noiseless, unblurred view computed the way OpenCV would: cv::warpPerspective at
// supersample x the resolution, then an INTER_AREA reduction. CameraEmu's oracle in the
// tests and its baseline in control_host_bench; allocates, not for the simulation loop.
bool render_reference_view(const CameraConfig& config, const Floor& floor, const Pose2& pose,
                           std::span<std::uint8_t> out);

// Writes an 8-bit grey image as PNG. Returns false and sets *error on failure.
bool save_png(const std::string& path, std::span<const std::uint8_t> pixels, int width,
              int height, std::string* error);

}  // namespace rig::camera
