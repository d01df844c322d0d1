// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_heights.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace bimproj::align {

std::vector<Hypothesis> hypotheses_at_heights(const Scene& scene, const ZonePrior& zone, const std::vector<Pose>& kept,
                                              const std::vector<bool>& kept_in, const std::vector<double>& tz) {
  const AlignmentSettings& s = scene.s;
  std::vector<Hypothesis> out;
  for (size_t ki = 0; ki < kept.size(); ++ki) {
    const Pose& p0 = kept[ki];
    // Every height the map's floor/ceiling can take against a site-map floor/ceiling is scored.
    // Stacked identical storeys score the same at each of their heights: every height within
    // the ambiguity margin of the best stays a hypothesis of its own, so the evidence (and the
    // ambiguity rule) decides between storeys instead of the first height that scored best.
    // With a zone the heights on its floors and the others are chosen apart, so that another
    // storey cannot push the zone's own out of the kMaxHeightsPerHypothesis kept.
    std::vector<std::pair<double, double>> zs[2];  // (score, z), [0] outside the zone, [1] inside
    for (double z : tz) {
      Pose q = p0;
      q.t.z() = z;
      zs[kept_in[ki] && zone.ok(q) ? 1 : 0].emplace_back(scene.evaluate(q, true, scene.mw.size(), false).score, z);
    }
    for (int side = 0; side < 2; ++side) {
      auto& zl = zs[side];
      if (zl.empty()) continue;
      std::stable_sort(zl.begin(), zl.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::vector<double> heights;
      for (const auto& [score, z] : zl) {
        if (score < zl.front().first - s.ambiguity_margin || heights.size() >= kMaxHeightsPerHypothesis) break;
        bool near = false;
        for (double h : heights) near = near || std::abs(h - z) <= s.distinct_translation;
        if (!near) heights.push_back(z);
      }
      for (double z : heights) {
        Pose p = p0;
        p.t.z() = z;
        for (int round = 0; round < 2; ++round) {
          Eval e = scene.evaluate(p, true, scene.mw.size(), true);
          // Plain least squares first (the hypothesis may be centimetres off everywhere), the
          // robust weights once every true match sits near its surface.
          scene.refine(&p, e.matches, round == 0 ? 0.0 : s.refine_robust_scale);
        }
        // Judged after refinement (it moves the pose by centimetres): where it really puts the robot.
        const bool in = side == 1 && zone.ok(p);
        out.push_back({p, scene.evaluate(p, true, scene.mw.size(), true), {}, in});
      }
    }
  }
  return out;
}

}  // namespace bimproj::align
