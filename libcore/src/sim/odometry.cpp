// SPDX-License-Identifier: Apache-2.0
#include "sim/odometry.hpp"

#include <cmath>

#include "geometry/transform.hpp"

namespace bimproj::sim {

namespace {

// Limits of the simulated drift (the messages spell them): a scale error of 50 % or a yaw drift
// of 0.5 rad per metre is no odometry worth simulating.
constexpr double kMaxScaleError = 0.5;
constexpr double kMaxYawDriftRadPerM = 0.5;

}  // namespace

const Eigen::Isometry3d& OdometryIntegrator::update(const Eigen::Isometry3d& prev, const Eigen::Isometry3d& cur) {
  // The increment in the body frame is what legs and IMU measure; drift corrupts it there.
  Eigen::Isometry3d delta = prev.inverse() * cur;
  const double step = delta.translation().norm();
  distance_ += step;
  delta.translation() *= 1.0 + drift_.scale_error;
  delta.linear() =
      Eigen::AngleAxisd(drift_.yaw_drift_per_m * step, Eigen::Vector3d::UnitZ()).toRotationMatrix() * delta.linear();
  T_map_base_ = orthonormalized(T_map_base_ * delta);
  return T_map_base_;
}

Error odometry_validate(const OdometryDrift& d) {
  if (!std::isfinite(d.scale_error) || !std::isfinite(d.yaw_drift_per_m))
    return make_error(BIMPROJ_E_NOT_FINITE, "odometry drift is NaN or infinite");
  if (!(d.scale_error > -kMaxScaleError && d.scale_error < kMaxScaleError))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "odometry scale error must be in (-0.5, 0.5)");
  if (!(std::abs(d.yaw_drift_per_m) < kMaxYawDriftRadPerM))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "odometry yaw drift must be below 0.5 rad/m");
  return Error::ok();
}

}  // namespace bimproj::sim
