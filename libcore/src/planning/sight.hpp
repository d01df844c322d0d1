// SPDX-License-Identifier: Apache-2.0
// Goal search, distance / incidence / sight stage: can the projector at a point serve a target
// it has in view? Each base's centroid within max_distance, seen from its front side within
// the incidence limit (max_incidence_floor for bases facing up), and no element between the
// projector and the base's line-of-sight points.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "planning/reason.hpp"
#include "planning/scene.hpp"
#include "planning/settings.hpp"
#include "planning/targets.hpp"

namespace bimproj::planning {

struct SightLimits {
  double max_distance = 0;         ///< [m]
  double max_incidence = 0;        ///< [rad]
  double max_incidence_floor = 0;  ///< for bases facing up [rad]
  double los_end_margin = 0;       ///< sight lines stop this short of the surface [m]
};

/// The limits of `settings` (max_incidence_floor NaN: max_incidence).
SightLimits sight_limits(const GoalSettings& settings);

/// kReasonOk with the bases' mean distance and largest incidence in *dist, *inc; else the first
/// failing check's reason (distance and incidence of every base, then sight; *dist, *inc unset).
int32_t check_sight(const Scene& scene, const Target& target, const Eigen::Vector3d& P, const SightLimits& limits,
                    double* dist, double* inc);

}  // namespace bimproj::planning
