// SPDX-License-Identifier: Apache-2.0
// The work-zone prior of the alignment (DESIGN.md §4.3 "Work zone"): where a hypothesis puts
// the robot, and whether that is in the plan's work zone / the operator's hint. Internal to
// perception/alignment*.cpp.
#pragma once

#include <limits>
#include <vector>

#include "perception/alignment_scene.hpp"

namespace bimproj::align {

/// Even-odd test of `p` against the simple polygon `r`.
bool in_polygon(const std::vector<Eigen::Vector2d>& r, const Eigen::Vector2d& p);

class ZonePrior {
 public:
  /// `zone` null or inactive: every pose is in the zone.
  ZonePrior(const Scene& scene, const AlignmentZone* zone);

  bool active() const { return zone_ != nullptr; }
  const AlignmentZone* zone() const { return zone_; }
  // The xy test needs only yaw and translation (applied to every pair hypothesis, so copies
  // outside the zone cannot crowd the zone's own out of max_hypotheses); the floor test needs
  // the height as well.
  bool xy_ok(const Pose& p) const;
  bool ok(const Pose& p) const;
  /// The map floor plane the robot stands on (NaN: none found, or no zone).
  double robot_floor_map() const { return robot_floor_map_; }

 private:
  void find_robot_floor();

  const Scene& scene_;
  const AlignmentZone* zone_;  // null: the whole site
  double robot_floor_map_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace bimproj::align
