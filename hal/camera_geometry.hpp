// camera_geometry: the pinhole camera on the robot, as plain numbers and pure functions.
//
// This is the camera's "datasheet": the emulator renders with it and the control host
// builds its row tables from it. No OpenCV here (its headers are slow to compile and the
// control host must not depend on it).
//
// Frames and conventions:
//   world  X east, Y north, Z up [m]; robot heading theta CCW from east [rad]. Route cell
//          (cx, cy) of a map (y grows towards S) has its centre at (cx*pitch, -cy*pitch).
//   robot  x forward, y left, origin at the wheel-axle centre on the floor.
//   camera OpenCV convention: x right, y down (in the image), z along the optical axis.
//   image  pixel centres at integer (u, v); u = column from the left, v = row from the top.
#pragma once

#include <array>
#include <optional>

namespace rig::camera {

// Where the robot stands on the floor.
struct Pose2 {
  double x_m = 0.0;        // [m] world X
  double y_m = 0.0;        // [m] world Y
  double theta_rad = 0.0;  // [rad] CCW from world X
};

struct CameraGeometry {
  int width_px = 64;          // 1970s TV camera digitised coarsely (PAPER.md §3.1)
  int height_px = 48;
  double hfov_rad = 1.0471975511965976;  // [rad] horizontal field of view (60 deg)
  double height_m = 0.25;     // [m] optical centre above the floor
  double tilt_rad = 0.7853981633974483;  // [rad] optical axis below horizontal (45 deg)
  double forward_m = 0.10;    // [m] optical centre ahead of the axle centre

  double fx_px() const;  // focal length [px]; square pixels, so fy = fx
  double cx_px() const { return (width_px - 1) * 0.5; }
  double cy_px() const { return (height_px - 1) * 0.5; }
};

struct Pixel {
  double u = 0.0;  // [px] column
  double v = 0.0;  // [px] row
};

// Projects the floor point (X, Y, 0) [m, world] seen from `robot`; nullopt when the point
// is behind the camera (never lands on the image plane).
std::optional<Pixel> project_ground(const CameraGeometry& cam, const Pose2& robot, double x_m,
                                    double y_m);

// Row-major 3x3 homography H = K [r1 r2 t] taking floor points (X, Y, 1) [m, world] to
// image points (u, v, 1) up to scale.
std::array<double, 9> ground_to_image(const CameraGeometry& cam, const Pose2& robot);

// Where the rays of image row v meet the floor, in the robot frame. All pixels of one row
// see the same forward distance (no roll); their lateral position is
// lateral_m = (cx - u) * lateral_m_per_px (left positive).
struct RowGround {
  bool valid = false;             // false at or above the horizon
  double forward_m = 0.0;         // [m] ahead of the axle centre
  double lateral_m_per_px = 0.0;  // [m/px]
};
RowGround row_ground(const CameraGeometry& cam, double v_px);

}  // namespace rig::camera
