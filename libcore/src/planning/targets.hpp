// SPDX-License-Identifier: Apache-2.0
// Goal search, first stage: what the projector must see of each object that has a base (its
// outline points for the field of view, a few of them for the line of sight). The stages of
// plan_goals (goals.cpp) in order: targets, candidate stands (stands.hpp), view costs,
// collision, distance / incidence / sight, set cover and travel order.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "planning/bases.hpp"

namespace bimproj::planning {

struct TargetBase {
  Eigen::Vector3d centroid, normal;  ///< scene-local outline centroid; the face's outward unit normal
  bool floor = false;  ///< faces up (within 10°: a slab top, a floor covering): max_incidence_floor applies
  std::vector<Eigen::Vector3d> los_points;  ///< the centroid, then every stride-th outline point
};

struct Target {
  uint32_t object = 0;                  ///< index into the object list
  std::vector<Eigen::Vector3d> points;  ///< every outline point of every base (scene-local)
  std::vector<TargetBase> bases;
};

/// One target per object with a base, in object order. `los_points`: about this many outline
/// points of each base have their line of sight checked (every ceil(n / los_points)-th, beside
/// the centroid).
std::vector<Target> make_targets(const std::vector<ObjectBases>& objects, double los_points);

}  // namespace bimproj::planning
