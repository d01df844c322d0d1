// SPDX-License-Identifier: Apache-2.0
// Goal search: what its later stages (visibility.hpp, set_cover.hpp) share, the targets at the
// stand poses with their view costs, collisions and sight checks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "planning/collision.hpp"
#include "planning/poses.hpp"
#include "planning/scene.hpp"
#include "planning/sight.hpp"
#include "planning/targets.hpp"
#include "planning/view_cost.hpp"

namespace bimproj::planning {

struct StandSearch {
  const Scene& scene;
  const std::vector<Target>& targets;
  const StandPoses& poses;
  StandCollisions& collisions;
  ViewCosts& costs;
  SightLimits sight;

  /// check_sight for target ti from the projector at sample si, pose j.
  int32_t check(size_t si, size_t ti, int j, double* dist, double* inc) const {
    return check_sight(scene, targets[ti], poses.projector_pose(si, j).translation(), sight, dist, inc);
  }
};

}  // namespace bimproj::planning
