// SPDX-License-Identifier: Apache-2.0
// The alignment's verdict (DESIGN.md §4.3): on the ranked hypotheses, the work zone's gate,
// then the claim (ALIGNED), AMBIGUOUS with its contenders, or a refusal, with the reason.
// Internal to perception/alignment*.cpp.
#pragma once

#include <string>
#include <vector>

#include "perception/alignment_heights.hpp"
#include "perception/alignment_scene.hpp"
#include "perception/alignment_zone.hpp"

namespace bimproj::align {

struct Verdict {
  int outcome = kAligned;
  std::string reason;
};

/// Table 1's distance and angle statistics of `matches` (out->detected must be set).
void fill_match_metrics(AlignmentMetrics* out, const std::vector<PlaneMatch>& matches);

/// With an active zone: drops the hypotheses outside it from `full` (ranked, best first;
/// counted in res->zone_discarded). Returns true with `v` a refusal when none is inside, or when
/// the best outside explains the map clearly better than the best inside (res->best: that one).
bool zone_refuses(const Scene& scene, const ZonePrior& zone, double observed_area, std::vector<Hypothesis>* full,
                  AlignmentResult* res, Verdict* v);

/// The verdict on the non-empty ranked hypotheses `full`: sets res->best, second, matches,
/// metrics and (AMBIGUOUS) contenders.
Verdict verdict(const Scene& scene, const std::vector<Hypothesis>& full, double observed_area, AlignmentResult* res);

}  // namespace bimproj::align
