#include "hal/camera_geometry.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace rig::camera {
namespace {

struct CameraPose {
  Eigen::Matrix3d r_cw;  // rows: camera x (right), y (down), z (forward) in world axes
  Eigen::Vector3d centre_w;
};

CameraPose camera_pose(const CameraGeometry& cam, const Pose2& robot) {
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double ct = std::cos(cam.tilt_rad), st = std::sin(cam.tilt_rad);
  const Eigen::Vector3d forward(c * ct, s * ct, -st);
  const Eigen::Vector3d right(s, -c, 0.0);
  const Eigen::Vector3d down = forward.cross(right);
  CameraPose p;
  p.r_cw.row(0) = right.transpose();
  p.r_cw.row(1) = down.transpose();
  p.r_cw.row(2) = forward.transpose();
  p.centre_w = Eigen::Vector3d(robot.x_m + cam.forward_m * c, robot.y_m + cam.forward_m * s,
                               cam.height_m);
  return p;
}

Eigen::Matrix3d intrinsics(const CameraGeometry& cam) {
  Eigen::Matrix3d k;
  k << cam.fx_px(), 0.0, cam.cx_px(), 0.0, cam.fx_px(), cam.cy_px(), 0.0, 0.0, 1.0;
  return k;
}

}  // namespace

double CameraGeometry::fx_px() const { return 0.5 * width_px / std::tan(0.5 * hfov_rad); }

std::optional<Pixel> project_ground(const CameraGeometry& cam, const Pose2& robot, double x_m,
                                    double y_m) {
  const CameraPose p = camera_pose(cam, robot);
  const Eigen::Vector3d pc = p.r_cw * (Eigen::Vector3d(x_m, y_m, 0.0) - p.centre_w);
  if (pc.z() <= 1e-9) return std::nullopt;
  return Pixel{cam.cx_px() + cam.fx_px() * pc.x() / pc.z(),
               cam.cy_px() + cam.fx_px() * pc.y() / pc.z()};
}

std::array<double, 9> ground_to_image(const CameraGeometry& cam, const Pose2& robot) {
  const CameraPose p = camera_pose(cam, robot);
  const Eigen::Vector3d t = -p.r_cw * p.centre_w;
  Eigen::Matrix3d rt;
  rt.col(0) = p.r_cw.col(0);
  rt.col(1) = p.r_cw.col(1);
  rt.col(2) = t;
  const Eigen::Matrix3d h = intrinsics(cam) * rt;
  std::array<double, 9> out{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(r * 3 + c)] = h(r, c);
  return out;
}

RowGround row_ground(const CameraGeometry& cam, double v_px) {
  // Ray through row v in the robot frame: z_cam + a * y_cam, a = (v - cy) / f; it meets
  // the floor after lambda = h / (sin(tilt) + a cos(tilt)) units along the ray.
  const double a = (v_px - cam.cy_px()) / cam.fx_px();
  const double ct = std::cos(cam.tilt_rad), st = std::sin(cam.tilt_rad);
  const double down = st + a * ct;
  if (down <= 1e-6) return {};
  const double lambda = cam.height_m / down;
  return RowGround{true, cam.forward_m + lambda * (ct - a * st), lambda / cam.fx_px()};
}

}  // namespace rig::camera
