// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_verdict.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace bimproj::align {

namespace {

std::string fmt(double a) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", a);
  return std::string(b);
}
std::string m2(double a) { return fmt(a) + " m^2"; }

AlignmentHypothesis to_hypothesis(const Hypothesis& f) {
  AlignmentHypothesis h{true, f.pose.iso(), f.eval.score, f.eval.n_geom, f.eval.n_sem};
  h.support = f.ev.support;
  h.conflict = f.ev.conflict;
  return h;
}

// The hypotheses an ambiguous verdict leaves standing: best, runner-up, then any other distinct
// one `still` keeps (the same rule that kept the runner-up).
template <class Still>
void set_contenders(const Scene& scene, const std::vector<Hypothesis>& full, AlignmentResult* res, Still still) {
  res->contenders = {res->best, res->second};
  std::vector<const Pose*> taken{&full.front().pose};
  for (size_t k = 1; k < full.size() && res->contenders.size() < AlignmentResult::kMaxContenders; ++k) {
    if (std::any_of(taken.begin(), taken.end(), [&](const Pose* t) { return !scene.distinct(*t, full[k].pose); }))
      continue;
    taken.push_back(&full[k].pose);
    if (taken.size() > 2 && still(full[k]))
      res->contenders.push_back(to_hypothesis(full[k]));  // [1]: the runner-up, in
  }
}

// verify = 1: refused below min_support, ambiguous unless the evidence rules the runner-up out.
Verdict verified_verdict(const Scene& scene, const std::vector<Hypothesis>& full, double observed_area,
                         AlignmentResult* res) {
  const AlignmentSettings& s = scene.s;
  const Hypothesis& B = full.front();
  const double share = observed_area > 0 ? B.ev.support / observed_area : 0.0;
  if (share < s.min_support)
    return {kRefusedLowScore, "only " + m2(B.ev.support) + " of " + m2(observed_area) +
                                  " observed plane area lies on the site map's surfaces (min_support " +
                                  fmt(s.min_support) + "; a different building?)"};
  // The runner-up is ruled out only by evidence against it: observed surface where the BIM has
  // free space or an opening, more of it than the best leaves unexplained by a margin that grows
  // with the observed area (edge effects and residual misalignment do). Clutter and as-built
  // deviations contradict every hypothesis alike and cancel in the difference. Fewer matches
  // alone is no proof: a sparse map that never saw the door cannot tell a room from its mirror.
  if (res->second.valid) {
    const double excess = res->second.conflict - B.ev.conflict;
    const double need = std::max(s.ambiguity_area, s.ambiguity_ratio * observed_area);
    if (excess < need) {
      // Name the likely cause: the same place on another storey, or a turned/shifted copy.
      const Eigen::Isometry3d& T2 = res->second.T_bim_map;
      const Eigen::Vector3d d = T2.translation() - B.pose.iso().translation();
      const bool storey =
          std::abs(d.z()) > s.distinct_translation && d.head<2>().norm() <= s.distinct_translation &&
          std::abs(wrap(std::atan2(T2.linear()(1, 0), T2.linear()(0, 0)) - B.pose.th)) <= s.distinct_yaw;
      char why[96];
      if (storey)
        std::snprintf(why, sizeof why, "the same place %.2f m %s: identical storeys?", std::abs(d.z()),
                      d.z() > 0 ? "higher" : "lower");
      else std::snprintf(why, sizeof why, "symmetric room, or openings not seen?");
      set_contenders(scene, full, res,
                     [&](const Hypothesis& f) { return f.full_verified && f.ev.conflict - B.ev.conflict < need; });
      return {kAmbiguous, "runner-up (S " + fmt(res->second.score) + " vs " + fmt(B.eval.score) +
                              ") is contradicted by only " + m2(std::max(0.0, excess)) +
                              " more observed area than the best (" + m2(need) + " needed; " + why + ")"};
    }
  }
  return {kAligned, ""};
}

}  // namespace

// Table 1's distance and angle statistics of the matches.
void fill_match_metrics(AlignmentMetrics* out, const std::vector<PlaneMatch>& matches) {
  AlignmentMetrics& M = *out;
  M.matched = matches.size();
  M.ratio = M.detected ? double(M.matched) / double(M.detected) : 0.0;
  for (const PlaneMatch& m : matches) {
    M.dist_mean += m.distance;
    M.dist_rmse += m.distance * m.distance;
    M.dist_max = std::max(M.dist_max, m.distance);
    M.normal_mean += m.angle;
    M.normal_rmse += m.angle * m.angle;
    M.normal_max = std::max(M.normal_max, m.angle);
  }
  if (M.matched) {
    M.dist_mean /= M.matched;
    M.normal_mean /= M.matched;
    M.dist_rmse = std::sqrt(M.dist_rmse / M.matched);
    M.normal_rmse = std::sqrt(M.normal_rmse / M.matched);
  }
}
bool zone_refuses(const Scene& scene, const ZonePrior& zone, double observed_area, std::vector<Hypothesis>* hyps,
                  AlignmentResult* res, Verdict* v) {
  if (!zone.active()) return false;
  const AlignmentSettings& s = scene.s;
  const bool verified = s.verify > 0.5;
  std::vector<Hypothesis>& full = *hyps;
  // The zone is a prior, not a licence: it drops copies of the room elsewhere that explain the
  // map as well as the zone's own, never a place that explains it clearly better. If the best
  // hypothesis is outside the zone by the ambiguity rule's margin, the robot is probably not
  // where the plan assumes: refuse rather than claim the best fit inside.
  std::vector<Hypothesis> in;
  for (Hypothesis& f : full)
    if (f.in_zone) in.push_back(std::move(f));
    else ++res->zone_discarded;
  const Hypothesis* outside = full.front().in_zone ? nullptr : &full.front();
  if (in.empty()) {
    *v = {kRefusedLowScore,
          "every hypothesis (" + std::to_string(res->zone_discarded) +
              ") puts the robot outside the work zone / hint (position or floor): is it in the plan's zone?"};
    return true;
  }
  if (outside) {
    const Hypothesis& zb = in.front();
    bool clearly = false;
    std::string by;
    if (verified) {
      const double need = std::max(s.ambiguity_area, s.ambiguity_ratio * observed_area);
      const double gap = (outside->ev.support - outside->ev.conflict) - (zb.ev.support - zb.ev.conflict);
      clearly = gap >= need;
      by = m2(gap) + " more net observed area";
    } else {
      clearly = outside->eval.score - zb.eval.score >= s.ambiguity_margin;
      by = "S " + fmt(outside->eval.score) + " vs " + fmt(zb.eval.score);
    }
    if (clearly) {
      const Eigen::Vector3d p = outside->pose.iso() * zone.zone()->robot_map;
      char at[96];
      std::snprintf(at, sizeof at, "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.z());
      res->best = to_hypothesis(*outside);
      *v = {kRefusedLowScore, "the map fits the site clearly better (" + by +
                                  ") with the robot outside the work zone, at " + at +
                                  " in bim: is the robot in the plan's zone?"};
      return true;
    }
  }
  full = std::move(in);
  return false;
}

Verdict verdict(const Scene& scene, const std::vector<Hypothesis>& full, double observed_area, AlignmentResult* res) {
  const AlignmentSettings& s = scene.s;
  const bool verified = s.verify > 0.5;
  const Hypothesis& B = full.front();
  res->best = to_hypothesis(B);
  for (size_t k = 1; k < full.size(); ++k)
    if (scene.distinct(full[k].pose, B.pose)) {
      res->second = to_hypothesis(full[k]);
      break;
    }
  res->matches = B.eval.matches;
  fill_match_metrics(&res->metrics, res->matches);
  const double wall_ratio = double(B.eval.walls_matched) / double(scene.mw.size());
  if (B.eval.score < s.min_score)
    return {kRefusedLowScore,
            "best score " + std::to_string(B.eval.score) + " is below min_score " + std::to_string(s.min_score)};
  // Verified runs weigh the match by area (min_support): furniture and fragments are many small
  // walls, so a count of unmatched walls would refuse every furnished room.
  if (!verified && wall_ratio < s.min_match_ratio)
    return {kRefusedLowScore, "only " + std::to_string(B.eval.walls_matched) + " of " +
                                  std::to_string(scene.mw.size()) +
                                  " walls match the site map (a different building?)"};
  if (verified) return verified_verdict(scene, full, observed_area, res);
  // verify = 0 (the paper): ambiguous when the runner-up's S is within ambiguity_margin.
  if (res->second.valid && B.eval.score - res->second.score < s.ambiguity_margin) {
    set_contenders(scene, full, res,
                   [&](const Hypothesis& f) { return B.eval.score - f.eval.score < s.ambiguity_margin; });
    return {kAmbiguous, "runner-up hypothesis scores " + std::to_string(res->second.score) + " against " +
                            std::to_string(B.eval.score) + " (symmetric room?)"};
  }
  return {kAligned, ""};
}

}  // namespace bimproj::align
