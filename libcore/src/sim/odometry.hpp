// SPDX-License-Identifier: Apache-2.0
// Odometry with drift: integrates the robot's true body motion into its own "map" frame with a
// scale error and a yaw drift per metre travelled, as leg/IMU odometry does.
#pragma once

#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj::sim {

struct OdometryDrift {
  double scale_error = 0.0;      ///< relative error of the travelled distance [1], e.g. 0.01 = +1 %
  double yaw_drift_per_m = 0.0;  ///< heading error added per metre travelled [rad/m]
};

class OdometryIntegrator {
 public:
  /// Starts at T_map_base = `T_map_base0` (the sim draws it from the unknown T_bim_map).
  OdometryIntegrator(const Eigen::Isometry3d& T_map_base0, const OdometryDrift& drift)
      : T_map_base_(T_map_base0), drift_(drift) {}

  /// Integrates the true motion from T_true_prev to T_true_cur (both T_world_base, any world);
  /// returns the new odometry estimate T_map_base.
  const Eigen::Isometry3d& update(const Eigen::Isometry3d& T_true_prev, const Eigen::Isometry3d& T_true_cur);

  const Eigen::Isometry3d& pose() const { return T_map_base_; }
  double distance() const { return distance_; }  ///< true distance travelled so far [m]

 private:
  Eigen::Isometry3d T_map_base_;
  OdometryDrift drift_;
  double distance_ = 0.0;
};

Error odometry_validate(const OdometryDrift& d);

}  // namespace bimproj::sim
