#include "firmware_sim/diff_drive.hpp"

#include <algorithm>
#include <cmath>

namespace rig::sim {

double DriveParams::ticks_per_m() const {
  return encoder_ticks_per_rev / (2.0 * 3.14159265358979323846 * wheel_radius_m);
}

DiffDrive::DiffDrive(const DriveParams& params, std::uint64_t seed) : params_(params), rng_(seed) {
  body_from_wheels_ << 0.5, 0.5, -1.0 / params_.wheel_base_m, 1.0 / params_.wheel_base_m;
}

void DiffDrive::set_command(double left_mps, double right_mps) {
  const double vmax = params_.max_wheel_speed_mps;
  target_mps_ = Eigen::Vector2d(std::clamp(left_mps, -vmax, vmax), std::clamp(right_mps, -vmax, vmax));
}

void DiffDrive::step(double dt_s) {
  if (dt_s <= 0.0) return;
  const double dv_max = params_.max_wheel_accel_mps2 * dt_s;
  const Eigen::Vector2d start = wheel_mps_;
  wheel_mps_ += (target_mps_ - wheel_mps_).cwiseMax(-dv_max).cwiseMin(dv_max);
  // Trapezoidal rim travel over the step (speed ramps linearly).
  const Eigen::Vector2d travel = 0.5 * (start + wheel_mps_) * dt_s;
  rim_travel_m_ += travel;
  const double tpm = params_.ticks_per_m();
  ticks_left_ = static_cast<std::int32_t>(static_cast<std::int64_t>(std::floor(rim_travel_m_.x() * tpm)));
  ticks_right_ = static_cast<std::int32_t>(static_cast<std::int64_t>(std::floor(rim_travel_m_.y() * tpm)));

  const Eigen::Vector2d body = body_from_wheels_ * travel;  // (trans [m], rot [rad])
  double trans = body.x();
  double rot1 = 0.5 * body.y();
  double rot2 = 0.5 * body.y();
  if (params_.noise) {
    const double t2 = trans * trans, r1 = rot1 * rot1, r2 = rot2 * rot2;
    const double sd_rot1 = std::sqrt(params_.alpha1 * r1 + params_.alpha2 * t2);
    const double sd_trans = std::sqrt(params_.alpha3 * t2 + params_.alpha4 * (r1 + r2));
    const double sd_rot2 = std::sqrt(params_.alpha1 * r2 + params_.alpha2 * t2);
    rot1 -= sd_rot1 * unit_normal_(rng_);
    trans -= sd_trans * unit_normal_(rng_);
    rot2 -= sd_rot2 * unit_normal_(rng_);
  }
  const double heading = pose_.z() + rot1;
  pose_.x() += trans * std::cos(heading);
  pose_.y() += trans * std::sin(heading);
  pose_.z() = std::remainder(pose_.z() + rot1 + rot2, 2.0 * 3.14159265358979323846);
}

}  // namespace rig::sim
