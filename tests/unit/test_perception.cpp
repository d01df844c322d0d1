// SPDX-License-Identifier: Apache-2.0
// Perception internals on synthetic data with known truth (fixed seeds): local map,
// plane segmentation, opening classification, BIM-SLAM alignment and their bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "geometry/transform.hpp"
#include "perception/alignment.hpp"
#include "perception/local_map.hpp"
#include "perception/plane_segmentation.hpp"
#include "perception_synth.hpp"

using namespace bimproj;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::vector<DetectedPlane> segment(const std::vector<float>& pts, std::vector<std::vector<uint32_t>>* inl = nullptr) {
  std::vector<DetectedPlane> planes;
  PlaneSegmentationSettings s;
  Error e = segment_planes(pts.data(), nullptr, pts.size() / 3, s, &planes, inl, nullptr);
  EXPECT_FALSE(e) << e.message;
  return planes;
}

// Detected plane closest to a BIM surface (same facing), with its offset and angle errors.
const DetectedPlane* closest(const std::vector<DetectedPlane>& planes, const Surface& s,
                             const Eigen::Isometry3d& T_map_bim, double* dist, double* angle) {
  const Eigen::Vector3d n = T_map_bim.linear() * s.plane.normal;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t k = s.polygon.ring_begin(0); k < s.polygon.ring_end(0); ++k) c += s.polygon.vertices[k];
  c = T_map_bim * (c / double(s.polygon.ring_end(0)));
  const DetectedPlane* best = nullptr;
  double bd = 1e9;
  for (const auto& p : planes) {
    if (p.normal.dot(n) < 0.9) continue;
    const double d = std::abs(n.dot(p.centroid - c));
    if (d < bd) bd = d, best = &p;
  }
  if (best) {
    *dist = bd;
    *angle = std::acos(std::clamp(best->normal.dot(n), -1.0, 1.0));
  }
  return best;
}

AlignmentResult align_room(const SiteMap& site, const SiteMap& scanned, const Eigen::Isometry3d& T_bim_map,
                           uint32_t seed) {
  const auto pts = synth::sample(scanned, T_bim_map.inverse(), 150, 0.02, seed);
  const auto planes = segment(pts);
  AlignmentResult r;
  AlignmentSettings s;
  EXPECT_FALSE(align_planes(planes, site, s, &r));
  return r;
}

}  // namespace

TEST(PlaneSegmentation, RecoversRoomPlanesWithin1cmAndHalfDegree) {
  SiteMap site;
  synth::add_room(&site, synth::lab_room());
  const Eigen::Isometry3d T_map_bim = synth::pose_xyz_yaw(3, -2, 0.1, 1.1) * synth::pose_xyz_yaw(-1250, 830, 0, 0);
  const auto pts = synth::sample(site, T_map_bim, 400, 0.02, 7);
  const auto planes = segment(pts);
  ASSERT_GE(planes.size(), 6u);
  for (const auto& s : site.surfaces()) {
    double d = 0, a = 0;
    const DetectedPlane* p = closest(planes, s, T_map_bim, &d, &a);
    ASSERT_NE(p, nullptr) << s.guid;
    EXPECT_LT(d, 0.01) << s.guid;
    EXPECT_LT(a, 0.5 * kDeg) << s.guid;
    EXPECT_LT(p->rms, 0.04) << s.guid;
    EXPECT_GT(p->num_inliers, 1000u) << s.guid;
    EXPECT_NEAR(p->normal.norm(), 1.0, 1e-9);
    const int want = s.label == BIMPROJ_LABEL_WALL ? BIMPROJ_LABEL_WALL : s.label;
    EXPECT_EQ(p->label, want) << s.guid;
    EXPECT_EQ(p->orientation, s.label == BIMPROJ_LABEL_WALL ? kPlaneVertical : kPlaneHorizontal) << s.guid;
    EXPECT_GE(p->hull.size(), 4u);
    EXPECT_NEAR(p->area, s.area, 0.15 * s.area + 0.5) << s.guid;  // hull covers holes; close to the outline
  }
}

TEST(PlaneSegmentation, CoplanarWallsSplitByADoorAreTwoPlanes) {
  SiteMap site;
  // Two walls on the line y = 0 with a 1 m full-height gap, and a floor.
  synth::add_poly(&site, "wa", BIMPROJ_LABEL_WALL, {{0, 0, 0}, {3, 0, 0}, {3, 0, 2.5}, {0, 0, 2.5}}, {}, {0, 1, 0});
  synth::add_poly(&site, "wb", BIMPROJ_LABEL_WALL, {{4, 0, 0}, {7, 0, 0}, {7, 0, 2.5}, {4, 0, 2.5}}, {}, {0, 1, 0});
  synth::add_poly(&site, "fl", BIMPROJ_LABEL_FLOOR, {{0, 0, 0}, {7, 0, 0}, {7, 4, 0}, {0, 4, 0}}, {}, {0, 0, 1});
  const auto pts = synth::sample(site, Eigen::Isometry3d::Identity(), 400, 0.02, 11);
  const auto planes = segment(pts);
  int walls = 0;
  for (const auto& p : planes) {
    if (p.orientation != kPlaneVertical) continue;
    ++walls;
    EXPECT_NEAR(std::abs(p.offset), 0.0, 0.01);
    EXPECT_GT(p.normal.y(), 0.999);
    const double cx = p.centroid.x();
    EXPECT_TRUE(std::abs(cx - 1.5) < 0.1 || std::abs(cx - 5.5) < 0.1) << cx;
  }
  EXPECT_EQ(walls, 2);
}

TEST(PlaneSegmentation, DoorAndWindowClassified) {
  SiteMap site;
  synth::add_room(&site, synth::lab_room());
  const Eigen::Isometry3d T_map_bim = synth::pose_xyz_yaw(0, 0, 0, -0.3) * synth::pose_xyz_yaw(-1250, 830, 0, 0);
  const auto pts = synth::sample(site, T_map_bim, 400, 0.02, 5);
  const auto planes = segment(pts);
  for (int w = 0; w < 4; ++w) {
    const Surface& s = site.surfaces()[w];
    double d, a;
    const DetectedPlane* p = closest(planes, s, T_map_bim, &d, &a);
    ASSERT_NE(p, nullptr);
    if (w == 0) {
      ASSERT_EQ(p->opening_mask, opening_bit(kOpeningDoor)) << "door wall";
      ASSERT_EQ(p->openings.size(), 1u);
      EXPECT_NEAR(p->openings[0].width, 0.9, 0.25);
      EXPECT_NEAR(p->openings[0].height, 2.1, 0.25);
      EXPECT_LT(p->openings[0].sill, 0.2);
    } else if (w == 1) {
      ASSERT_EQ(p->opening_mask, opening_bit(kOpeningWindow)) << "window wall";
      ASSERT_EQ(p->openings.size(), 1u);
      EXPECT_NEAR(p->openings[0].width, 1.2, 0.25);
      EXPECT_NEAR(p->openings[0].height, 1.1, 0.25);
      EXPECT_NEAR(p->openings[0].sill, 0.9, 0.15);
    } else {
      EXPECT_EQ(p->opening_mask, 0u) << "solid wall " << w;
    }
  }
}

TEST(PlaneSegmentation, BadInput) {
  std::vector<DetectedPlane> planes;
  PlaneSegmentationSettings s;
  EXPECT_EQ(segment_planes(nullptr, nullptr, 0, s, &planes, nullptr, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> all_nan(300, nan);
  EXPECT_EQ(segment_planes(all_nan.data(), nullptr, 100, s, &planes, nullptr, nullptr).status, BIMPROJ_E_NOT_FINITE);
  // Scattered points: no plane, not an error.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5, 5);
  std::vector<float> cloud(3000);
  for (auto& v : cloud) v = u(rng);
  EXPECT_FALSE(segment_planes(cloud.data(), nullptr, 1000, s, &planes, nullptr, nullptr));
  EXPECT_TRUE(planes.empty());
}

TEST(Alignment, RecoversTruthFromRandomStarts) {
  SiteMap site;
  synth::add_room(&site, synth::lab_room());
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> yaw(-3.14159, 3.14159), off(-20, 20), dz(-1, 1);
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1250 + off(rng), -830 + off(rng), dz(rng), yaw(rng));
    const AlignmentResult r = align_room(site, site, T_bim_map, 100 + trial);
    ASSERT_EQ(r.outcome, kAligned) << trial << ": " << r.reason;
    double ang, dist;
    transform_distance(r.best.T_bim_map, T_bim_map, &ang, &dist);
    EXPECT_LT(dist, 0.05) << trial;
    EXPECT_LT(ang, 0.5 * kDeg) << trial;
    EXPECT_GE(r.metrics.matched, 6u);
    EXPECT_DOUBLE_EQ(r.metrics.ratio, double(r.metrics.matched) / double(r.metrics.detected));
    EXPECT_LT(r.metrics.dist_mean, 0.03);
    EXPECT_LT(r.metrics.normal_max, 1.0 * kDeg);
    ASSERT_TRUE(r.second.valid);
    EXPECT_LE(r.second.score, r.best.score - 1.0);
    // S = N_geom + 0.6 N_sem (eq. 5)
    EXPECT_NEAR(r.best.score, r.best.n_geom + 0.6 * r.best.n_sem, 1e-9);
  }
}

TEST(Alignment, SymmetricRoomIsAmbiguous) {
  SiteMap site;
  synth::RoomSpec r;
  r.origin = {40, 12};
  r.yaw = 0.7;
  synth::add_room(&site, r);
  const AlignmentResult res = align_room(site, site, synth::pose_xyz_yaw(35, 20, 0.3, -2.0), 9);
  EXPECT_EQ(res.outcome, kAmbiguous) << res.reason;
  ASSERT_TRUE(res.second.valid);
  EXPECT_NEAR(res.best.score, res.second.score, 1e-9);
}

// Three identical rooms stacked 3.2 m apart; the robot maps the middle one. Every storey
// explains the scan alike: the aligner must say so (the same place higher/lower), never pick one.
TEST(Alignment, IdenticalStackedStoreysAreAmbiguous) {
  SiteMap site;
  for (int level = 0; level < 3; ++level) {
    synth::RoomSpec r = synth::lab_room();
    r.floor_z = 3.2 * level;
    r.prefix = "storey" + std::to_string(level);
    synth::add_room(&site, r);
  }
  synth::RoomSpec mid = synth::lab_room();
  mid.floor_z = 3.2;
  SiteMap seen;
  synth::add_room(&seen, mid);
  const Eigen::Isometry3d T_true = synth::pose_xyz_yaw(1252, -828, 3.2 + 0.4, 0.9);
  const double T_bim_map_mid_z = T_true.translation().z();
  const AlignmentResult res = align_room(site, seen, T_true, 21);
  EXPECT_EQ(res.outcome, kAmbiguous) << res.reason;
  ASSERT_TRUE(res.second.valid);
  EXPECT_NEAR(std::abs(res.second.T_bim_map.translation().z() - res.best.T_bim_map.translation().z()), 3.2, 0.05);
  EXPECT_NE(res.reason.find("identical storeys?"), std::string::npos) << res.reason;
  // Every storey stays a contender (active disambiguation must tell all three apart), best first.
  ASSERT_EQ(res.contenders.size(), 3u);
  EXPECT_TRUE(res.contenders[0].T_bim_map.isApprox(res.best.T_bim_map));
  EXPECT_TRUE(res.contenders[1].T_bim_map.isApprox(res.second.T_bim_map));
  std::vector<double> z;
  for (const auto& c : res.contenders) z.push_back(c.T_bim_map.translation().z() - T_bim_map_mid_z);
  std::sort(z.begin(), z.end());
  EXPECT_NEAR(z[0], -3.2, 0.05);
  EXPECT_NEAR(z[1], 0.0, 0.05);
  EXPECT_NEAR(z[2], 3.2, 0.05);
}

// The same stack, but the other storeys have a door where the mapped one has a wall: the wall's
// points contradict them, and the right storey is claimed.
TEST(Alignment, StoreysThatDifferAreResolvedByTheEvidence) {
  SiteMap site;
  for (int level = 0; level < 3; ++level) {
    synth::RoomSpec r = synth::lab_room();
    r.floor_z = 3.2 * level;
    r.prefix = "storey" + std::to_string(level);
    if (level != 1) r.holes = {{0, {2.0, 1.0, 0.0, 2.1}}};
    synth::add_room(&site, r);
  }
  synth::RoomSpec mid = synth::lab_room();
  mid.floor_z = 3.2;
  SiteMap seen;
  synth::add_room(&seen, mid);
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1252, -828, 3.2 + 0.4, 0.9);
  const AlignmentResult res = align_room(site, seen, T_bim_map, 22);
  ASSERT_EQ(res.outcome, kAligned) << res.reason;
  double ang, dist;
  transform_distance(res.best.T_bim_map, T_bim_map, &ang, &dist);
  EXPECT_LT(dist, 0.05);
}

// ----------------------------------------------------------------- work zone (DESIGN.md §4.3) ---

namespace {

// The room's footprint in bim, grown by `margin` (an axis-aligned rectangle in room coordinates).
ZoneRegion room_region(const synth::RoomSpec& r, double margin, bool any_floor = false) {
  ZoneRegion z;
  z.floor_z = r.floor_z;
  z.any_floor = any_floor;
  for (const auto& [x, y] : {std::pair{-margin, -margin},
                             {r.length + margin, -margin},
                             {r.length + margin, r.width + margin},
                             {-margin, r.width + margin}})
    z.polygon.push_back(synth::to_bim(r, x, y, 0).head<2>());
  return z;
}

// The robot stands at room coordinates (x, y), its base 0.4 m above the floor, heading `yaw`
// in bim; returned in the map frame of T_bim_map.
void place_robot(const synth::RoomSpec& r, double x, double y, double yaw, const Eigen::Isometry3d& T_bim_map,
                 AlignmentZone* z) {
  z->has_robot = true;
  z->robot_map = T_bim_map.inverse() * synth::to_bim(r, x, y, 0.4);
  const Eigen::Matrix3d R = T_bim_map.linear();
  z->robot_yaw_map = yaw - std::atan2(R(1, 0), R(0, 0));
}

AlignmentResult align_in_zone(const SiteMap& site, const SiteMap& scanned, const Eigen::Isometry3d& T_bim_map,
                              uint32_t seed, const AlignmentZone& zone, Error* err = nullptr) {
  const auto pts = synth::sample(scanned, T_bim_map.inverse(), 150, 0.02, seed);
  const auto planes = segment(pts);
  AlignmentResult r;
  AlignmentSettings s;
  const Error e = align_planes(planes, site, s, &r, &zone);
  if (err) *err = e;
  else EXPECT_FALSE(e) << e.message;
  return r;
}

struct Stack {
  SiteMap site, seen;
  std::vector<synth::RoomSpec> rooms;
};
Stack identical_stack() {
  Stack st;
  for (int level = 0; level < 3; ++level) {
    synth::RoomSpec r = synth::lab_room();
    r.floor_z = 3.2 * level;
    r.prefix = "storey" + std::to_string(level);
    synth::add_room(&st.site, r);
    st.rooms.push_back(r);
  }
  synth::add_room(&st.seen, st.rooms[1]);
  return st;
}

}  // namespace

// The stack that is ambiguous over the whole site (IdenticalStackedStoreysAreAmbiguous) is
// served with the plan's zone on the middle storey: the other storeys' hypotheses are dropped.
TEST(AlignmentZone, ZoneOnOneStoreyResolvesIdenticalStoreys) {
  const Stack st = identical_stack();
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1252, -828, 3.2 + 0.4, 0.9);
  AlignmentZone zone;
  zone.work.push_back(room_region(st.rooms[1], 1.0));
  place_robot(st.rooms[1], 3.0, 2.0, 0.2, T_bim_map, &zone);
  const AlignmentResult res = align_in_zone(st.site, st.seen, T_bim_map, 21, zone);
  ASSERT_EQ(res.outcome, kAligned) << res.reason;
  double ang, dist;
  transform_distance(res.best.T_bim_map, T_bim_map, &ang, &dist);
  EXPECT_LT(dist, 0.05);
  EXPECT_LT(ang, 0.5 * kDeg);
  EXPECT_GT(res.zone_discarded, 0u);
  // No runner-up on another storey survived the zone.
  if (res.second.valid) EXPECT_LT(std::abs(res.second.T_bim_map.translation().z() - T_bim_map.translation().z()), 0.5);
}

// A zone on the wrong storey never makes the aligner claim that storey: the storey the robot is
// really on explains the map clearly better (the zone's storey has a door where the map has
// wall), so the attempt is refused as "robot outside the zone" instead of taking the best inside.
TEST(AlignmentZone, ZoneOnAnotherStoreyIsNeverClaimed) {
  Stack st;
  // Only storeys 0 and 1 in the site map, each with a door the other lacks, so that neither
  // fits the other; the robot maps storey 1, the zone says storey 0.
  for (int level = 0; level < 2; ++level) {
    synth::RoomSpec r = synth::lab_room();
    r.floor_z = 3.2 * level;
    r.prefix = "storey" + std::to_string(level);
    if (level == 0) r.holes.push_back({2, {2.0, 1.0, 0.0, 2.1}});
    synth::add_room(&st.site, r);
    st.rooms.push_back(r);
  }
  synth::add_room(&st.seen, st.rooms[1]);
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1252, -828, 3.2 + 0.4, 0.9);
  AlignmentZone zone;
  zone.work.push_back(room_region(st.rooms[0], 1.0));
  place_robot(st.rooms[1], 3.0, 2.0, 0.2, T_bim_map, &zone);
  const AlignmentResult res = align_in_zone(st.site, st.seen, T_bim_map, 23, zone);
  EXPECT_EQ(res.outcome, kRefusedLowScore) << res.reason;
  EXPECT_NE(res.reason.find("clearly better"), std::string::npos) << res.reason;
  EXPECT_NE(res.reason.find("outside the work zone"), std::string::npos) << res.reason;
  // The best hypothesis it reports is the fit outside the zone (where the robot really is), not a claim.
  ASSERT_TRUE(res.best.valid);
  EXPECT_LT(std::abs(res.best.T_bim_map.translation().z() - T_bim_map.translation().z()), 0.05);
}

// A zone that holds the robot xy on no storey refuses with a reason naming the zone.
TEST(AlignmentZone, RobotOutsideTheZoneIsRefused) {
  const Stack st = identical_stack();
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1252, -828, 3.2 + 0.4, 0.9);
  AlignmentZone zone;
  synth::RoomSpec far = st.rooms[1];
  far.origin += Eigen::Vector2d(50, 0);
  zone.work.push_back(room_region(far, 1.0));
  place_robot(st.rooms[1], 3.0, 2.0, 0.2, T_bim_map, &zone);
  const AlignmentResult res = align_in_zone(st.site, st.seen, T_bim_map, 21, zone);
  EXPECT_EQ(res.outcome, kRefusedLowScore) << res.reason;
  EXPECT_NE(res.reason.find("outside the work zone"), std::string::npos) << res.reason;
}

// A symmetric room (its 180-degree twin explains the scan alike) with the robot off centre:
// a hint of where it stands, or of its heading, removes the twin.
TEST(AlignmentZone, HintResolvesASymmetricRoom) {
  SiteMap site;
  synth::RoomSpec r;
  r.origin = {40, 12};
  r.yaw = 0.7;
  synth::add_room(&site, r);
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(35, 20, 0.3, -2.0);
  {
    AlignmentZone zone;  // the whole room: both twins put the robot in it
    zone.work.push_back(room_region(r, 0.5));
    place_robot(r, 2.0, 1.5, 0.0, T_bim_map, &zone);
    EXPECT_EQ(align_in_zone(site, site, T_bim_map, 9, zone).outcome, kAmbiguous);
  }
  {
    AlignmentZone zone;  // --near x,y --radius 1.5: the twin puts the robot 4.7 m away
    zone.work.push_back(room_region(r, 0.5));
    ZoneRegion disc;
    disc.any_floor = true;
    const Eigen::Vector3d c = synth::to_bim(r, 2.0, 1.5, 0);
    for (int k = 0; k < 16; ++k)
      disc.polygon.emplace_back(c.x() + 1.5 * std::cos(k * M_PI / 8), c.y() + 1.5 * std::sin(k * M_PI / 8));
    zone.hint.push_back(disc);
    place_robot(r, 2.0, 1.5, 0.0, T_bim_map, &zone);
    const AlignmentResult res = align_in_zone(site, site, T_bim_map, 9, zone);
    ASSERT_EQ(res.outcome, kAligned) << res.reason;
    double ang, dist;
    transform_distance(res.best.T_bim_map, T_bim_map, &ang, &dist);
    EXPECT_LT(dist, 0.05);
  }
  {
    AlignmentZone zone;  // --near x,y,yaw: heading alone, the twin is turned by 180 degrees
    zone.has_yaw = true;
    zone.yaw = 0.3;
    zone.yaw_tolerance = 0.5;
    place_robot(r, 4.0, 2.5, 0.3, T_bim_map, &zone);  // at the centre: only the heading tells
    const AlignmentResult res = align_in_zone(site, site, T_bim_map, 9, zone);
    ASSERT_EQ(res.outcome, kAligned) << res.reason;
    double ang, dist;
    transform_distance(res.best.T_bim_map, T_bim_map, &ang, &dist);
    EXPECT_LT(ang, 0.5 * kDeg);
  }
}

TEST(AlignmentZone, ZoneWithoutRobotIsAnError) {
  const Stack st = identical_stack();
  AlignmentZone zone;
  zone.work.push_back(room_region(st.rooms[1], 1.0));
  Error e;
  align_in_zone(st.site, st.seen, synth::pose_xyz_yaw(1252, -828, 3.6, 0.9), 21, zone, &e);
  EXPECT_EQ(e.status, BIMPROJ_E_STATE);
}

// A plane given by hand: the rectangle centre +- hu along `u`, z0..z1 (vertical) or +- hv along
// `v` (horizontal), in the bim frame, placed in the map by T_map_bim.
DetectedPlane hand_plane(const Eigen::Isometry3d& T_map_bim, const Eigen::Vector3d& c, const Eigen::Vector3d& n,
                         const Eigen::Vector3d& u, double hu, const Eigen::Vector3d& v, double hv, int label) {
  DetectedPlane p;
  p.normal = T_map_bim.linear() * n;
  p.centroid = T_map_bim * c;
  p.offset = p.normal.dot(p.centroid);
  for (const auto& [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
    p.hull.push_back(T_map_bim * (c + a * hu * u + b * hv * v));
  p.area = 4 * hu * hv;
  p.orientation = std::abs(n.z()) > 0.9 ? kPlaneHorizontal : kPlaneVertical;
  p.label = label;
  return p;
}

// Issue 12, the mirrored house at a 3 m LiDAR: the true pose explained the most observed area but
// ranked 33rd-48th by S among turned and mirrored copies, below the max_hypotheses cut, so the
// evidence never weighed it. In small: the map holds two large walls and the floor of a 10 x 4 m
// room (door in its south wall) and the four faces of a cabinet the BIM does not have; two copies
// of those faces stand elsewhere in the BIM (decoys). Each decoy matches four planes, in four
// turns (S 6.4), the truth three (S 4.8): with max_hypotheses 2 the S ranking alone keeps only
// decoys, whose evidence covers 2.56 of 60.24 m^2 observed, and the attempt is refused (measured
// before the fix) though the truth is plain.
TEST(Alignment, TruePoseKeptByAreaWhenCopiesOutscoreItByS) {
  SiteMap site;
  synth::RoomSpec room;
  room.length = 10, room.width = 4, room.height = 2.8;
  room.holes = {{0, {2.0, 1.0, 0.0, 2.1}}};  // door in the south wall: the 180-degree twin is contradicted
  synth::add_room(&site, room);
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  struct Face {
    Eigen::Vector3d c, n, u;
  };
  const Face faces[4] = {
      {{4.6, 2.0, 0.4}, -X, Y}, {{5.4, 2.0, 0.4}, X, Y}, {{5.0, 1.6, 0.4}, -Y, X}, {{5.0, 2.4, 0.4}, Y, X}};
  const Eigen::Isometry3d decoy[2] = {synth::pose_xyz_yaw(40, 10, 0, 1.0), synth::pose_xyz_yaw(-30, 25, 0, -2.0)};
  for (int d = 0; d < 2; ++d)
    for (int k = 0; k < 4; ++k) {
      const Face& f = faces[k];
      std::vector<Eigen::Vector3d> q;
      for (const auto& [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
        q.push_back(decoy[d] * (f.c + a * 0.4 * f.u + b * 0.4 * Z));
      synth::add_poly(&site, "decoy" + std::to_string(d) + "-" + std::to_string(k), BIMPROJ_LABEL_WALL, q, {},
                      decoy[d].linear() * f.n);
    }
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(3, -2, 0.1, 0.4);
  const Eigen::Isometry3d T_map_bim = T_bim_map.inverse();
  std::vector<DetectedPlane> planes = {
      hand_plane(T_map_bim, {5.0, 4.0, 1.35}, -Y, X, 4.7, Z, 1.25, BIMPROJ_LABEL_WALL),   // north
      hand_plane(T_map_bim, {10.0, 2.0, 1.35}, -X, Y, 1.7, Z, 1.25, BIMPROJ_LABEL_WALL),  // east
      hand_plane(T_map_bim, {5.0, 2.0, 0.0}, Z, X, 4.5, Y, 1.5, BIMPROJ_LABEL_FLOOR),
  };
  for (const Face& f : faces) planes.push_back(hand_plane(T_map_bim, f.c, f.n, f.u, 0.4, Z, 0.4, BIMPROJ_LABEL_WALL));
  AlignmentSettings s;
  s.max_hypotheses = 2;
  AlignmentResult r;
  ASSERT_FALSE(align_planes(planes, site, s, &r));
  ASSERT_EQ(r.outcome, kAligned) << r.reason;
  double ang, dist;
  transform_distance(r.best.T_bim_map, T_bim_map, &ang, &dist);
  EXPECT_LT(dist, 0.01);
  EXPECT_LT(ang, 0.1 * kDeg);
  // S of the truth: north, east and floor, each geometric and semantic (a decoy's: four walls, 6.4).
  EXPECT_NEAR(r.best.score, 3 + 0.6 * 3, 1e-9);
  EXPECT_GT(r.best.support, 0.9 * r.observed_area);
}

TEST(Alignment, DifferentBuildingIsRefused) {
  SiteMap site, other;
  synth::add_room(&site, synth::lab_room());
  synth::RoomSpec b;
  b.length = 5.5;
  b.width = 3.6;
  b.height = 2.8;
  b.holes = {{2, {0.5, 1.0, 0.0, 2.1}}};
  synth::add_room(&other, b);
  const AlignmentResult res = align_room(site, other, synth::pose_xyz_yaw(3, 4, 0, 0.5), 13);
  EXPECT_EQ(res.outcome, kRefusedLowScore) << res.reason;
}

TEST(Alignment, OneWallIsInsufficient) {
  SiteMap site, one;
  synth::add_room(&site, synth::lab_room());
  synth::add_poly(&one, "w", BIMPROJ_LABEL_WALL, {{0, 0, 0}, {6, 0, 0}, {6, 0, 2.8}, {0, 0, 2.8}}, {}, {0, 1, 0});
  synth::add_poly(&one, "f", BIMPROJ_LABEL_FLOOR, {{0, 0, 0}, {6, 0, 0}, {6, 4, 0}, {0, 4, 0}}, {}, {0, 0, 1});
  const AlignmentResult res = align_room(site, one, Eigen::Isometry3d::Identity(), 17);
  EXPECT_EQ(res.outcome, kInsufficient) << res.reason;
  // And no planes at all.
  AlignmentResult r2;
  AlignmentSettings s;
  EXPECT_FALSE(align_planes({}, site, s, &r2));
  EXPECT_EQ(r2.outcome, kInsufficient);
}

// ------------------------------------------------------------------------- local map

namespace {
// Points of a wall x = 5 (map) seen by a lidar at base pose x(t) = v t (identity extrinsics).
std::vector<float> wall_sweep(double v, std::vector<float>* times) {
  std::vector<float> pts;
  times->clear();
  for (int i = 0; i < 2000; ++i) {
    const double t = 0.1 * i / 2000.0;
    const double y = -2 + 4.0 * (i % 50) / 50.0, z = 0.2 + 2.0 * (i / 50) / 40.0;
    pts.insert(pts.end(), {float(5.0 - v * t), float(y), float(z)});
    times->push_back(float(t));
  }
  return pts;
}
}  // namespace

TEST(LocalMap, DeskewsWithPerPointTimes) {
  for (bool deskew : {true, false}) {
    LocalMap m;
    m.settings.voxel_size = 0.01;
    for (int k = 0; k <= 2; ++k) ASSERT_FALSE(m.add_odometry(k * 100000, synth::pose_xyz_yaw(2.0 * 0.1 * k, 0, 0, 0)));
    std::vector<float> t;
    const auto pts = wall_sweep(2.0, &t);
    ASSERT_FALSE(m.add_scan(0, pts.data(), t.size(), deskew ? t.data() : nullptr));
    double xmin = 1e9, xmax = -1e9;
    for (size_t i = 0; i < m.size(); ++i)
      xmin = std::min<double>(xmin, m.points()[3 * i]), xmax = std::max<double>(xmax, m.points()[3 * i]);
    if (deskew) {
      EXPECT_NEAR(xmin, 5.0, 0.012);
      EXPECT_NEAR(xmax, 5.0, 0.012);
    } else {
      EXPECT_GT(xmax - xmin, 0.15);  // the 0.2 m the robot moved during the sweep
    }
  }
}

TEST(LocalMap, BadInputGivesClearStatusAndChangesNothing) {
  LocalMap m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ASSERT_FALSE(m.add_odometry(0, Eigen::Isometry3d::Identity()));
  EXPECT_EQ(m.add_scan(0, nullptr, 0, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  std::vector<float> all_nan(30, nan);
  EXPECT_EQ(m.add_scan(0, all_nan.data(), 10, nullptr).status, BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(m.stats().points_non_finite, 10u);
  EXPECT_EQ(m.size(), 0u);
  // Some NaN: dropped and counted, the rest goes in.
  std::vector<float> mixed = {1, 0, 0, nan, 0, 0, 0, 2, 0, 0, 0, INFINITY};
  EXPECT_FALSE(m.add_scan(0, mixed.data(), 4, nullptr));
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(m.stats().points_non_finite, 12u);
  // Odometry: time going backwards, and a 5 m jump in 0.1 s.
  EXPECT_EQ(m.add_odometry(0, Eigen::Isometry3d::Identity()).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(m.add_odometry(100000, synth::pose_xyz_yaw(5, 0, 0, 0)).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(m.stats().odometry_rejected, 2u);
  // A scan in the hole the jump left cannot be placed.
  std::vector<float> p = {1, 1, 1};
  EXPECT_EQ(m.add_scan(100000, p.data(), 1, nullptr).status, BIMPROJ_E_STATE);
  EXPECT_EQ(m.size(), 2u);
  // Out-of-range time offsets.
  std::vector<float> far_t = {5.0f};
  EXPECT_EQ(m.add_scan(0, p.data(), 1, far_t.data()).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(m.stats().scans_rejected, 4u);
}

TEST(LocalMap, MemoryCapAndRadiusAreEnforced) {
  LocalMap m;
  m.settings.voxel_size = 0.1;
  m.settings.max_points = 1000;
  m.settings.keep_radius = 10;
  m.settings.max_range = 100;
  ASSERT_FALSE(m.add_odometry(0, Eigen::Isometry3d::Identity()));
  std::vector<float> pts;
  for (int i = 0; i < 3000; ++i) pts.insert(pts.end(), {0.5f + 0.1f * (i % 60), 0.1f * (i / 60), 1.0f});
  ASSERT_FALSE(m.add_scan(0, pts.data(), 3000, nullptr));
  EXPECT_LE(m.size(), 1000u);
  EXPECT_GT(m.stats().points_dropped_cap, 0u);
  std::vector<float> far = {50, 0, 0, 2, 0, 0};
  ASSERT_FALSE(m.add_scan(0, far.data(), 2, nullptr));
  for (size_t i = 0; i < m.size(); ++i) EXPECT_LT(std::hypot(m.points()[3 * i], m.points()[3 * i + 1]), 10.5);
  EXPECT_GT(m.stats().points_dropped_radius, 0u);
}

TEST(LocalMap, ScanToMapIcpRemovesOdometryOffset) {
  SiteMap site;
  synth::add_room(&site, synth::lab_room({0, 0}, 0.0));
  const auto room = synth::sample(site, Eigen::Isometry3d::Identity(), 100, 0.005, 21);
  LocalMap m;
  m.settings.icp_enable = 1;
  m.settings.icp_min_map_points = 1000;
  // Lidar at (4, 2.5, 1) in the room; scans given in the lidar frame.
  auto to_lidar = [&](const Eigen::Isometry3d& T_map_lidar) {
    std::vector<float> out;
    for (size_t i = 0; i < room.size(); i += 3) {
      const Eigen::Vector3d p = T_map_lidar.inverse() * Eigen::Vector3d(room[i], room[i + 1], room[i + 2]);
      out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
    return out;
  };
  const Eigen::Isometry3d truth = synth::pose_xyz_yaw(4, 2.5, 1, 0);
  ASSERT_FALSE(m.add_odometry(0, truth));
  auto s1 = to_lidar(truth);
  ASSERT_FALSE(m.add_scan(0, s1.data(), s1.size() / 3, nullptr));
  // Odometry drifted 8 cm / 1 degree by the second scan, which was taken from the true pose.
  const Eigen::Isometry3d drifted = synth::pose_xyz_yaw(4.08, 2.45, 1, 1.0 * kDeg);
  ASSERT_FALSE(m.add_odometry(1000000, drifted));
  ASSERT_FALSE(m.add_scan(1000000, s1.data(), s1.size() / 3, nullptr));
  EXPECT_EQ(m.stats().icp_applied, 1u);
  double ang, dist;
  transform_distance(m.latest_T_map_base(), truth, &ang, &dist);
  EXPECT_LT(dist, 0.02);
  EXPECT_LT(ang, 0.3 * kDeg);
}

TEST(Perception, LocalMapToAlignmentEndToEnd) {
  SiteMap site;
  synth::add_room(&site, synth::lab_room());
  const Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(1262, -841, 0.05, 2.2);
  const auto pts_map = synth::sample(site, T_bim_map.inverse(), 300, 0.02, 31);
  // Three sweeps from three base poses; sensor 0.5 m above the base.
  LocalMap m;
  Eigen::Isometry3d T_base_lidar = synth::pose_xyz_yaw(0, 0, 0.5, 0);
  m.set_T_base_lidar(T_base_lidar);
  const Eigen::Vector3d room_c = T_bim_map.inverse() * synth::to_bim(synth::lab_room(), 4, 2.5, 0);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Isometry3d T_map_base = synth::pose_xyz_yaw(room_c.x() + 0.3 * k, room_c.y(), 0, 0.1 * k);
    ASSERT_FALSE(m.add_odometry(k * 100000, T_map_base));
    const Eigen::Isometry3d T_lidar_map = (T_map_base * T_base_lidar).inverse();
    std::vector<float> scan;
    for (size_t i = k; i < pts_map.size() / 3; i += 3) {
      const Eigen::Vector3d p = T_lidar_map * Eigen::Vector3d(pts_map[3 * i], pts_map[3 * i + 1], pts_map[3 * i + 2]);
      scan.insert(scan.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
    ASSERT_FALSE(m.add_scan(k * 100000, scan.data(), scan.size() / 3, nullptr));
  }
  std::vector<DetectedPlane> planes;
  PlaneSegmentationSettings ps;
  ASSERT_FALSE(segment_planes(m.points().data(), m.view_dirs().data(), m.size(), ps, &planes, nullptr, nullptr));
  AlignmentResult r;
  AlignmentSettings as;
  ASSERT_FALSE(align_planes(planes, site, as, &r));
  ASSERT_EQ(r.outcome, kAligned) << r.reason;
  double ang, dist;
  transform_distance(r.best.T_bim_map, T_bim_map, &ang, &dist);
  EXPECT_LT(dist, 0.05);
  EXPECT_LT(ang, 0.5 * kDeg);
}
