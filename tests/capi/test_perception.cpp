// SPDX-License-Identifier: Apache-2.0
// The perception C API as an outside user links it: exact statuses on every error path,
// and a room scanned, segmented and aligned through the shared library.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

struct Handles {
  bimproj_local_map* lm = nullptr;
  bimproj_plane_set* ps = nullptr;
  bimproj_alignment* al = nullptr;
  bimproj_site_map* site = nullptr;
  Handles() {
    EXPECT_EQ(bimproj_local_map_new(&lm), BIMPROJ_OK);
    EXPECT_EQ(bimproj_plane_set_new(&ps), BIMPROJ_OK);
    EXPECT_EQ(bimproj_alignment_new(&al), BIMPROJ_OK);
    EXPECT_EQ(bimproj_site_map_new(&site), BIMPROJ_OK);
  }
  ~Handles() {
    bimproj_local_map_free(lm);
    bimproj_plane_set_free(ps);
    bimproj_alignment_free(al);
    bimproj_site_map_free(site);
  }
};

// Axis-aligned room 7 x 4.5 x 2.7 m at (x0, y0) in bim, door in the y = y0 wall.
const double kX0 = 310.0, kY0 = -52.0, kL = 7.0, kW = 4.5, kH = 2.7;

void build_room(bimproj_site_map* m) {
  const double x1 = kX0 + kL, y1 = kY0 + kW;
  // Each outer ring is counter-clockwise seen from inside the room (normals inwards).
  const double wall_s[] = {
      kX0,     kY0, 0, kX0,       kY0, kH, x1,        kY0, kH,  x1,      kY0, 0,  // y = y0, normal +y; then the door
      kX0 + 1, kY0, 0, kX0 + 1.9, kY0, 0,  kX0 + 1.9, kY0, 2.1, kX0 + 1, kY0, 2.1};
  const uint32_t rings[] = {0, 4};
  ASSERT_EQ(bimproj_site_map_add_surface(m, "ws", "IfcWall", BIMPROJ_LABEL_WALL, wall_s, 8, rings, 2, 1e-6, nullptr),
            BIMPROJ_OK);
  const double wall_e[] = {x1, kY0, 0, x1, kY0, kH, x1, y1, kH, x1, y1, 0};
  ASSERT_EQ(bimproj_site_map_add_surface(m, "we", "IfcWall", BIMPROJ_LABEL_WALL, wall_e, 4, nullptr, 0, 1e-6, nullptr),
            BIMPROJ_OK);
  const double wall_n[] = {x1, y1, 0, x1, y1, kH, kX0, y1, kH, kX0, y1, 0};
  ASSERT_EQ(bimproj_site_map_add_surface(m, "wn", "IfcWall", BIMPROJ_LABEL_WALL, wall_n, 4, nullptr, 0, 1e-6, nullptr),
            BIMPROJ_OK);
  const double wall_w[] = {kX0, y1, 0, kX0, y1, kH, kX0, kY0, kH, kX0, kY0, 0};
  ASSERT_EQ(bimproj_site_map_add_surface(m, "ww", "IfcWall", BIMPROJ_LABEL_WALL, wall_w, 4, nullptr, 0, 1e-6, nullptr),
            BIMPROJ_OK);
  const double fl[] = {kX0, kY0, 0, x1, kY0, 0, x1, y1, 0, kX0, y1, 0};
  ASSERT_EQ(bimproj_site_map_add_surface(m, "fl", "IfcSlab", BIMPROJ_LABEL_FLOOR, fl, 4, nullptr, 0, 1e-6, nullptr),
            BIMPROJ_OK);
  const double ce[] = {kX0, kY0, kH, kX0, y1, kH, x1, y1, kH, x1, kY0, kH};
  ASSERT_EQ(
      bimproj_site_map_add_surface(m, "ce", "IfcCovering", BIMPROJ_LABEL_CEILING, ce, 4, nullptr, 0, 1e-6, nullptr),
      BIMPROJ_OK);
  double n[3];
  ASSERT_EQ(bimproj_site_map_surface_get(m, 0, nullptr, nullptr, nullptr, n, nullptr, nullptr), BIMPROJ_OK);
  ASSERT_GT(n[1], 0.99);  // the ring order above really gives inward normals
}

// Room points in the lidar frame of a lidar at bim (kX0 + 3, kY0 + 2, 1.2) with yaw 0.4,
// the map frame = the lidar frame at t = 0 (identity odometry, identity extrinsics).
std::vector<float> room_scan(const double T_lidar_bim[16], uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.02);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<float> out;
  auto put = [&](double x, double y, double z) {
    x += noise(rng), y += noise(rng), z += noise(rng);
    const double* T = T_lidar_bim;
    out.push_back(float(T[0] * x + T[1] * y + T[2] * z + T[3]));
    out.push_back(float(T[4] * x + T[5] * y + T[6] * z + T[7]));
    out.push_back(float(T[8] * x + T[9] * y + T[10] * z + T[11]));
  };
  for (int i = 0; i < 60000; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 6) {
      case 0: {
        const double x = kX0 + a * kL, z = b * kH;
        if (x > kX0 + 1 && x < kX0 + 1.9 && z < 2.1) break;  // door
        put(x, kY0, z);
        break;
      }
      case 1: put(kX0 + kL, kY0 + a * kW, b * kH); break;
      case 2: put(kX0 + a * kL, kY0 + kW, b * kH); break;
      case 3: put(kX0, kY0 + a * kW, b * kH); break;
      case 4: put(kX0 + a * kL, kY0 + b * kW, 0); break;
      default: put(kX0 + a * kL, kY0 + b * kW, kH); break;
    }
  }
  return out;
}

}  // namespace

TEST(CApiPerception, ScanSegmentAlign) {
  Handles h;
  build_room(h.site);
  double T_bim_lidar[16], T_lidar_bim[16], I[16];
  const double xyz[3] = {kX0 + 3, kY0 + 2, 1.2}, rpy[3] = {0, 0, 0.4};
  ASSERT_EQ(bimproj_transform_from_xyz_rpy(xyz, rpy, T_bim_lidar), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_inverse(T_bim_lidar, T_lidar_bim), BIMPROJ_OK);
  bimproj_transform_identity(I);
  ASSERT_EQ(bimproj_local_map_add_odometry(h.lm, 1000, I), BIMPROJ_OK);
  const auto scan = room_scan(T_lidar_bim, 4);
  ASSERT_EQ(bimproj_local_map_add_scan(h.lm, 1000, scan.data(), scan.size() / 3, nullptr), BIMPROJ_OK);
  const float *pts = nullptr, *views = nullptr;
  size_t n = 0;
  ASSERT_EQ(bimproj_local_map_points(h.lm, &pts, &views, &n), BIMPROJ_OK);
  EXPECT_GT(n, 10000u);
  uint64_t stats[BIMPROJ_LOCAL_MAP_STAT_COUNT];
  size_t count = 0;
  ASSERT_EQ(bimproj_local_map_stats(h.lm, stats, BIMPROJ_LOCAL_MAP_STAT_COUNT, &count), BIMPROJ_OK);
  EXPECT_EQ(count, size_t(BIMPROJ_LOCAL_MAP_STAT_COUNT));
  EXPECT_EQ(stats[BIMPROJ_LOCAL_MAP_STAT_SCANS_ADDED], 1u);
  EXPECT_EQ(stats[BIMPROJ_LOCAL_MAP_STAT_POINTS], n);

  ASSERT_EQ(bimproj_plane_set_segment_local_map(h.ps, h.lm), BIMPROJ_OK);
  size_t np = 0;
  ASSERT_EQ(bimproj_plane_set_count(h.ps, &np), BIMPROJ_OK);
  ASSERT_GE(np, 6u);
  int walls = 0, floors = 0, ceilings = 0, doors = 0;
  for (size_t i = 0; i < np; ++i) {
    int label = -1, orient = -1;
    uint32_t mask = 0;
    double c[3], nn[3], rms;
    size_t inl;
    ASSERT_EQ(bimproj_plane_set_get(h.ps, i, c, nn, nullptr, &orient, &label, &inl, &rms, nullptr, &mask), BIMPROJ_OK);
    walls += label == BIMPROJ_LABEL_WALL;
    floors += label == BIMPROJ_LABEL_FLOOR;
    ceilings += label == BIMPROJ_LABEL_CEILING;
    if (mask & (1u << BIMPROJ_OPENING_DOOR)) {
      ++doors;
      size_t no = 0;
      ASSERT_EQ(bimproj_plane_set_opening_count(h.ps, i, &no), BIMPROJ_OK);
      ASSERT_EQ(no, 1u);
      int type = 0;
      double w, ht;
      ASSERT_EQ(bimproj_plane_set_opening_get(h.ps, i, 0, &type, nullptr, nullptr, &w, &ht, nullptr), BIMPROJ_OK);
      EXPECT_EQ(type, BIMPROJ_OPENING_DOOR);
      EXPECT_NEAR(w, 0.9, 0.25);
      EXPECT_EQ(bimproj_plane_set_opening_get(h.ps, i, 1, &type, nullptr, nullptr, nullptr, nullptr, nullptr),
                BIMPROJ_E_OUT_OF_RANGE);
    }
    const double* hull;
    size_t nh;
    ASSERT_EQ(bimproj_plane_set_hull(h.ps, i, &hull, &nh), BIMPROJ_OK);
    EXPECT_GE(nh, 3u);
    const uint32_t* idx;
    size_t ni;
    ASSERT_EQ(bimproj_plane_set_inliers(h.ps, i, &idx, &ni), BIMPROJ_OK);
    EXPECT_EQ(ni, inl);
  }
  EXPECT_EQ(walls, 4);
  EXPECT_EQ(floors, 1);
  EXPECT_EQ(ceilings, 1);
  EXPECT_EQ(doors, 1);

  int outcome = -1;
  ASSERT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_OK);
  const char* reason = nullptr;
  ASSERT_EQ(bimproj_alignment_verdict(h.al, &outcome, &reason), BIMPROJ_OK);
  ASSERT_EQ(outcome, BIMPROJ_ALIGN_OK) << reason;
  double T[16];
  ASSERT_EQ(bimproj_alignment_transform(h.al, T), BIMPROJ_OK);
  double ang, dist;
  ASSERT_EQ(bimproj_transform_distance(T, T_bim_lidar, &ang, &dist), BIMPROJ_OK);  // map = lidar at t0
  EXPECT_LT(dist, 0.05);
  EXPECT_LT(ang, 0.5 * M_PI / 180);
  double m[BIMPROJ_METRIC_COUNT];
  ASSERT_EQ(bimproj_alignment_metrics(h.al, m, BIMPROJ_METRIC_COUNT, &count), BIMPROJ_OK);
  EXPECT_EQ(m[BIMPROJ_METRIC_DETECTED], 6.0);
  EXPECT_EQ(m[BIMPROJ_METRIC_MATCHED], 6.0);
  EXPECT_LT(m[BIMPROJ_METRIC_DISTANCE_MEAN], 0.03);
  EXPECT_EQ(count, size_t(BIMPROJ_METRIC_COUNT));
  // Verified decision: most of the observed area is on BIM surfaces, and the runner-up (if
  // any) is contradicted by clearly more of it than the best.
  EXPECT_GT(m[BIMPROJ_METRIC_OBSERVED_AREA], 10.0);
  EXPECT_NEAR(m[BIMPROJ_METRIC_SUPPORT] + m[BIMPROJ_METRIC_CONFLICT], m[BIMPROJ_METRIC_OBSERVED_AREA], 1e-6);
  EXPECT_GE(m[BIMPROJ_METRIC_SUPPORT], 0.75 * m[BIMPROJ_METRIC_OBSERVED_AREA]);
  if (bimproj_alignment_hypothesis(h.al, 1, nullptr, nullptr, nullptr, nullptr) == BIMPROJ_OK) {
    EXPECT_GE(m[BIMPROJ_METRIC_RUNNER_UP_CONFLICT] - m[BIMPROJ_METRIC_CONFLICT], 0.5);
  }
  size_t nm = 0;
  ASSERT_EQ(bimproj_alignment_match_count(h.al, &nm), BIMPROJ_OK);
  ASSERT_EQ(nm, 6u);
  size_t pi, si;
  int sem;
  ASSERT_EQ(bimproj_alignment_match_get(h.al, 0, &pi, &si, &dist, &ang, &sem), BIMPROJ_OK);
  EXPECT_LT(pi, np);
  EXPECT_EQ(bimproj_alignment_match_get(h.al, nm, &pi, &si, &dist, &ang, &sem), BIMPROJ_E_OUT_OF_RANGE);
  double score, score2;
  size_t ng, ns;
  ASSERT_EQ(bimproj_alignment_hypothesis(h.al, 0, T, &score, &ng, &ns), BIMPROJ_OK);
  EXPECT_NEAR(score, ng + 0.6 * ns, 1e-9);
  // The runner-up is ranked by verified evidence, not by S: its S may even be higher.
  if (bimproj_alignment_hypothesis(h.al, 1, nullptr, &score2, nullptr, nullptr) == BIMPROJ_OK) EXPECT_GT(score2, 0.0);
  // Ranks past the runner-up exist only after an ambiguous verdict.
  EXPECT_EQ(bimproj_alignment_hypothesis(h.al, 2, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_alignment_hypothesis(h.al, -1, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(m[BIMPROJ_METRIC_ZONE_DISCARDED], 0.0);  // no zone: the whole site

  // Work zone (DESIGN.md §4.3): a zone far from where the truth puts the robot refuses; a zone
  // around it aligns as before. The robot is the map origin (the lidar at t0).
  const double far[8] = {T_bim_lidar[3] + 50, T_bim_lidar[7] + 50, T_bim_lidar[3] + 52, T_bim_lidar[7] + 50,
                         T_bim_lidar[3] + 52, T_bim_lidar[7] + 52, T_bim_lidar[3] + 50, T_bim_lidar[7] + 52};
  ASSERT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_WORK, std::nan(""), far, 4), BIMPROJ_OK);
  EXPECT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_E_STATE);  // no robot position given
  EXPECT_NE(std::string(bimproj_alignment_last_error(h.al)).find("robot"), std::string::npos);
  const double origin[3] = {0, 0, 0};
  ASSERT_EQ(bimproj_alignment_set_robot(h.al, origin, 0.0), BIMPROJ_OK);
  ASSERT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_ALIGN_REFUSED);
  ASSERT_EQ(bimproj_alignment_metrics(h.al, m, BIMPROJ_METRIC_COUNT, nullptr), BIMPROJ_OK);
  EXPECT_GT(m[BIMPROJ_METRIC_ZONE_DISCARDED], 0.0);
  EXPECT_EQ(bimproj_alignment_transform(h.al, T), BIMPROJ_E_STATE);
  ASSERT_EQ(bimproj_alignment_zone_clear(h.al), BIMPROJ_OK);
  const double near[8] = {T_bim_lidar[3] - 1, T_bim_lidar[7] - 1, T_bim_lidar[3] + 1, T_bim_lidar[7] - 1,
                          T_bim_lidar[3] + 1, T_bim_lidar[7] + 1, T_bim_lidar[3] - 1, T_bim_lidar[7] + 1};
  ASSERT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_HINT, std::nan(""), near, 4), BIMPROJ_OK);
  ASSERT_EQ(bimproj_alignment_set_robot(h.al, origin, 0.0), BIMPROJ_OK);
  ASSERT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_ALIGN_OK);
  // Bad zone input: one clear error, nothing added.
  const double inf = std::numeric_limits<double>::infinity();
  const double bad[6] = {0, 0, 1, std::nan(""), 1, 1};
  EXPECT_EQ(bimproj_alignment_zone_add(h.al, 7, 0.0, near, 4), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_WORK, 0.0, near, 2), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_WORK, 0.0, nullptr, 4), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_WORK, inf, near, 4), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_zone_add(h.al, BIMPROJ_ZONE_WORK, 0.0, bad, 3), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_alignment_last_error(h.al)).find("vertex 1"), std::string::npos);
  const double nanpos[3] = {0, std::nan(""), 0};
  EXPECT_EQ(bimproj_alignment_set_robot(h.al, nanpos, 0.0), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_zone_yaw(h.al, 0.0, -1.0), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_ALIGN_OK);  // the refused inputs changed nothing
}

TEST(CApiPerception, LocalMapErrors) {
  Handles h;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  double I[16], bad[16], Tj[16];
  bimproj_transform_identity(I);
  EXPECT_EQ(bimproj_local_map_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_local_map_free(nullptr);
  EXPECT_STREQ(bimproj_local_map_last_error(nullptr), "invalid handle (NULL)");
  EXPECT_EQ(bimproj_local_map_add_odometry(nullptr, 0, I), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_local_map_add_odometry(h.lm, 0, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_transform_identity(bad);
  bad[0] = 2.0;
  EXPECT_EQ(bimproj_local_map_add_odometry(h.lm, 0, bad), BIMPROJ_E_GEOMETRY);
  bad[0] = NAN;
  EXPECT_EQ(bimproj_local_map_add_odometry(h.lm, 0, bad), BIMPROJ_E_NOT_FINITE);
  double T[16];
  EXPECT_EQ(bimproj_local_map_pose(h.lm, T), BIMPROJ_E_STATE);
  ASSERT_EQ(bimproj_local_map_add_odometry(h.lm, 0, I), BIMPROJ_OK);
  EXPECT_EQ(bimproj_local_map_add_odometry(h.lm, 0, I), BIMPROJ_E_OUT_OF_RANGE);
  const double xyz[3] = {5, 0, 0}, rpy[3] = {0, 0, 0};
  bimproj_transform_from_xyz_rpy(xyz, rpy, Tj);
  EXPECT_EQ(bimproj_local_map_add_odometry(h.lm, 100000, Tj), BIMPROJ_E_OUT_OF_RANGE);  // 5 m in 0.1 s
  EXPECT_NE(std::string(bimproj_local_map_last_error(h.lm)).find("jump"), std::string::npos);
  const float p[6] = {1, 2, 0, nan, 0, 0};
  EXPECT_EQ(bimproj_local_map_add_scan(h.lm, 0, nullptr, 5, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_local_map_add_scan(h.lm, 0, p, 0, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_local_map_add_scan(h.lm, 0, p + 3, 1, nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_local_map_add_scan(h.lm, 100000, p, 1, nullptr), BIMPROJ_E_STATE);
  ASSERT_EQ(bimproj_local_map_add_scan(h.lm, 0, p, 2, nullptr), BIMPROJ_OK);
  uint64_t st[BIMPROJ_LOCAL_MAP_STAT_COUNT];
  ASSERT_EQ(bimproj_local_map_stats(h.lm, st, BIMPROJ_LOCAL_MAP_STAT_COUNT, nullptr), BIMPROJ_OK);
  EXPECT_EQ(st[BIMPROJ_LOCAL_MAP_STAT_POINTS_NON_FINITE], 2u);
  EXPECT_EQ(st[BIMPROJ_LOCAL_MAP_STAT_ODOMETRY_REJECTED], 4u);
  EXPECT_EQ(st[BIMPROJ_LOCAL_MAP_STAT_SCANS_REJECTED], 3u);
  EXPECT_EQ(st[BIMPROJ_LOCAL_MAP_STAT_POINTS], 1u);
  EXPECT_EQ(bimproj_local_map_stats(h.lm, nullptr, 3, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  // Settings.
  double v = 0;
  EXPECT_EQ(bimproj_local_map_get_param(h.lm, "voxel_size", &v), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(v, 0.05);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "voxel_size", 0.1), BIMPROJ_E_STATE);  // map not empty
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "no_such", 1), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "max_range", NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "max_range", -1), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "icp_enable", 0.5), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, nullptr, 1), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_local_map_clear(h.lm), BIMPROJ_OK);
  EXPECT_EQ(bimproj_local_map_set_param(h.lm, "voxel_size", 0.1), BIMPROJ_OK);
  EXPECT_EQ(bimproj_local_map_set_extrinsics(h.lm, bad), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_local_map_set_extrinsics(h.lm, I), BIMPROJ_OK);
}

TEST(CApiPerception, PlaneSetAndAlignmentErrors) {
  Handles h;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float all_nan[9] = {nan, nan, nan, nan, nan, nan, nan, nan, nan};
  EXPECT_EQ(bimproj_plane_set_segment(h.ps, nullptr, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_plane_set_segment(h.ps, all_nan, nullptr, 3), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_plane_set_segment_local_map(h.ps, h.lm), BIMPROJ_E_STATE);  // empty map
  EXPECT_EQ(bimproj_plane_set_segment_local_map(h.ps, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  size_t n = 9;
  ASSERT_EQ(bimproj_plane_set_count(h.ps, &n), BIMPROJ_OK);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(
      bimproj_plane_set_get(h.ps, 0, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
      BIMPROJ_E_OUT_OF_RANGE);
  const double c[3] = {0, 0, 1}, nz[3] = {1, 0, 0}, zero[3] = {0, 0, 0};
  const double hull[] = {0, -1, 0, 0, 1, 0, 0, 1, 2, 0, -1, 2};
  const double off_hull[] = {0, -1, 0, 0.5, 1, 0, 0, 1, 2};
  EXPECT_EQ(bimproj_plane_set_add(h.ps, c, zero, BIMPROJ_LABEL_WALL, hull, 4, 0, nullptr), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_plane_set_add(h.ps, c, nz, BIMPROJ_LABEL_WALL, off_hull, 3, 0, nullptr), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_plane_set_add(h.ps, c, nz, 99, hull, 4, 0, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_plane_set_add(h.ps, c, nz, BIMPROJ_LABEL_WALL, hull, 2, 0, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_plane_set_add(h.ps, c, nz, BIMPROJ_LABEL_WALL, hull, 4, 1u << 7, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  size_t idx = 9;
  ASSERT_EQ(bimproj_plane_set_add(h.ps, c, nz, BIMPROJ_LABEL_WALL, hull, 4, 0, &idx), BIMPROJ_OK);
  EXPECT_EQ(idx, 0u);
  int orient = -1;
  double area = 0;
  ASSERT_EQ(
      bimproj_plane_set_get(h.ps, 0, nullptr, nullptr, nullptr, &orient, nullptr, nullptr, nullptr, &area, nullptr),
      BIMPROJ_OK);
  EXPECT_EQ(orient, BIMPROJ_PLANE_VERTICAL);
  EXPECT_NEAR(area, 4.0, 1e-9);
  EXPECT_EQ(bimproj_plane_set_set_param(h.ps, "distance_threshold", 0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_plane_set_set_param(h.ps, "bogus", 0), BIMPROJ_E_NOT_FOUND);

  // Alignment before any run, and with one wall only.
  double T[16];
  int outcome = -1;
  EXPECT_EQ(bimproj_alignment_verdict(h.al, &outcome, nullptr), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_alignment_transform(h.al, T), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_alignment_metrics(h.al, nullptr, 0, nullptr), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_alignment_run(h.al, nullptr, h.site, &outcome), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_alignment_run(h.al, h.ps, nullptr, &outcome), BIMPROJ_E_INVALID_ARGUMENT);
  build_room(h.site);
  ASSERT_EQ(bimproj_alignment_run(h.al, h.ps, h.site, &outcome), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_ALIGN_INSUFFICIENT);
  EXPECT_EQ(bimproj_alignment_transform(h.al, T), BIMPROJ_E_STATE);  // no alignment claimed
  EXPECT_NE(std::string(bimproj_alignment_last_error(h.al)).find("wall"), std::string::npos);
  EXPECT_EQ(bimproj_alignment_hypothesis(h.al, 0, T, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_alignment_set_param(h.al, "lambda", -1), BIMPROJ_E_OUT_OF_RANGE);
  double lambda = 0;
  ASSERT_EQ(bimproj_alignment_get_param(h.al, "lambda", &lambda), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(lambda, 0.6);
  bimproj_plane_set_free(nullptr);
  bimproj_alignment_free(nullptr);
}
