#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <vector>

#include "camera_emu/camera_emu.hpp"

namespace rig::camera {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Default camera: 64x48, hfov 60 deg, 0.25 m high, 45 deg down, 0.10 m ahead of the axle.
// fx = 32 / tan(30 deg) = 55.4256 px; cx = 31.5, cy = 23.5.
TEST(CameraGeometry, ProjectsHandComputedFloorPoints) {
  const CameraGeometry cam;
  EXPECT_NEAR(cam.fx_px(), 55.4256, 1e-4);
  const Pose2 origin{0.0, 0.0, 0.0};
  // The optical axis, 45 deg down from 0.25 m, meets the floor 0.25 m ahead of the camera,
  // i.e. 0.35 m ahead of the axle: the principal point.
  auto p = project_ground(cam, origin, 0.35, 0.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->u, 31.5, 1e-9);
  EXPECT_NEAR(p->v, 23.5, 1e-9);
  // 0.1 m to the left of that: depth z = 0.25*cos45 + 0.25*sin45 = 0.353553 m, x_cam = -0.1,
  // u = 31.5 - 55.4256 * 0.1 / 0.353553 = 15.8233.
  p = project_ground(cam, origin, 0.35, 0.1);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->u, 15.8233, 1e-3);
  EXPECT_NEAR(p->v, 23.5, 1e-9);
  // 0.60 m ahead on the centre line: relative (0.5, 0, -0.25); z = 0.75*cos45 = 0.530330,
  // y_cam = -0.5*sin45 + 0.25*cos45 = -0.176777, v = 23.5 - 55.4256*0.333333 = 5.0248.
  p = project_ground(cam, origin, 0.60, 0.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->u, 31.5, 1e-9);
  EXPECT_NEAR(p->v, 5.0248, 1e-3);
  // A point behind the camera never reaches the image.
  EXPECT_FALSE(project_ground(cam, origin, -1.0, 0.0));
}

TEST(CameraGeometry, RobotPoseRotatesAndShiftsTheView) {
  const CameraGeometry cam;
  // Facing north from (1, 2): "0.35 m ahead" is (1, 2.35), "0.1 m left" is west.
  const Pose2 north{1.0, 2.0, kPi / 2};
  auto p = project_ground(cam, north, 1.0, 2.35);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->u, 31.5, 1e-9);
  EXPECT_NEAR(p->v, 23.5, 1e-9);
  p = project_ground(cam, north, 0.9, 2.35);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->u, 15.8233, 1e-3);
}

TEST(CameraGeometry, HomographyAgreesWithProjection) {
  const CameraGeometry cam;
  const Pose2 pose{0.7, -1.3, 0.4};
  const auto h = ground_to_image(cam, pose);
  for (double f = 0.2; f < 0.7; f += 0.1)
    for (double l = -0.2; l <= 0.2; l += 0.1) {
      const double x = pose.x_m + f * std::cos(pose.theta_rad) - l * std::sin(pose.theta_rad);
      const double y = pose.y_m + f * std::sin(pose.theta_rad) + l * std::cos(pose.theta_rad);
      const double w = h[6] * x + h[7] * y + h[8];
      const auto p = project_ground(cam, pose, x, y);
      ASSERT_TRUE(p);
      EXPECT_NEAR((h[0] * x + h[1] * y + h[2]) / w, p->u, 1e-9);
      EXPECT_NEAR((h[3] * x + h[4] * y + h[5]) / w, p->v, 1e-9);
    }
}

TEST(CameraGeometry, RowGroundInvertsProjection) {
  const CameraGeometry cam;
  const Pose2 origin{};
  // Row 23.5 sees 0.35 m ahead; row 5.0248 sees 0.60 m ahead (hand-computed above).
  auto r = row_ground(cam, 23.5);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.forward_m, 0.35, 1e-9);
  // lateral per px at the principal row = depth / f = 0.353553 / 55.4256.
  EXPECT_NEAR(r.lateral_m_per_px, 0.353553 / 55.4256, 1e-6);
  r = row_ground(cam, 5.0248);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.forward_m, 0.60, 1e-4);
  for (int v = 0; v < cam.height_px; ++v) {
    const RowGround g = row_ground(cam, v);
    ASSERT_TRUE(g.valid);
    const auto p = project_ground(cam, origin, g.forward_m, 0.05);
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->v, v, 1e-6);
    EXPECT_NEAR((cam.cx_px() - p->u) * g.lateral_m_per_px, 0.05, 1e-9);
  }
  // A camera looking up at the horizon has rows that never meet the floor.
  CameraGeometry flat = cam;
  flat.tilt_rad = 0.0;
  EXPECT_FALSE(row_ground(flat, 0.0).valid);
}

Floor line_floor() {
  // 4 x 4 m floor around the origin with one bright stripe along world X (y = 0).
  Floor floor({-2.0, 2.0, 4.0, 4.0, 200.0}, 60);
  floor.paint_segment(-2.0, 0.0, 2.0, 0.0, 0.05, 200);
  return floor;
}

TEST(CameraEmu, RendersAStripeStraightAheadInTheCentreColumns) {
  const Floor floor = line_floor();
  EXPECT_EQ(floor.grey_at(0.0, 0.0), 200);
  EXPECT_EQ(floor.grey_at(0.0, 0.5), 60);
  CameraConfig cfg;
  cfg.noise_sigma_grey = 0.0;
  CameraEmu cam(cfg);
  std::vector<std::uint8_t> frame(cam.frame_bytes());
  ASSERT_TRUE(cam.render(floor, {0, 0, 0}, {0, 0, 0}, 0, frame));
  const int w = cfg.geometry.width_px;
  for (int v = 0; v < cfg.geometry.height_px; ++v) {
    const std::uint8_t* row = &frame[static_cast<std::size_t>(v) * w];
    EXPECT_GT(row[31], 150) << "row " << v;
    EXPECT_GT(row[32], 150) << "row " << v;
    EXPECT_LT(row[5], 70) << "row " << v;
    EXPECT_LT(row[58], 70) << "row " << v;
  }
  // Turned 90 deg left the stripe crosses the view: now it is floor straight ahead.
  ASSERT_TRUE(cam.render(floor, {0, 0, kPi / 2}, {0, 0, kPi / 2}, 1, frame));
  EXPECT_LT(frame[static_cast<std::size_t>(24) * w + 32], 70);
}

TEST(CameraEmu, StripeLandsWhereTheGeometryPutsIt) {
  // A stripe 0.1 m to the left, along the heading: at row 23.5 it sits near u = 15.8.
  Floor floor({-2.0, 2.0, 4.0, 4.0, 200.0}, 60);
  floor.paint_segment(-2.0, 0.1, 2.0, 0.1, 0.02, 220);
  CameraConfig cfg;
  cfg.noise_sigma_grey = 0.0;
  CameraEmu cam(cfg);
  std::vector<std::uint8_t> frame(cam.frame_bytes());
  ASSERT_TRUE(cam.render(floor, {0, 0, 0}, {0, 0, 0}, 0, frame));
  const int w = cfg.geometry.width_px;
  for (int v : {23, 24}) {
    double sum = 0, weight = 0;
    for (int u = 0; u < w; ++u) {
      const double g = frame[static_cast<std::size_t>(v) * w + u] - 60.0;
      if (g > 5) { sum += g * u; weight += g; }
    }
    ASSERT_GT(weight, 0);
    const auto expect = project_ground(cfg.geometry, {0, 0, 0},
                                       row_ground(cfg.geometry, v).forward_m, 0.1);
    EXPECT_NEAR(sum / weight, expect->u, 0.5) << "row " << v;
  }
}

TEST(CameraEmu, NoiseIsSeededPerFrame) {
  const Floor floor = line_floor();
  CameraConfig cfg;
  cfg.noise_sigma_grey = 6.0;
  cfg.seed = 42;
  CameraEmu a(cfg), b(cfg);
  std::vector<std::uint8_t> fa(a.frame_bytes()), fb(a.frame_bytes()), fc(a.frame_bytes());
  ASSERT_TRUE(a.render(floor, {0, 0, 0}, {0, 0, 0}, 7, fa));
  ASSERT_TRUE(b.render(floor, {0, 0, 0}, {0, 0, 0}, 7, fb));
  ASSERT_TRUE(b.render(floor, {0, 0, 0}, {0, 0, 0}, 8, fc));
  EXPECT_EQ(fa, fb);
  EXPECT_NE(fa, fc);
  // Noise around the floor level: sample standard deviation near sigma in a floor patch.
  double sum = 0, sq = 0;
  int n = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 12; ++u) {
      const double g = fa[static_cast<std::size_t>(v) * 64 + u];
      sum += g; sq += g * g; ++n;
    }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 60.0, 1.5);
  EXPECT_NEAR(sd, 6.0, 1.5);
}

TEST(CameraEmu, MotionBlurSmearsTheStripeWhenTurning) {
  const Floor floor = line_floor();
  CameraConfig cfg;
  cfg.noise_sigma_grey = 0.0;
  CameraEmu sharp(cfg);
  cfg.exposure_s = 0.05;
  CameraEmu blurred(cfg);
  std::vector<std::uint8_t> fs(sharp.frame_bytes()), fb(sharp.frame_bytes());
  const Pose2 now{0, 0, 0}, before{0, 0, -0.15};  // turning left at 3 rad/s
  ASSERT_TRUE(sharp.render(floor, now, before, 0, fs));
  ASSERT_TRUE(blurred.render(floor, now, before, 0, fb));
  // Blur spreads the stripe sideways: its peak drops and its skirt rises, the mean stays.
  const int row = 24 * 64;
  EXPECT_LT(fb[row + 31] + fb[row + 32], fs[row + 31] + fs[row + 32]);
  long ss = 0, sb = 0;
  for (int u = 0; u < 64; ++u) { ss += fs[row + u]; sb += fb[row + u]; }
  EXPECT_NEAR(static_cast<double>(sb), static_cast<double>(ss), 0.03 * ss);
  // No motion, no blur.
  ASSERT_TRUE(blurred.render(floor, now, now, 0, fb));
  EXPECT_EQ(fb, fs);
}

// The integer sampler against OpenCV's warpPerspective + INTER_AREA (the reference view) on
// a floor of crossing lines and an obstacle, from poses at every heading, including ones
// where the view runs along the floor's columns (the transposed copy) and past its edge.
TEST(CameraEmu, SampledViewAgreesWithOpenCvWarpPerspective) {
  Floor floor({-2.0, 2.0, 4.0, 4.0, 200.0}, 60);
  for (double y = -1.5; y <= 1.5; y += 0.5) floor.paint_segment(-2.0, y, 2.0, y, 0.05, 200);
  for (double x = -1.5; x <= 1.5; x += 0.5) floor.paint_segment(x, -2.0, x, 2.0, 0.05, 200);
  floor.paint_square(0.3, 0.2, 0.25, 20);
  for (int supersample : {1, 2, 3}) {
    CameraConfig cfg;
    cfg.noise_sigma_grey = 0.0;
    cfg.supersample = supersample;
    CameraEmu cam(cfg);
    std::vector<std::uint8_t> fast(cam.frame_bytes()), reference(cam.frame_bytes());
    for (int k = 0; k < 24; ++k) {
      const Pose2 pose{-1.7 + 0.15 * k, 0.9 - 0.08 * k, k * (2.0 * kPi / 24) + 0.1};
      ASSERT_TRUE(cam.render(floor, pose, pose, 0, fast));
      ASSERT_TRUE(render_reference_view(cfg, floor, pose, reference));
      // OpenCV interpolates at 1/32 px and rounds twice; the sampler at 1/256 px, once.
      // Measured: at most 3 grey levels apart, 0.05 on average.
      int worst = 0;
      double total = 0;
      for (std::size_t i = 0; i < fast.size(); ++i) {
        const int d = std::abs(int{fast[i]} - int{reference[i]});
        worst = std::max(worst, d);
        total += d;
      }
      EXPECT_LE(worst, 4) << "ss " << supersample << " pose " << k;
      EXPECT_LT(total / static_cast<double>(fast.size()), 0.15) << "ss " << supersample << " pose " << k;
    }
  }
  // Painting after a render is seen by the next one (the transposed copy is remade).
  CameraConfig cfg;
  cfg.noise_sigma_grey = 0.0;
  CameraEmu cam(cfg);
  std::vector<std::uint8_t> before(cam.frame_bytes()), after(cam.frame_bytes());
  const Pose2 north{0.0, 0.0, kPi / 2};
  ASSERT_TRUE(cam.render(floor, north, north, 0, before));
  floor.paint_square(0.0, 0.45, 0.3, 250);
  ASSERT_TRUE(cam.render(floor, north, north, 1, after));
  EXPECT_NE(before, after);
}

TEST(CameraEmu, RejectsASmallBufferAndDumpsPng) {
  const Floor floor = line_floor();
  CameraEmu cam(CameraConfig{});
  std::vector<std::uint8_t> small(10);
  EXPECT_FALSE(cam.render(floor, {}, {}, 0, small));
  std::vector<std::uint8_t> frame(cam.frame_bytes());
  ASSERT_TRUE(cam.render(floor, {}, {}, 0, frame));
  const auto path = std::filesystem::temp_directory_path() / "camera_emu_test_frame.png";
  std::string err;
  ASSERT_TRUE(save_png(path.string(), frame, 64, 48, &err)) << err;
  EXPECT_GT(std::filesystem::file_size(path), 50u);
  std::filesystem::remove(path);
  EXPECT_FALSE(save_png("/nonexistent-dir/x.png", frame, 64, 48, &err));
  EXPECT_NE(err.find("/nonexistent-dir/x.png"), std::string::npos);
}

}  // namespace
}  // namespace rig::camera
