// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment.hpp"

#include <string>
#include <utility>
#include <vector>

#include "perception/alignment_heights.hpp"
#include "perception/alignment_hypotheses.hpp"
#include "perception/alignment_scene.hpp"
#include "perception/alignment_verdict.hpp"
#include "perception/alignment_verify.hpp"
#include "perception/alignment_zone.hpp"

namespace bimproj {

// Ranges: where bimprojd's align.* keys had narrower ones (max_distance 0.01-2 m, min_score and
// ambiguity_area up to 1000), those won here (issue #15): a gate of 10 m or a score of 1e6 is a
// typo for any caller, and the daemon's keys now take their range from this table.
std::vector<SettingEntry> AlignmentSettings::table() {
  return {
      {"min_cos", &min_cos, 0.5, 1.0, false, "",
       "eq. 4 gate on cos(theta) between a map plane's and a BIM surface's normals"},
      {"max_distance", &max_distance, 0.01, 2.0, false, "m",
       "match gate, map plane centroid to BIM plane (paper: 0.2 m)"},
      {"lambda", &lambda, 0.0, 10.0, false, "", "eq. 5 weight of semantic agreement in S = N_geom + lambda N_sem"},
      {"min_pair_angle", &min_pair_angle, 0.05, 1.5708, false, "rad",
       "pairs of walls closer to parallel than this give no hypothesis"},
      {"extent_tolerance", &extent_tolerance, 0.0, 100.0, false, "m",
       "BIM extents are grown by this before overlap tests"},
      {"min_overlap", &min_overlap, 0.0, 1.0, false, "",
       "share of a map plane's extent that must lie on its BIM surface"},
      {"max_pair_planes", &max_pair_planes, 2, 1000, true, "",
       "hypotheses come from pairs of the largest this-many walls"},
      {"max_hypotheses", &max_hypotheses, 1, 10000, true, "",
       "distinct hypotheses carried to full scoring and refinement"},
      {"ambiguity_margin", &ambiguity_margin, 0.0, 1000.0, false, "",
       "best S - runner-up S below this: ambiguous (verify = 0)"},
      {"min_score", &min_score, 0.0, 1000.0, false, "", "best S below this: refused"},
      {"min_match_ratio", &min_match_ratio, 0.0, 1.0, false, "",
       "matched / detected walls below this: refused (verify = 0)"},
      {"distinct_yaw", &distinct_yaw, 0.0, 3.2, false, "rad", "hypotheses closer than this in yaw ..."},
      {"distinct_translation", &distinct_translation, 0.0, 1000.0, false, "m",
       "... and in translation are the same solution"},
      {"refine_iterations", &refine_iterations, 0, 100, true, "", "Gauss-Newton iterations of the final least squares"},
      {"refine_robust_scale", &refine_robust_scale, 0.0, 1.0, false, "m",
       "Cauchy scale of the last refinement round (0 = plain least squares)"},
      {"vertical_tolerance", &vertical_tolerance, 0.0, 0.7, false, "rad",
       "a BIM surface within this of vertical / horizontal counts as such"},
      {"door_floor_tolerance", &door_floor_tolerance, 0.0, 2.0, false, "m",
       "a BIM hole starting this close to the wall bottom is a door"},
      {"verify", &verify, 0, 1, true, "",
       "1 = decide on verified area evidence; 0 = on S and ambiguity_margin alone (the paper)"},
      {"verify_distance", &verify_distance, 0.005, 1.0, false, "m",
       "a sample supports a BIM surface within this of its plane ..."},
      {"verify_edge", &verify_edge, 0.0, 2.0, false, "m", "... and within this of its polygon (holes are not surface)"},
      {"verify_cell", &verify_cell, 0.02, 5.0, false, "m",
       "sample grid over the hull of planes without support samples"},
      {"verify_max_samples", &verify_max_samples, 10, 1e6, true, "",
       "samples per plane; beyond it they are strided (weights kept)"},
      {"min_support", &min_support, 0.0, 1.0, false, "",
       "verified share of the observed plane area below this: refused"},
      {"ambiguity_area", &ambiguity_area, 0.0, 1000.0, false, "m^2",
       "the runner-up must be contradicted by this much more observed area than the best"},
      {"ambiguity_ratio", &ambiguity_ratio, 0.0, 1.0, false, "", "... and by at least this share of the observed area"},
      {"verify_angle", &verify_angle, 0.001, 0.5, false, "rad",
       "a BIM surface's normal within this of the aligned map normal supports"},
      {"semantic_area", &semantic_area, 0.0, 100.0, false, "m^2",
       "contradiction of a hand-given wall whose opening mask disagrees"},
      {"verify_coarse_samples", &verify_coarse_samples, 1, 1e6, true, "",
       "samples per plane in the first pass over every hypothesis"},
      {"verify_full", &verify_full, 2, 1000, true, "",
       "hypotheses (best by the coarse pass) verified with every sample"},
      {"zone_floor_tolerance", &zone_floor_tolerance, 0.01, 10.0, false, "m",
       "the map floor under the robot within this of a zone region's floor_z is its floor"},
      {"zone_max_base_height", &zone_max_base_height, 0.1, 20.0, false, "m",
       "no floor plane under the robot: its base at most this above floor_z"},
  };
}

namespace {

// The design's data flow (DESIGN.md §4.3), one stage per unit: the planes indexed for their
// correspondences (alignment_scene), the wall-pair hypotheses kept by S and by matched area
// (alignment_hypotheses), each at its heights and refined (alignment_heights), verified and
// ranked (alignment_verify), the verdict or claim (alignment_verdict).
class Aligner {
 public:
  Aligner(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s,
          const AlignmentZone* zone)
      : planes_(planes), site_(site), s_(s), zone_(zone && zone->active() ? zone : nullptr) {}

  Error run(AlignmentResult* out);

 private:
  const std::vector<DetectedPlane>& planes_;
  const SiteMap& site_;
  const AlignmentSettings& s_;
  const AlignmentZone* zone_;  // null: the whole site
};

Error Aligner::run(AlignmentResult* out) {
  using namespace align;
  if (zone_ && !zone_->has_robot)
    return make_error(BIMPROJ_E_STATE, "a work zone is set but not the robot's position (bimproj_alignment_set_robot)");
  AlignmentResult res;
  auto finish = [&](int outcome, std::string why) {
    res.outcome = outcome;
    res.reason = std::move(why);
    *out = std::move(res);
    return Error::ok();
  };
  const Scene scene(planes_, site_, s_);
  const ZonePrior zone(scene, zone_);
  res.metrics.detected = scene.mw.size() + scene.mf.size();
  if (scene.bw.size() < 2) return finish(kInsufficient, "the site map has fewer than two wall surfaces");
  if (scene.mw.size() < 2)
    return finish(kInsufficient, "the map has " + std::to_string(scene.mw.size()) +
                                     " wall plane(s); two non-parallel walls are needed");
  if (scene.mf.empty()) return finish(kInsufficient, "the map has no floor or ceiling plane for the vertical offset");
  const std::vector<double> tz = scene.vertical_offsets();
  if (tz.empty()) return finish(kInsufficient, "no floor/ceiling correspondence between the map and the site map");

  std::vector<PairCandidate> cands = pair_hypotheses(scene, zone, &res.hypotheses);
  if (cands.empty()) return finish(kRefusedLowScore, "no pair of map walls matches a pair of site-map walls");
  std::vector<bool> kept_in;
  const std::vector<Pose> kept = keep_hypotheses(scene, &cands, &kept_in);
  std::vector<Hypothesis> full = hypotheses_at_heights(scene, zone, kept, kept_in, tz);
  verify_and_rank(scene, &full, &res.observed_area);
  Verdict v;
  if (zone_refuses(scene, zone, res.observed_area, &full, &res, &v)) return finish(v.outcome, std::move(v.reason));
  v = verdict(scene, full, res.observed_area, &res);
  return finish(v.outcome, std::move(v.reason));
}

}  // namespace

Error align_planes(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s,
                   AlignmentResult* out, const AlignmentZone* zone) {
  Aligner a(planes, site, s, zone);
  return a.run(out);
}

}  // namespace bimproj
