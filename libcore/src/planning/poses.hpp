// SPDX-License-Identifier: Apache-2.0
// Goal search, stand poses: every candidate stand position (stands.hpp) at every yaw and body
// pitch, and where the projector is at each. A pose index j runs over yaw x body pitch: yaw
// index j / npitch, pitch index j % npitch.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "planning/settings.hpp"

namespace bimproj::planning {

struct StandPoses {
  std::vector<Eigen::Vector2d> samples;  ///< stand positions, scene-local xy
  double floor = 0;                      ///< scene-local z
  int nyaw = 1;                          ///< yaw candidates, evenly over the full turn
  int npitch = 1;                        ///< body pitch candidates
  int npose = 1;                         ///< nyaw * npitch
  double yaw_step = 0;                   ///< [rad]
  std::vector<double> pitches;           ///< body pitch candidates [rad], nearest to level first on ties
  Eigen::Isometry3d T_base_projector = Eigen::Isometry3d::Identity();

  int yaw_index(int j) const { return j / npitch; }
  double yaw_of(int j) const { return yaw_index(j) * yaw_step; }
  double pitch_of(int j) const { return pitches[size_t(j % npitch)]; }
  /// T_local_projector at sample si, pose j.
  Eigen::Isometry3d projector_pose(size_t si, int j) const;
};

/// The poses over `samples` on the floor at `floor` (scene-local z): yaws about settings.yaw_step
/// apart (rounded to a whole number per turn), pitches from pitch_candidates over [pitch_min,
/// pitch_max], the projector mount T_base_projector.
StandPoses make_stand_poses(std::vector<Eigen::Vector2d> samples, double floor, const GoalSettings& settings);

}  // namespace bimproj::planning
