// SPDX-License-Identifier: Apache-2.0
// The kept hypotheses at their heights (DESIGN.md §4.3): each kept wall-pair pose is scored at
// every vertical offset the map's floors/ceilings can take against the site map's, every
// height that scores within ambiguity_margin of its best becomes a hypothesis of its own
// (stacked identical storeys), refined by least squares on its plane correspondences and
// scored in full. Internal to perception/alignment*.cpp.
#pragma once

#include <vector>

#include "perception/alignment_scene.hpp"
#include "perception/alignment_zone.hpp"

namespace bimproj::align {

// Storeys a wall-pair hypothesis is tried at when several heights score alike (stacked
// identical rooms): each becomes a hypothesis of its own.
constexpr size_t kMaxHeightsPerHypothesis = 4;

/// Observed map area on / off the BIM surfaces under a hypothesis (alignment_verify.hpp).
struct Evidence {
  double support = 0, conflict = 0;  // [m^2]
};

/// A hypothesis in full: refined pose, its correspondences and S, and (verify = 1) its evidence.
struct Hypothesis {
  Pose pose;
  Eval eval;
  Evidence ev;
  bool in_zone = true;
  bool full_verified = false;  // verified with every sample (a contender must be)
};

/// `kept` and `kept_in` from keep_hypotheses, `tz` from Scene::vertical_offsets.
std::vector<Hypothesis> hypotheses_at_heights(const Scene& scene, const ZonePrior& zone, const std::vector<Pose>& kept,
                                              const std::vector<bool>& kept_in, const std::vector<double>& tz);

}  // namespace bimproj::align
