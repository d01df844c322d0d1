// SPDX-License-Identifier: Apache-2.0
#include "planning/view_cost.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bimproj::planning {

FieldOfView field_of_view(const GoalSettings& s) {
  const double ax0 = std::atan(s.tan_x_min), ax1 = std::atan(s.tan_x_max);
  const double ay0 = std::atan(s.tan_y_min), ay1 = std::atan(s.tan_y_max);
  FieldOfView f;
  f.cx = 0.5 * (ax0 + ax1);
  f.hx = 0.5 * (ax1 - ax0);
  f.cy = 0.5 * (ay0 + ay1);
  f.hy = 0.5 * (ay1 - ay0);
  f.stop_yaw_tolerance = s.stop_yaw_tolerance;
  f.stop_position_tolerance = s.stop_position_tolerance;
  return f;
}

double view_cost(const FieldOfView& f, const Eigen::Isometry3d& T_proj_local,
                 const std::vector<Eigen::Vector3d>& points, double margin) {
  double c = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = T_proj_local * p;
    if (q.z() < 1e-3) return std::numeric_limits<double>::infinity();
    const double m = margin * (f.stop_yaw_tolerance + std::atan(f.stop_position_tolerance / q.norm()));
    c = std::max({c, (std::abs(std::atan2(q.x(), q.z()) - f.cx) + m) / f.hx,
                  (std::abs(std::atan2(q.y(), q.z()) - f.cy) + m) / f.hy});
  }
  return c;
}

ViewCosts::ViewCosts(size_t samples, size_t targets, int poses)
    : ns_(samples),
      nt_(targets),
      npose_(poses),
      cost_(samples * targets * size_t(poses), std::numeric_limits<float>::infinity()) {}

void ViewCosts::fill(size_t ti, const Target& target, const StandPoses& poses, const FieldOfView& fov, double margin) {
  for (size_t si = 0; si < ns_; ++si)
    for (int j = 0; j < npose_; ++j)
      cost_[(si * nt_ + ti) * npose_ + j] =
          float(view_cost(fov, poses.projector_pose(si, j).inverse(), target.points, margin));
}

}  // namespace bimproj::planning
