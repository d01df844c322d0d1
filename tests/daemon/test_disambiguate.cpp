// SPDX-License-Identifier: Apache-2.0
// Active disambiguation's decisions (daemon/src/disambiguate.cpp): the viewpoint that tells two
// alignment hypotheses apart by their predicted LiDAR ranges, none in a truly symmetric room,
// viewpoints only in seen free space, and the drive / settle / attempt cycle with its limits.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "disambiguate.hpp"

using namespace bimprojd;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Mesh {
  std::vector<double> v;
  std::vector<uint32_t> t;
  void box(double x0, double y0, double z0, double x1, double y1, double z1) {
    const uint32_t b = uint32_t(v.size() / 3);
    for (int k = 0; k < 8; ++k) v.insert(v.end(), {k & 1 ? x1 : x0, k & 2 ? y1 : y0, k & 4 ? z1 : z0});
    const uint32_t f[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                               {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
    for (const auto& q : f) t.insert(t.end(), {b + q[0], b + q[1], b + q[2]});
  }
  bimproj_raycaster* caster() const {
    bimproj_raycaster* rc = nullptr;
    EXPECT_EQ(bimproj_raycaster_new(v.data(), v.size() / 3, t.data(), t.size() / 3, nullptr, &rc), BIMPROJ_OK);
    return rc;
  }
};

// A 10 x 4 x 3 m room (inside x 0..10, y 0..4), walls 0.2 m, floor and ceiling slabs; with
// `pillar` a 0.4 m column near the east end, which breaks its 180-degree symmetry.
Mesh room(bool pillar) {
  Mesh m;
  m.box(-0.2, -0.2, -0.2, 10.2, 4.2, 0);  // floor
  m.box(-0.2, -0.2, 3, 10.2, 4.2, 3.2);   // ceiling
  m.box(-0.2, -0.2, 0, 10.2, 0, 3);       // south
  m.box(-0.2, 4, 0, 10.2, 4.2, 3);        // north
  m.box(-0.2, 0, 0, 0, 4, 3);             // west
  m.box(10, 0, 0, 10.2, 4, 3);            // east
  if (pillar) m.box(9.0, 1.8, 0, 9.4, 2.2, 3);
  return m;
}

void pose(double x, double y, double yaw, double T[16]) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double M[16] = {c, -s, 0, x, s, c, 0, y, 0, 0, 1, 0, 0, 0, 0, 1};
  std::copy(M, M + 16, T);
}

// The truth (map = bim) and its twin turned 180 degrees about the room's centre.
std::vector<AlignHypothesis> twins() {
  std::vector<AlignHypothesis> h(2);
  pose(0, 0, 0, h[0].T_bim_map);
  pose(10, 4, kPi, h[1].T_bim_map);  // (x, y) -> (10 - x, 4 - y)
  h[0].score = h[1].score = 10;
  return h;
}

// The Explorer's view from (5, 2) in the room: 2 m to the side walls, along +x open to the
// pillar (3.95 m), along -x open to the west wall (5 m) only when `west`.
std::array<double, Explorer::kBins> free_from_centre(bool west) {
  std::array<double, Explorer::kBins> r{};
  for (int b = 0; b < Explorer::kBins; ++b) {
    const double a = -kPi + (b + 0.5) * 2 * kPi / Explorer::kBins;
    const double dx = std::cos(a), dy = std::sin(a);
    double d = std::fabs(dy) > 1e-9 ? 2.0 / std::fabs(dy) : 1e9;
    if (dx > 0) d = std::min(d, 3.95 / dx);
    if (dx < 0) d = std::min(d, (west ? 5.0 : 1.0) / -dx);
    r[size_t(b)] = std::min(d, 6.0);
  }
  return r;
}

ExploreLimits limits() {
  ExploreLimits l;
  l.enable = true;
  l.step_m = 1.0;
  l.max_radius_m = 3.0;
  l.clearance_m = 0.5;
  return l;
}

}  // namespace

TEST(Disambiguate, SeparationCountsEvidenceBothWays) {
  // Ray 0: both see the same wall. Ray 1: i sees a wall where j sees through (against j only).
  // Ray 2: both see surfaces a metre apart (against both).
  const double inf = INFINITY;
  std::vector<std::vector<double>> r = {{2.0, 3.0, 1.0}, {2.1, inf, 2.0}};
  EXPECT_NEAR(separation(r, 0.3, nullptr), 1.0 / 3, 1e-12);
  r = {{2.0, 3.0, 2.0}, {2.1, inf, 2.0}};  // evidence against j only: cannot tell them apart
  EXPECT_EQ(separation(r, 0.3, nullptr), 0.0);
  std::array<int, 2> worst{};
  r = {{1.0, 1.0}, {3.0, 3.0}, {1.0, 1.1}};  // three hypotheses: 0 and 2 agree
  EXPECT_EQ(separation(r, 0.3, &worst), 0.0);
  EXPECT_EQ(worst[0], 0);
  EXPECT_EQ(worst[1], 2);
}

TEST(Disambiguate, ChoosesTheViewpointWhereThePillarShows) {
  const Mesh m = room(true);
  bimproj_raycaster* rc = m.caster();
  ASSERT_NE(rc, nullptr);
  DisambiguateLimits dl;
  dl.enable = true;
  dl.max_range_m = 2.8;  // from the centre the pillar (and the twin's) is out of range
  // From where the robot stands the two predict the same.
  std::vector<std::vector<double>> here(2);
  const double p[3] = {5, 2, 1.0};
  const auto fan = ray_fan(2 * kPi / Explorer::kBins, {-0.35, -0.21, -0.07, 0.07, 0.21, 0.35});
  const auto h = twins();
  for (int k = 0; k < 2; ++k)
    ASSERT_EQ(predict_ranges(rc, h[size_t(k)].T_bim_map, p, fan, dl.max_range_m, &here[size_t(k)]), "");
  EXPECT_EQ(separation(here, dl.disagree_m, nullptr), 0.0);
  Viewpoint v;
  std::string why;
  const auto t0 = std::chrono::steady_clock::now();
  // West is seen blocked 1 m out (the twin's pillar would show there just as well: seen from 3 m
  // west the twin puts the robot 1 m from it), so east it must go.
  ASSERT_TRUE(choose_viewpoint(rc, h, free_from_centre(false), 5, 2, 1.0, 5, 2, {{5, 2}}, limits(), dl, &v, &why))
      << why;
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("choose_ms", std::to_string(ms));
  // Towards the pillar (+x), as far as the free space and the radius allow: 1 m from it.
  // (Bins are 5 deg wide and centred off the axis: 3 m out at 2.5 deg.)
  EXPECT_NEAR(v.x, 8.0, 0.01);
  EXPECT_NEAR(v.y, 2.0, 0.15);
  EXPECT_GE(v.separation, dl.min_separation);
  // The viewpoint is inside the seen free space: along its bin, free beyond it by the clearance.
  EXPECT_LE(std::hypot(v.x - 5, v.y - 2) + 0.5, 3.95 + 1e-6);
  bimproj_raycaster_free(rc);
}

TEST(Disambiguate, ATrulySymmetricRoomHasNoDistinguishingViewpoint) {
  const Mesh m = room(false);
  bimproj_raycaster* rc = m.caster();
  ASSERT_NE(rc, nullptr);
  DisambiguateLimits dl;
  dl.enable = true;  // full 12 m range: every wall in view, still nothing to tell
  Viewpoint v;
  std::string why;
  EXPECT_FALSE(choose_viewpoint(rc, twins(), free_from_centre(true), 5, 2, 1.0, 5, 2, {}, limits(), dl, &v, &why));
  EXPECT_NE(why.find("no viewpoint tells the hypotheses apart"), std::string::npos) << why;
  // Identical storeys: the twin is the same room 3.2 m up (a copy of the mesh there).
  Mesh two = room(false);
  const Mesh up = room(false);
  for (size_t i = 0; i < up.v.size(); i += 3) two.v.insert(two.v.end(), {up.v[i], up.v[i + 1], up.v[i + 2] + 3.2});
  const uint32_t off = uint32_t(up.v.size() / 3);
  for (uint32_t i : up.t) two.t.push_back(i + off);
  bimproj_raycaster* rc2 = two.caster();
  std::vector<AlignHypothesis> storeys(2);
  pose(0, 0, 0, storeys[0].T_bim_map);
  pose(0, 0, 0, storeys[1].T_bim_map);
  storeys[1].T_bim_map[11] = 3.2;
  EXPECT_FALSE(choose_viewpoint(rc2, storeys, free_from_centre(true), 5, 2, 1.0, 5, 2, {}, limits(), dl, &v, &why));
  EXPECT_NE(why.find("no viewpoint tells the hypotheses apart"), std::string::npos) << why;
  bimproj_raycaster_free(rc2);
  bimproj_raycaster_free(rc);
}

TEST(Disambiguate, NeverLeavesTheSeenFreeSpace) {
  const Mesh m = room(true);
  bimproj_raycaster* rc = m.caster();
  DisambiguateLimits dl;
  dl.enable = true;
  dl.max_range_m = 2.8;
  Viewpoint v;
  std::string why;
  // Nothing seen (an unknown azimuth is never free): no viewpoint at all.
  std::array<double, Explorer::kBins> none{};
  EXPECT_FALSE(choose_viewpoint(rc, twins(), none, 5, 2, 1.0, 5, 2, {}, limits(), dl, &v, &why));
  EXPECT_NE(why.find("no viewpoint in seen free space"), std::string::npos) << why;
  // Free only across the room (+-y): from there the pillar and its twin stay out of range.
  auto across = free_from_centre(true);
  for (int b = 0; b < Explorer::kBins; ++b) {
    const double a = -kPi + (b + 0.5) * 2 * kPi / Explorer::kBins;
    if (std::fabs(std::cos(a)) > 0.8) across[size_t(b)] = 0.4;
  }
  EXPECT_FALSE(choose_viewpoint(rc, twins(), across, 5, 2, 1.0, 5, 2, {}, limits(), dl, &v, &why)) << v.x << " " << v.y;
  EXPECT_NE(why.find("no viewpoint tells the hypotheses apart"), std::string::npos) << why;
  // A radius of 1.5 m keeps the robot from getting near enough to the pillar either.
  ExploreLimits near = limits();
  near.max_radius_m = 1.5;
  EXPECT_FALSE(choose_viewpoint(rc, twins(), free_from_centre(true), 5, 2, 1.0, 5, 2, {}, near, dl, &v, &why)) << v.x;
  bimproj_raycaster_free(rc);
}

TEST(Disambiguate, DrivesSettlesAttemptsAndGivesUpAtItsLimits) {
  const Mesh m = room(true);
  DisambiguateLimits dl;
  dl.enable = true;
  dl.max_range_m = 2.8;
  dl.max_moves = 2;
  dl.settle_s = 2.0;
  Disambiguator d(dl, limits());
  // No site map yet: it says so when asked to plan.
  double T[16];
  pose(5, 2, 0, T);
  Explorer::Goal g;
  std::string note;
  const auto fr = free_from_centre(false);
  EXPECT_EQ(d.step(0, T, true, fr, true, 5, 2, 1.0, &g, &note), Disambiguator::Action::kNone);  // not ambiguous
  d.on_verdict(true, twins());
  EXPECT_EQ(d.step(0, T, true, fr, true, 5, 2, 1.0, &g, &note), Disambiguator::Action::kGaveUp);
  EXPECT_EQ(note, "no site map");

  Disambiguator e(dl, limits());
  // The ray caster comes from a mesh here, not a site map: inject through the test seam.
  e.set_raycaster_for_test(m.caster());
  e.on_verdict(true, twins());
  // A robot still moving, or a sweep from elsewhere, does not plan yet.
  EXPECT_EQ(e.step(0, T, false, fr, true, 5, 2, 1.0, &g, &note), Disambiguator::Action::kNone);
  EXPECT_EQ(e.step(0, T, true, fr, true, 7, 2, 1.0, &g, &note), Disambiguator::Action::kNone);
  ASSERT_EQ(e.step(1'000'000, T, true, fr, true, 5, 2, 1.0, &g, &note), Disambiguator::Action::kGoal) << note;
  EXPECT_EQ(g.id, "disambiguate-1");
  EXPECT_NEAR(g.x, 8.0, 0.01);
  EXPECT_TRUE(e.driving());
  // An automatic attempt on the way (still ambiguous) does not re-plan.
  e.on_verdict(true, twins());
  EXPECT_TRUE(e.driving());
  // Arrival (standing still at the goal), then settle_s of mapping, then the attempt.
  double G[16];
  pose(g.x, g.y, g.yaw, G);
  EXPECT_EQ(e.step(2'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kNone);
  EXPECT_FALSE(e.driving());
  EXPECT_EQ(e.step(3'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kNone);
  EXPECT_EQ(e.step(4'100'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kAttempt);
  EXPECT_EQ(e.step(4'200'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kNone);  // awaiting
  // Still ambiguous there: from (8, 2) the free space seen is the room's again; the second move.
  e.on_verdict(true, twins());
  Disambiguator::Action a = e.step(5'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note);
  ASSERT_TRUE(a == Disambiguator::Action::kGoal || a == Disambiguator::Action::kGaveUp) << note;
  if (a == Disambiguator::Action::kGoal) {
    // COMMAND stop: no goal while stopped, even with the next one due.
    e.stop();
    EXPECT_FALSE(e.driving());
    EXPECT_EQ(e.step(6'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kNone);
    e.rearm();
    a = e.step(6'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note);
    // max_moves (2) reached: it gives up and says why.
    EXPECT_EQ(a, Disambiguator::Action::kGaveUp);
    EXPECT_NE(note.find("max_moves"), std::string::npos) << note;
  }
  EXPECT_TRUE(e.gave_up());
  EXPECT_EQ(e.step(7'000'000, G, true, fr, true, g.x, g.y, 1.0, &g, &note), Disambiguator::Action::kNone);  // once
  // Where the hypotheses put the robot, named by region.
  pose(6, 2, 0, T);
  const std::string s =
      describe_hypotheses(twins(), T, [](double x, double, double) { return x > 5 ? "east" : "west"; });
  EXPECT_EQ(s,
            "#1 S 10.0: robot at bim (6.00, 2.00, 0.00) yaw 0 deg in 'east'; "
            "#2 S 10.0: robot at bim (4.00, 2.00, 0.00) yaw 180 deg in 'west'");
}

TEST(Disambiguate, AClaimStandsOnlyWhereTheMapCouldShowTheDifference) {
  const Mesh m = room(true);
  bimproj_raycaster* rc = m.caster();
  DisambiguateLimits dl;
  dl.enable = true;
  dl.max_range_m = 2.8;
  const auto h = twins();
  const double robot[2] = {5, 2};
  std::string why;
  // Mapped only from the centre, where both predict the same: a claim of either rests on noise.
  EXPECT_FALSE(claim_told_apart(rc, h[0].T_bim_map, {h[1]}, {{5, 2}}, 1.0, robot, dl, &why));
  EXPECT_EQ(why,
            "no viewpoint mapped from shows where it and the hypothesis with the robot at bim (5.00, 2.00) differ "
            "(on none of the 432 rays from each)");
  EXPECT_FALSE(claim_told_apart(rc, h[1].T_bim_map, {h[0]}, {{5, 2}}, 1.0, robot, dl, &why));
  // Once mapped from 1 m before the pillar, the truth's claim has its evidence, and the twin's too
  // (from there the twin predicts the west wall 2 m off where the truth has the pillar at 1 m).
  EXPECT_TRUE(claim_told_apart(rc, h[0].T_bim_map, {h[1]}, {{5, 2}, {8, 2}}, 1.0, robot, dl, &why)) << why;
  // The same pose refined a little differently is no rival.
  AlignHypothesis same = h[0];
  same.T_bim_map[3] += 0.02;
  EXPECT_TRUE(claim_told_apart(rc, h[0].T_bim_map, {same}, {{5, 2}}, 1.0, robot, dl, &why)) << why;
  bimproj_raycaster_free(rc);
}

// The claim guard (align.claim_guard, on by default) with disambiguation off: after an ambiguous
// attempt, a claim made where the robot stood then rests on the same evidence and is held back,
// however the aligner's margin grew; once the robot has mapped from a place where the claim shows
// against the rival, it stands; a place where they predict alike does not count.
TEST(Disambiguate, TheClaimGuardHoldsAClaimMadeStandingStill) {
  const Mesh m = room(true);
  DisambiguateLimits dl;
  dl.enable = false;  // the guard on its own
  ASSERT_TRUE(dl.guard);
  dl.max_range_m = 2.8;
  Disambiguator d(dl, limits());
  d.set_raycaster_for_test(m.caster());
  const auto h = twins();
  double T[16], at[16];
  pose(5, 2, 0, T);
  std::string why;
  EXPECT_TRUE(d.vet_claim(h[1].T_bim_map, nullptr, T, 1.0, &why)) << why;  // nothing ambiguous yet
  d.on_verdict(true, h, T);
  EXPECT_TRUE(d.holds_ambiguity());
  // Standing still (sway of centimetres): refused, the hypotheses are still known.
  pose(5.03, 2.01, 0.01, at);
  d.observe(at);
  EXPECT_FALSE(d.vet_claim(h[1].T_bim_map, &h[0], at, 1.0, &why));
  EXPECT_NE(why.find("no viewpoint mapped from since the ambiguous attempt"), std::string::npos) << why;
  EXPECT_EQ(d.hypotheses().size(), 2u);
  // 1 m to the north: a new place, but there the twins predict alike (the pillar and the west wall
  // are out of range): no evidence, refused.
  pose(5, 3, 0, at);
  d.observe(at);
  EXPECT_EQ(d.fresh_viewpoints().size(), 1u);
  EXPECT_FALSE(d.vet_claim(h[0].T_bim_map, &h[1], at, 1.0, &why));
  EXPECT_NE(why.find("no viewpoint mapped from shows where"), std::string::npos) << why;
  // 1 m before the pillar: the truth's claim has its evidence there, and stands.
  pose(8, 2, 0, at);
  d.observe(at);
  EXPECT_TRUE(d.vet_claim(h[0].T_bim_map, &h[1], at, 1.0, &why)) << why;
  // Another ambiguous attempt there spends that place too.
  d.on_verdict(true, h, at);
  EXPECT_TRUE(d.fresh_viewpoints().empty());
  EXPECT_FALSE(d.vet_claim(h[0].T_bim_map, &h[1], at, 1.0, &why));
  // An accepted alignment (reset) ends it; with the guard off nothing is held at all.
  d.reset();
  EXPECT_TRUE(d.vet_claim(h[1].T_bim_map, &h[0], at, 1.0, &why));
  DisambiguateLimits off = dl;
  off.guard = false;
  Disambiguator e(off, limits());
  e.set_raycaster_for_test(m.caster());
  e.on_verdict(true, h, T);
  EXPECT_FALSE(e.holds_ambiguity());
  EXPECT_TRUE(e.vet_claim(h[1].T_bim_map, &h[0], T, 1.0, &why));
}
