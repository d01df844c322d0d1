// SPDX-License-Identifier: Apache-2.0
// Goal search, view costs: how central a target's outline sits in the projector's frame at each
// stand pose. The cost is the largest normalised angular offset of any outline point from the
// frame's centre, each point's offset grown by how far the robot may stop off the goal (the
// heading / pitch tolerance, plus the bearing change of the position tolerance at that point's
// distance): <= 1 means every point stays inside the frame wherever the robot stops within its
// arrival tolerance. Without that margin an object planned at the border is clipped by the
// first real stop. Minimising it is "most central": the widest margin left.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "planning/poses.hpp"
#include "planning/settings.hpp"
#include "planning/targets.hpp"

namespace bimproj::planning {

/// The projector's frame as angles [rad]: centre and half width of the x/z and y/z bearings,
/// and the stopping tolerances that widen each point's offset.
struct FieldOfView {
  double cx = 0, hx = 0, cy = 0, hy = 0;
  double stop_yaw_tolerance = 0, stop_position_tolerance = 0;
};

FieldOfView field_of_view(const GoalSettings& settings);

/// The cost of `points` (scene-local) seen from the projector at T_proj_local; infinite when
/// a point is behind it or within 1 mm of its plane. `margin` scales the stopping margin: 1 =
/// the full tolerance, 0 = the exact goal pose.
double view_cost(const FieldOfView& fov, const Eigen::Isometry3d& T_proj_local,
                 const std::vector<Eigen::Vector3d>& points, double margin);

/// The table samples x targets x poses (float: with the pitch candidates it is the largest
/// table of the search), infinite until a target's row is filled.
class ViewCosts {
 public:
  ViewCosts(size_t samples, size_t targets, int poses);
  double at(size_t si, size_t ti, int j) const { return cost_[(si * nt_ + ti) * npose_ + j]; }
  /// Target ti's cost at every sample and pose.
  void fill(size_t ti, const Target& target, const StandPoses& poses, const FieldOfView& fov, double margin);

 private:
  size_t ns_, nt_;
  int npose_;
  std::vector<float> cost_;
};

}  // namespace bimproj::planning
