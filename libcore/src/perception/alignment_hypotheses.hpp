// SPDX-License-Identifier: Apache-2.0
// The alignment's hypotheses (DESIGN.md §4.3, paper §3.2.1): every pair of non-parallel map
// walls against every BIM wall pair that looks the same gives a pose (yaw and xy), scored
// cheaply; the distinct best of them by S and by matched wall area are kept for the heights,
// refinement and verification. Internal to perception/alignment*.cpp.
#pragma once

#include <vector>

#include "perception/alignment_scene.hpp"
#include "perception/alignment_zone.hpp"

namespace bimproj::align {

/// A wall-pair hypothesis with its cheap score (largest walls only, no z).
struct PairCandidate {
  Pose pose;
  double score;
  double area;   // matched map wall area [m^2]
  bool in_zone;  // its robot xy is in the zone (true without one)
};

/// The wall-pair hypotheses, one per distinct pose (0.5 degree, 5 cm); `generated` counts
/// them before the duplicates are dropped (AlignmentResult::hypotheses).
std::vector<PairCandidate> pair_hypotheses(const Scene& scene, const ZonePrior& zone, size_t* generated);

/// The distinct hypotheses carried to full scoring (sorts `cands` by S): up to max_hypotheses
/// by S, then up to as many more by matched wall area (with a zone, as many inside as outside
/// it). `kept_in`: whether each kept one is in the zone.
std::vector<Pose> keep_hypotheses(const Scene& scene, std::vector<PairCandidate>* cands, std::vector<bool>* kept_in);

}  // namespace bimproj::align
