// SPDX-License-Identifier: Apache-2.0
// The alignment's stage units on their own (perception/alignment_*.hpp): the indexed planes and
// their correspondences (scene), the work-zone prior, the wall-pair hypotheses and what is kept
// of them, the hypotheses at their heights, the verification and the verdict. Map planes are
// the site map's own surfaces placed by a known T_bim_map, so every figure has an exact truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "perception/alignment.hpp"
#include "perception/alignment_heights.hpp"
#include "perception/alignment_hypotheses.hpp"
#include "perception/alignment_scene.hpp"
#include "perception/alignment_verdict.hpp"
#include "perception/alignment_verify.hpp"
#include "perception/alignment_zone.hpp"
#include "perception_synth.hpp"

using namespace bimproj;
using namespace bimproj::align;

namespace {

// One map plane per site-map surface (same order: plane k is surface k), its outer ring as the
// hull, placed in the map by T_map_bim; a wall's opening mask from its holes, as the BIM's.
std::vector<DetectedPlane> planes_of(const SiteMap& site, const Eigen::Isometry3d& T_map_bim) {
  std::vector<DetectedPlane> out;
  for (const Surface& s : site.surfaces()) {
    DetectedPlane p;
    p.normal = T_map_bim.linear() * s.plane.normal;
    Eigen::Vector3d c = Eigen::Vector3d::Zero(), twice_area = Eigen::Vector3d::Zero();
    const size_t n = s.polygon.ring_end(0);
    double zmin = 1e300;
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& v = s.polygon.vertices[k];
      c += v;
      twice_area += v.cross(s.polygon.vertices[(k + 1) % n]);
      zmin = std::min(zmin, v.z());
      p.hull.push_back(T_map_bim * v);
    }
    p.centroid = T_map_bim * (c / double(n));
    p.offset = p.normal.dot(p.centroid);
    p.area = 0.5 * twice_area.norm();
    p.orientation = std::abs(s.plane.normal.z()) > 0.9 ? kPlaneHorizontal : kPlaneVertical;
    p.label = s.label;
    for (size_t r = 1; r < s.polygon.ring_count(); ++r) {
      double hz = 1e300;
      for (size_t k = s.polygon.ring_begin(r); k < s.polygon.ring_end(r); ++k)
        hz = std::min(hz, s.polygon.vertices[k].z());
      p.opening_mask |= opening_bit(hz - zmin <= 0.2 ? kOpeningDoor : kOpeningWindow);
    }
    out.push_back(p);
  }
  return out;
}

Pose pose_of(double x, double y, double z, double yaw) {
  Pose p;
  p.th = yaw;
  p.t = Eigen::Vector3d(x, y, z);
  return p;
}

// The lab room (door in wall 0, window in wall 1) seen from a map frame T_bim_map = truth.
struct Lab {
  SiteMap site;
  synth::RoomSpec room = synth::lab_room();
  Pose truth = pose_of(1251.0, -829.0, 0.2, 0.4);
  std::vector<DetectedPlane> planes;
  AlignmentSettings s;
  Lab() {
    synth::add_room(&site, room);
    planes = planes_of(site, truth.iso().inverse());
  }
};

// The lab room's floor outline as a work-zone region on its floor, the robot at room (3, 2).
AlignmentZone room_zone(const Lab& lab) {
  AlignmentZone z;
  ZoneRegion r;
  r.floor_z = 0;
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {8.0, 0.0}, {8.0, 5.0}, {0.0, 5.0}})
    r.polygon.push_back(synth::to_bim(lab.room, x, y, 0).head<2>());
  z.work.push_back(r);
  z.has_robot = true;
  z.robot_map = lab.truth.iso().inverse() * synth::to_bim(lab.room, 3, 2, 0);
  return z;
}

double pose_error(const Pose& a, const Pose& b) { return std::max(std::abs(wrap(a.th - b.th)), (a.t - b.t).norm()); }

}  // namespace

TEST(AlignmentStages, SceneIndexesThePlanesAndMatchesThemAtTheTruth) {
  Lab lab;
  const Scene sc(lab.planes, lab.site, lab.s);
  ASSERT_EQ(sc.bw.size(), 4u);
  ASSERT_EQ(sc.bf.size(), 2u);
  ASSERT_EQ(sc.mw.size(), 4u);
  ASSERT_EQ(sc.mf.size(), 2u);
  for (size_t k = 1; k < sc.mw.size(); ++k) EXPECT_GE(sc.mw[k - 1].area, sc.mw[k].area);  // largest first
  // The BIM walls' semantics from their holes: a door from the floor in wall 0, a window in wall 1.
  for (const BimWall& w : sc.bw) {
    const uint32_t want = w.idx == 0 ? opening_bit(kOpeningDoor) : w.idx == 1 ? opening_bit(kOpeningWindow) : 0u;
    EXPECT_EQ(w.sem, want) << w.idx;
  }
  // At the truth every plane matches its own surface, exactly and semantically: S = 6 + 0.6 * 6.
  const Eval e = sc.evaluate(lab.truth, true, sc.mw.size(), true);
  EXPECT_EQ(e.n_geom, 6u);
  EXPECT_EQ(e.n_sem, 6u);
  EXPECT_EQ(e.walls_matched, 4u);
  EXPECT_NEAR(e.score, 6 + 0.6 * 6, 1e-12);
  ASSERT_EQ(e.matches.size(), 6u);
  for (const PlaneMatch& m : e.matches) {
    EXPECT_EQ(m.plane_index, m.surface_index);
    EXPECT_LT(m.distance, 1e-6);
    EXPECT_LT(m.angle, 1e-6);
    EXPECT_TRUE(m.semantic);
  }
  // Without z only the walls count, and only the first n_walls of them.
  EXPECT_EQ(sc.evaluate(lab.truth, false, 2, false).n_geom, 2u);
  // Half a metre off along the room's length: the end walls (and the door semantics) no longer match.
  Pose off = lab.truth;
  off.t.head<2>() += 0.5 * Eigen::Vector2d(std::cos(lab.room.yaw), std::sin(lab.room.yaw));
  EXPECT_LT(sc.evaluate(off, true, sc.mw.size(), false).n_geom, 6u);
  // The one vertical offset: floor onto floor, ceiling onto ceiling, both 0.2 m.
  const std::vector<double> tz = sc.vertical_offsets();
  ASSERT_EQ(tz.size(), 1u);
  EXPECT_NEAR(tz[0], 0.2, 1e-9);
  // Refinement pulls a pose 6 cm and 0.6 degrees off back onto the truth.
  Pose p = pose_of(lab.truth.t.x() + 0.05, lab.truth.t.y() - 0.03, 0.23, lab.truth.th + 0.01);
  for (int round = 0; round < 2; ++round)
    sc.refine(&p, sc.evaluate(p, true, sc.mw.size(), true).matches, round == 0 ? 0.0 : lab.s.refine_robust_scale);
  EXPECT_LT(pose_error(p, lab.truth), 1e-6);
  EXPECT_FALSE(sc.distinct(lab.truth, pose_of(1251.1, -829.0, 0.2, 0.41)));
  EXPECT_TRUE(sc.distinct(lab.truth, pose_of(1252.0, -829.0, 0.2, 0.4)));
  EXPECT_TRUE(sc.distinct(lab.truth, pose_of(1251.0, -829.0, 3.2, 0.4)));
}

TEST(AlignmentStages, ZonePriorPutsTheRobotOnItsFloor) {
  Lab lab;
  const Scene sc(lab.planes, lab.site, lab.s);
  const ZonePrior none(sc, nullptr);
  EXPECT_FALSE(none.active());
  EXPECT_TRUE(std::isnan(none.robot_floor_map()));
  EXPECT_TRUE(none.ok(pose_of(1e4, 0, 50, 1)));

  const AlignmentZone z = room_zone(lab);
  const ZonePrior zp(sc, &z);
  ASSERT_TRUE(zp.active());
  EXPECT_NEAR(zp.robot_floor_map(), -0.2, 1e-9);  // the map floor the robot stands on
  EXPECT_TRUE(zp.xy_ok(lab.truth));
  EXPECT_TRUE(zp.ok(lab.truth));
  Pose far = lab.truth;
  far.t.x() += 20;
  EXPECT_FALSE(zp.xy_ok(far));
  EXPECT_FALSE(zp.ok(far));
  Pose upstairs = lab.truth;
  upstairs.t.z() += 3.2;
  EXPECT_TRUE(zp.xy_ok(upstairs));  // the xy test ignores the height ...
  EXPECT_FALSE(zp.ok(upstairs));    // ... the floor test does not
  // A heading hint: the robot's yaw in bim within the tolerance.
  AlignmentZone zy = z;
  zy.has_yaw = true;
  zy.yaw = lab.truth.th + zy.robot_yaw_map + 3.0;
  zy.yaw_tolerance = 0.5;
  const ZonePrior turned(sc, &zy);
  EXPECT_FALSE(turned.xy_ok(lab.truth));
  zy.yaw = lab.truth.th + zy.robot_yaw_map + 0.3;
  const ZonePrior heading(sc, &zy);
  EXPECT_TRUE(heading.xy_ok(lab.truth));
  const std::vector<Eigen::Vector2d> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_TRUE(in_polygon(square, {0.5, 0.5}));
  EXPECT_FALSE(in_polygon(square, {1.5, 0.5}));
}

TEST(AlignmentStages, PairHypothesesHoldTheTruthAndAreKeptByScoreAndByArea) {
  Lab lab;
  const Scene sc(lab.planes, lab.site, lab.s);
  const ZonePrior none(sc, nullptr);
  size_t generated = 0;
  std::vector<PairCandidate> cands = pair_hypotheses(sc, none, &generated);
  ASSERT_FALSE(cands.empty());
  EXPECT_GE(generated, cands.size());
  Pose truth_xy = lab.truth;
  truth_xy.t.z() = 0;  // pair hypotheses carry no height
  auto has_truth = [&](const std::vector<Pose>& ps) {
    return std::any_of(ps.begin(), ps.end(), [&](const Pose& p) { return pose_error(p, truth_xy) < 1e-6; });
  };
  std::vector<Pose> all;
  for (const PairCandidate& c : cands) {
    all.push_back(c.pose);
    EXPECT_TRUE(c.in_zone);
  }
  EXPECT_TRUE(has_truth(all));
  std::vector<bool> kept_in;
  const std::vector<Pose> kept = keep_hypotheses(sc, &cands, &kept_in);
  ASSERT_EQ(kept.size(), kept_in.size());
  EXPECT_TRUE(has_truth(kept));
  for (size_t i = 0; i < kept.size(); ++i)
    for (size_t j = i + 1; j < kept.size(); ++j) EXPECT_TRUE(sc.distinct(kept[i], kept[j])) << i << " " << j;
  for (size_t k = 1; k < cands.size(); ++k) EXPECT_GE(cands[k - 1].score, cands[k].score);  // sorted by S

  // One kept by S, one more by area; a duplicate of a kept one is never kept.
  AlignmentSettings one;
  one.max_hypotheses = 1;
  const Scene sc1(lab.planes, lab.site, one);
  std::vector<PairCandidate> crafted = {
      {pose_of(0, 0, 0, 0), 4.0, 10.0, true},    // B: second by S, largest area
      {pose_of(5, 0, 0, 0), 5.0, 1.0, true},     // A: best by S
      {pose_of(5.1, 0, 0, 0), 4.5, 20.0, true},  // a copy of A (not distinct): dropped though largest
      {pose_of(0, 5, 0, 0), 3.0, 2.0, true},
  };
  std::vector<bool> in1;
  const std::vector<Pose> k1 = keep_hypotheses(sc1, &crafted, &in1);
  ASSERT_EQ(k1.size(), 2u);
  EXPECT_EQ(k1[0].t.x(), 5.0);
  EXPECT_EQ(k1[1].t.x(), 0.0);
  EXPECT_EQ(k1[1].t.y(), 0.0);
  // With a zone each pass keeps as many outside it as inside: the best outside by S is kept
  // beside the best inside, and the area pass adds the largest inside one not yet kept.
  std::vector<PairCandidate> zoned = {{pose_of(0, 0, 0, 0), 5.0, 1.0, false},
                                      {pose_of(5, 0, 0, 0), 4.0, 1.0, true},
                                      {pose_of(0, 5, 0, 0), 3.0, 5.0, true},
                                      {pose_of(5, 5, 0, 0), 2.0, 3.0, true}};
  std::vector<bool> in2;
  const std::vector<Pose> k2 = keep_hypotheses(sc1, &zoned, &in2);
  ASSERT_EQ(k2.size(), 3u);
  EXPECT_EQ(in2, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(k2[1].t.x(), 5.0);
  EXPECT_EQ(k2[2].t.y(), 5.0);
  EXPECT_EQ(k2[2].t.x(), 0.0);
}

TEST(AlignmentStages, HeightsGiveOneRefinedHypothesisPerIdenticalStorey) {
  Lab lab;
  SiteMap stack;  // the lab room and an identical one 3.2 m above it
  for (int level = 0; level < 2; ++level) {
    synth::RoomSpec r = lab.room;
    r.floor_z = 3.2 * level;
    r.prefix = "storey" + std::to_string(level);
    synth::add_room(&stack, r);
  }
  const Scene sc(lab.planes, stack, lab.s);  // planes of the lower room
  const std::vector<double> tz = sc.vertical_offsets();
  ASSERT_EQ(tz.size(), 2u);
  EXPECT_NEAR(tz[0], 0.2, 1e-9);
  EXPECT_NEAR(tz[1], 3.4, 1e-9);
  // A kept pose 3 cm and 0.3 degrees off the truth (no height: the heights stage gives it).
  const std::vector<Pose> kept{pose_of(lab.truth.t.x() + 0.03, lab.truth.t.y(), 0, lab.truth.th + 0.005)};
  const ZonePrior none(sc, nullptr);
  std::vector<Hypothesis> hs = hypotheses_at_heights(sc, none, kept, {true}, tz);
  ASSERT_EQ(hs.size(), 2u);
  std::sort(hs.begin(), hs.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.pose.t.z() < b.pose.t.z(); });
  Pose upper = lab.truth;
  upper.t.z() += 3.2;
  EXPECT_LT(pose_error(hs[0].pose, lab.truth), 1e-6);  // refined onto the truth
  EXPECT_LT(pose_error(hs[1].pose, upper), 1e-6);      // and onto the storey above
  for (const Hypothesis& h : hs) {
    EXPECT_EQ(h.eval.n_geom, 6u);
    EXPECT_TRUE(h.in_zone);
    EXPECT_FALSE(h.full_verified);
  }
  // A zone on the lower storey: only the lower hypothesis is in it.
  const AlignmentZone z = room_zone(lab);
  const ZonePrior zp(sc, &z);
  std::vector<Hypothesis> hz = hypotheses_at_heights(sc, zp, kept, {true}, tz);
  ASSERT_EQ(hz.size(), 2u);
  for (const Hypothesis& h : hz) EXPECT_EQ(h.in_zone, std::abs(h.pose.t.z() - 0.2) < 0.01) << h.pose.t.z();
}

TEST(AlignmentStages, VerificationWeighsWhereTheObservedAreaLands) {
  Lab lab;
  const Scene sc(lab.planes, lab.site, lab.s);
  double planes_area = 0;
  for (const DetectedPlane& p : lab.planes) planes_area += p.area;
  const Verifier V(sc);
  // Hand-given planes are sampled on a verify_cell grid over their hulls.
  EXPECT_NEAR(V.observed_area(), planes_area, 0.05 * planes_area);
  const Evidence at = V.verify(lab.truth, std::numeric_limits<size_t>::max());
  EXPECT_GT(at.support, 0.98 * V.observed_area());
  EXPECT_LT(at.conflict, 0.02 * V.observed_area());
  // The coarse pass weighs its samples up to the plane's whole area.
  const Evidence coarse = V.verify(lab.truth, 8);
  EXPECT_NEAR(coarse.support + coarse.conflict, V.observed_area(), 1e-6 * V.observed_area());
  Pose off = lab.truth;
  off.t.head<2>() += 0.5 * Eigen::Vector2d(std::cos(lab.room.yaw), std::sin(lab.room.yaw));
  const Evidence shifted = V.verify(off, std::numeric_limits<size_t>::max());
  EXPECT_GT(shifted.conflict, 0.1 * V.observed_area());

  // Ranking: verified by net evidence, the truth first; verify = 0 by S alone.
  auto hyp = [&](const Scene& s, const Pose& p) {
    return Hypothesis{p, s.evaluate(p, true, s.mw.size(), true), {}, true};
  };
  std::vector<Hypothesis> hs{hyp(sc, off), hyp(sc, lab.truth)};
  double observed = 0;
  verify_and_rank(sc, &hs, &observed);
  EXPECT_EQ(observed, V.observed_area());
  EXPECT_LT(pose_error(hs[0].pose, lab.truth), 1e-12);
  EXPECT_TRUE(hs[0].full_verified && hs[1].full_verified);  // both among the verify_full strongest
  EXPECT_EQ(hs[0].ev.support, at.support);
  AlignmentSettings plain;
  plain.verify = 0;
  const Scene sp(lab.planes, lab.site, plain);
  std::vector<Hypothesis> hp{hyp(sp, off), hyp(sp, lab.truth)};
  double observed_plain = 0;
  verify_and_rank(sp, &hp, &observed_plain);
  EXPECT_EQ(observed_plain, 0.0);
  EXPECT_LT(pose_error(hp[0].pose, lab.truth), 1e-12);
  EXPECT_EQ(hp[0].ev.support, 0.0);

  // The ring test: inside the outer ring and outside its hole, or within tol of an edge.
  const std::vector<std::vector<Eigen::Vector2d>> rings{{{0, 0}, {4, 0}, {4, 4}, {0, 4}},
                                                        {{1, 1}, {2, 1}, {2, 2}, {1, 2}}};
  EXPECT_TRUE(in_rings(rings, 2, {3, 3}, 0.0));
  EXPECT_FALSE(in_rings(rings, 2, {1.5, 1.5}, 0.0));
  EXPECT_TRUE(in_rings(rings, 1, {1.5, 1.5}, 0.0));  // the outer ring only
  EXPECT_TRUE(in_rings(rings, 2, {1.5, 1.05}, 0.1));
  EXPECT_FALSE(in_rings(rings, 2, {4.2, 2}, 0.1));
}

TEST(AlignmentStages, VerdictClaimsRefusesOrNamesTheContenders) {
  Lab lab;
  const Scene sc(lab.planes, lab.site, lab.s);
  const Eval e = sc.evaluate(lab.truth, true, sc.mw.size(), true);
  Pose twin = lab.truth;
  twin.th = wrap(twin.th + kPi);
  auto run = [&](const Scene& s, double best_support, double twin_conflict, double observed, AlignmentResult* res) {
    const std::vector<Hypothesis> full{{lab.truth, e, {best_support, 1.0}, true, true},
                                       {twin, e, {best_support - 1, twin_conflict}, true, true}};
    res->metrics.detected = s.mw.size() + s.mf.size();
    return verdict(s, full, observed, res);
  };
  AlignmentResult r;
  Verdict v = run(sc, 50, 1.2, 52, &r);  // the twin contradicted by only 0.2 m^2 more
  EXPECT_EQ(v.outcome, kAmbiguous) << v.reason;
  EXPECT_NE(v.reason.find("symmetric room"), std::string::npos) << v.reason;
  ASSERT_EQ(r.contenders.size(), 2u);
  EXPECT_TRUE(r.second.valid);
  r = {};
  v = run(sc, 50, 5.0, 52, &r);  // ruled out by 4 m^2 of contradiction
  EXPECT_EQ(v.outcome, kAligned) << v.reason;
  EXPECT_TRUE(r.best.T_bim_map.isApprox(lab.truth.iso()));
  EXPECT_EQ(r.best.support, 50.0);
  EXPECT_EQ(r.metrics.matched, 6u);
  EXPECT_EQ(r.metrics.ratio, 1.0);
  EXPECT_TRUE(r.contenders.empty());
  r = {};
  v = run(sc, 30, 5.0, 52, &r);  // 30 of 52 m^2 on the BIM: below min_support
  EXPECT_EQ(v.outcome, kRefusedLowScore);
  EXPECT_NE(v.reason.find("min_support"), std::string::npos) << v.reason;
  AlignmentSettings strict;
  strict.min_score = 100;
  const Scene ss(lab.planes, lab.site, strict);
  r = {};
  v = run(ss, 50, 5.0, 52, &r);
  EXPECT_EQ(v.outcome, kRefusedLowScore);
  EXPECT_NE(v.reason.find("below min_score"), std::string::npos) << v.reason;
  AlignmentSettings plain;
  plain.verify = 0;
  const Scene sp(lab.planes, lab.site, plain);
  r = {};
  v = run(sp, 50, 5.0, 0, &r);  // the paper's rule: the same S, whatever the evidence
  EXPECT_EQ(v.outcome, kAmbiguous);
  EXPECT_NE(v.reason.find("runner-up hypothesis scores"), std::string::npos) << v.reason;

  // Table 1's statistics.
  AlignmentMetrics m;
  m.detected = 4;
  fill_match_metrics(&m, {{0, 0, 0.01, 0.1, true}, {1, 1, 0.03, 0.2, false}});
  EXPECT_EQ(m.matched, 2u);
  EXPECT_EQ(m.ratio, 0.5);
  EXPECT_NEAR(m.dist_mean, 0.02, 1e-15);
  EXPECT_NEAR(m.dist_rmse, std::sqrt((0.01 * 0.01 + 0.03 * 0.03) / 2), 1e-15);
  EXPECT_EQ(m.dist_max, 0.03);
  EXPECT_NEAR(m.normal_mean, 0.15, 1e-15);
  EXPECT_EQ(m.normal_max, 0.2);

  // The zone's gate.
  const AlignmentZone z = room_zone(lab);
  const ZonePrior zp(sc, &z);
  const ZonePrior none(sc, nullptr);
  auto gate = [&](const ZonePrior& zone, bool best_in, double twin_support, AlignmentResult* res,
                  std::vector<Hypothesis>* full) {
    *full = {{lab.truth, e, {50, 1}, best_in, true}, {twin, e, {twin_support, 1}, true, true}};
    Verdict gv;
    const bool refused = zone_refuses(sc, zone, 52, full, res, &gv);
    return std::pair{refused, gv};
  };
  std::vector<Hypothesis> full;
  r = {};
  EXPECT_FALSE(gate(none, false, 40, &r, &full).first);  // no zone: nothing dropped
  EXPECT_EQ(full.size(), 2u);
  r = {};
  auto [refused, gv] = gate(zp, false, 40, &r, &full);  // the best outside, 10 m^2 better: refused
  EXPECT_TRUE(refused);
  EXPECT_EQ(gv.outcome, kRefusedLowScore);
  EXPECT_NE(gv.reason.find("outside the work zone"), std::string::npos) << gv.reason;
  EXPECT_TRUE(r.best.T_bim_map.isApprox(lab.truth.iso()));
  EXPECT_EQ(r.zone_discarded, 1u);
  r = {};
  EXPECT_FALSE(gate(zp, false, 49.8, &r, &full).first);  // only 0.2 m^2 better: the zone decides
  ASSERT_EQ(full.size(), 1u);
  EXPECT_EQ(full[0].pose.th, twin.th);
  r = {};
  full = {{lab.truth, e, {50, 1}, false, true}};
  Verdict all_out;
  EXPECT_TRUE(zone_refuses(sc, zp, 52, &full, &r, &all_out));
  EXPECT_NE(all_out.reason.find("every hypothesis (1)"), std::string::npos) << all_out.reason;
}
