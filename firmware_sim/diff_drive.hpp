// DiffDrive: the simulated robot body — two driven wheels on an axle, rim-speed set-points
// followed under speed and acceleration limits, quadrature-style encoders, and the true
// pose the wheels actually produce.
//
// Odometry noise follows Thrun's sampled odometry motion model (Probabilistic Robotics
// §5.4, as in nav2 AMCL's differential model): the wheels' increment over one physics step
// is decomposed into (rot1, trans, rot2) and the true motion is that increment perturbed
// by zero-mean Gaussians with variances
//   rot1, rot2 : alpha1 * rot^2   + alpha2 * trans^2
//   trans      : alpha3 * trans^2 + alpha4 * (rot1^2 + rot2^2)
// The encoders count what the wheels turned; the floor is where the slip happens. Because
// the variances are per step, the alphas are quoted per physics step (SimConfig, 5 ms).
// Deterministic for a given seed and call sequence. Allocation-free after construction.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace rig::sim {

struct DriveParams {
  double wheel_base_m = 0.30;           // [m]
  double wheel_radius_m = 0.04;         // [m]
  int encoder_ticks_per_rev = 2048;     // [ticks/rev]
  double max_wheel_speed_mps = 0.5;     // [m/s]
  double max_wheel_accel_mps2 = 1.0;    // [m/s^2]
  bool noise = true;
  double alpha1 = 0.2;    // [rad^2/rad^2] rotation noise from rotation
  double alpha2 = 0.1;    // [rad^2/m^2]   rotation noise from translation
  double alpha3 = 0.1;    // [m^2/m^2]     translation noise from translation
  double alpha4 = 0.01;   // [m^2/rad^2]   translation noise from rotation

  double ticks_per_m() const;  // encoder ticks per metre of rim travel
};

class DiffDrive {
 public:
  DiffDrive(const DriveParams& params, std::uint64_t seed);

  const DriveParams& params() const { return params_; }
  // Rim-speed set-points [m/s]; clamped to the speed limit.
  void set_command(double left_mps, double right_mps);
  // Advances by dt_s [s]: wheel speeds slew towards the set-points at the acceleration
  // limit, encoders count, the true pose moves by the noisy increment (heading at mid-step; 5 ms steps keep
  // the chord error below 1e-7 m at the speed limit).
  void step(double dt_s);

  // True pose (x [m], y [m], theta [rad]) in the world frame of camera_geometry.hpp.
  const Eigen::Vector3d& pose() const { return pose_; }
  void set_pose(const Eigen::Vector3d& pose) { pose_ = pose; }
  // Current rim speeds (left, right) [m/s].
  const Eigen::Vector2d& wheel_speeds() const { return wheel_mps_; }
  std::int32_t encoder_left() const { return ticks_left_; }
  std::int32_t encoder_right() const { return ticks_right_; }

 private:
  DriveParams params_;
  Eigen::Matrix2d body_from_wheels_;  // (v, omega) = M * (v_left, v_right)
  Eigen::Vector3d pose_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d wheel_mps_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d target_mps_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d rim_travel_m_ = Eigen::Vector2d::Zero();  // cumulative, for the encoders
  std::int32_t ticks_left_ = 0;
  std::int32_t ticks_right_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace rig::sim
