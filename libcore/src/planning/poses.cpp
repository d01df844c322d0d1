// SPDX-License-Identifier: Apache-2.0
#include "planning/poses.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "planning/stands.hpp"

namespace bimproj::planning {

// The body pitches about the base frame's y axis through its origin (on the floor under the
// robot centre): T_local_base = Trans · Rz(yaw) · Ry(pitch), the same composition the robot's
// odometry reports and the daemon's T_bim_projector uses (DESIGN.md §2).
Eigen::Isometry3d StandPoses::projector_pose(size_t si, int j) const {
  Eigen::Isometry3d T_local_base = Eigen::Isometry3d::Identity();
  T_local_base.linear() = (Eigen::AngleAxisd(yaw_of(j), Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(pitch_of(j), Eigen::Vector3d::UnitY()))
                              .toRotationMatrix();
  T_local_base.translation() = Eigen::Vector3d(samples[si].x(), samples[si].y(), floor);
  return T_local_base * T_base_projector;
}

StandPoses make_stand_poses(std::vector<Eigen::Vector2d> samples, double floor, const GoalSettings& s) {
  constexpr double kPi = 3.14159265358979323846;
  StandPoses p;
  p.samples = std::move(samples);
  p.floor = floor;
  p.nyaw = std::max(1, int(std::lround(2 * kPi / s.yaw_step)));
  p.yaw_step = 2 * kPi / p.nyaw;
  p.pitches = pitch_candidates(s.pitch_min, s.pitch_max, s.pitch_step);
  p.npitch = int(p.pitches.size());
  p.npose = p.nyaw * p.npitch;
  p.T_base_projector = s.T_base_projector;
  return p;
}

}  // namespace bimproj::planning
