// SPDX-License-Identifier: Apache-2.0
// Goal search, set cover: the fewest stand poses that serve every target some sample serves
// alone (visibility.hpp), greedily: each round takes the sample and pose that serve the most
// remaining targets at once, ties broken by the lower score.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "planning/search.hpp"
#include "planning/visibility.hpp"

namespace bimproj::planning {

struct Cover {
  size_t sample = 0;
  int pose = 0;  ///< index into the sample's poses (StandPoses)
  /// 0.5 mean distance / max_distance + 0.5 mean incidence / max_incidence; lower is better
  double score = 0;
  std::vector<uint32_t> targets;  ///< indices into search.targets, ascending
};

struct CoverResult {
  std::vector<Cover> covers;  ///< in the order chosen
  /// per sample: the yaw of its best pose in the first round [rad], NaN where it served nothing
  std::vector<double> sample_yaw;
};

/// Targets that fail distance, incidence or sight at a pose that has them in view drop out of
/// that pose's set.
CoverResult set_cover(StandSearch& search, const SingleViews& single);

}  // namespace bimproj::planning
