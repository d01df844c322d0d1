// SPDX-License-Identifier: Apache-2.0
// Goal search, per-target checks: each target on its own, at each sample, at its most central
// in-view pose that is collision-free: then distance, incidence and line of sight there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "planning/reason.hpp"
#include "planning/search.hpp"
#include "planning/view_cost.hpp"

namespace bimproj::planning {

struct SingleViews {
  size_t nt = 0;                ///< targets
  std::vector<int32_t> reason;  ///< samples x targets, row-major: kReasonOk when the sample serves it alone
  std::vector<char> blocked;    ///< per sample: the body collides at every yaw
  std::vector<char> at_edge;    ///< per target: served only at the exact goal pose (no stopping margin)

  bool ok(size_t si, size_t ti) const { return reason[si * nt + ti] == kReasonOk; }
};

/// Fills search.costs target by target. A target no stand serves with the stopping margin is
/// checked again at the exact goal pose (margin 0) and flagged at_edge, when fov has a
/// stopping tolerance, rather than refused: a partition from floor to ceiling, for one, fills
/// the frame's height.
SingleViews check_targets_alone(StandSearch& search, const FieldOfView& fov);

}  // namespace bimproj::planning
