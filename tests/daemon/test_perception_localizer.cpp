// SPDX-License-Identifier: Apache-2.0
// PerceptionLocalizer (daemon/src/perception_localizer.hpp) against synthetic rooms with known
// truth, through the same calls the service loop makes. The daemon links libbimproj only, so
// the rooms are built through the C API (perception_synth.hpp needs libcore internals): box
// rooms with door/window holes, sampled uniformly with sigma = 2 cm noise, fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"
#include "config.hpp"
#include "perception_localizer.hpp"

using namespace bimprojd;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct Hole {
  int wall;
  double u0, width, z0, height;
};

struct Room {
  double ox = 0, oy = 0, yaw = 0;  // bim pose of the room's corner [m, rad]
  double L = 8, W = 5, H = 2.8;
  std::vector<Hole> holes;
  std::string prefix = "room";
  void to_bim(double x, double y, double z, double out[3]) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    out[0] = ox + c * x - s * y, out[1] = oy + s * x + c * y, out[2] = z;
  }
};

Room lab_room() {
  Room r;
  r.ox = 1250, r.oy = -830, r.yaw = 0.3;
  r.holes = {{0, 1.0, 0.9, 0.0, 2.1}, {1, 1.5, 1.2, 0.9, 1.1}};
  r.prefix = "lab";
  return r;
}

void pose(double x, double y, double z, double yaw, double T[16]) {
  const double xyz[3] = {x, y, z}, rpy[3] = {0, 0, yaw};
  bimproj_transform_from_xyz_rpy(xyz, rpy, T);
}

// Rectangle (u along a wall, z up) corners of wall w, or the floor/ceiling, in room coords.
struct Face {
  std::string guid;
  int label;
  double a[2], b[2];  // wall from a to b (room xy); unused for floor/ceiling
  bool wall;
  double z;  // floor/ceiling height
};

std::vector<Face> faces(const Room& r) {
  const double c[4][2] = {{0, 0}, {r.L, 0}, {r.L, r.W}, {0, r.W}};
  std::vector<Face> f;
  for (int w = 0; w < 4; ++w)
    f.push_back({r.prefix + "-wall" + std::to_string(w),
                 BIMPROJ_LABEL_WALL,
                 {c[w][0], c[w][1]},
                 {c[(w + 1) % 4][0], c[(w + 1) % 4][1]},
                 true,
                 0});
  f.push_back({r.prefix + "-floor", BIMPROJ_LABEL_FLOOR, {0, 0}, {0, 0}, false, 0});
  f.push_back({r.prefix + "-ceiling", BIMPROJ_LABEL_CEILING, {0, 0}, {0, 0}, false, r.H});
  return f;
}

// Newell normal of a ring of 3D points.
void newell(const std::vector<double>& v, size_t begin, size_t n, double out[3]) {
  out[0] = out[1] = out[2] = 0;
  for (size_t i = 0; i < n; ++i) {
    const double* a = &v[3 * (begin + i)];
    const double* b = &v[3 * (begin + (i + 1) % n)];
    out[0] += (a[1] - b[1]) * (a[2] + b[2]);
    out[1] += (a[2] - b[2]) * (a[0] + b[0]);
    out[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
}

// Adds the room's surfaces: walls face inwards, the floor up, the ceiling down.
void add_room(bimproj_site_map* map, const Room& r, const std::vector<int>& only = {}) {
  for (size_t fi = 0; fi < faces(r).size(); ++fi) {
    const Face f = faces(r)[fi];
    if (!only.empty() && std::find(only.begin(), only.end(), int(fi)) == only.end()) continue;
    std::vector<double> v;
    std::vector<uint32_t> rings = {0};
    double want[3] = {0, 0, 0}, p[3];
    auto push = [&](double x, double y, double z) {
      r.to_bim(x, y, z, p);
      v.insert(v.end(), p, p + 3);
    };
    if (f.wall) {
      push(f.a[0], f.a[1], 0), push(f.b[0], f.b[1], 0), push(f.b[0], f.b[1], r.H), push(f.a[0], f.a[1], r.H);
      const double dx = f.b[0] - f.a[0], dy = f.b[1] - f.a[1], len = std::hypot(dx, dy);
      const double c = std::cos(r.yaw), s = std::sin(r.yaw), ix = -dy / len, iy = dx / len;  // CCW corners: left is in
      want[0] = c * ix - s * iy, want[1] = s * ix + c * iy;
      for (const Hole& h : r.holes) {
        if (h.wall != int(fi)) continue;
        rings.push_back(uint32_t(v.size() / 3));
        const double u0 = h.u0 / len, u1 = (h.u0 + h.width) / len;
        push(f.a[0] + dx * u0, f.a[1] + dy * u0, h.z0), push(f.a[0] + dx * u1, f.a[1] + dy * u1, h.z0);
        push(f.a[0] + dx * u1, f.a[1] + dy * u1, h.z0 + h.height),
            push(f.a[0] + dx * u0, f.a[1] + dy * u0, h.z0 + h.height);
      }
    } else {
      push(0, 0, f.z), push(r.L, 0, f.z), push(r.L, r.W, f.z), push(0, r.W, f.z);
      want[2] = f.label == BIMPROJ_LABEL_FLOOR ? 1 : -1;
    }
    double n[3];
    newell(v, 0, 4, n);
    if (n[0] * want[0] + n[1] * want[1] + n[2] * want[2] < 0) {
      std::swap_ranges(v.begin(), v.begin() + 3, v.begin() + 9);
      std::swap_ranges(v.begin() + 3, v.begin() + 6, v.begin() + 6);
    }
    ASSERT_EQ(bimproj_site_map_add_surface(map, f.guid.c_str(), f.wall ? "IfcWall" : "IfcSlab", f.label, v.data(),
                                           v.size() / 3, rings.data(), rings.size(), 1e-6, nullptr),
              BIMPROJ_OK)
        << bimproj_site_map_last_error(map);
  }
}

// Points on the room's surfaces (holes excluded), `density` per m^2, noise sigma, bim [m].
std::vector<double> sample_room(const Room& r, double density, double sigma, uint32_t seed,
                                const std::vector<int>& only = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<double> out;
  const auto fs = faces(r);
  for (size_t fi = 0; fi < fs.size(); ++fi) {
    if (!only.empty() && std::find(only.begin(), only.end(), int(fi)) == only.end()) continue;
    const Face& f = fs[fi];
    const double len = f.wall ? std::hypot(f.b[0] - f.a[0], f.b[1] - f.a[1]) : r.L;
    const double ext = f.wall ? r.H : r.W;
    const size_t n = size_t(len * ext * density);
    for (size_t i = 0; i < n; ++i) {
      const double u = uni(rng) * len, w = uni(rng) * ext;
      double x, y, z;
      if (f.wall) {
        bool hole = false;
        for (const Hole& h : r.holes)
          hole |= h.wall == int(fi) && u >= h.u0 && u <= h.u0 + h.width && w >= h.z0 && w <= h.z0 + h.height;
        if (hole) continue;
        x = f.a[0] + (f.b[0] - f.a[0]) * u / len, y = f.a[1] + (f.b[1] - f.a[1]) * u / len, z = w;
      } else {
        x = u, y = w, z = f.z;
      }
      double p[3];
      r.to_bim(x + noise(rng), y + noise(rng), z + noise(rng), p);
      out.insert(out.end(), p, p + 3);
    }
  }
  return out;
}

struct Scene {
  Config cfg;
  bimproj_site_map* site = nullptr;
  double T_bim_map[16];
  double T_base_lidar[16];
  Scene() {
    cfg.T_base_lidar_xyzrpy = {0.1, 0, 0.45, 0, 0, 0.05};
    pose(0.1, 0, 0.45, 0.05, T_base_lidar);
    bimproj_site_map_new(&site);
  }
  ~Scene() { bimproj_site_map_free(site); }
};

// Feeds `sweeps` sweeps of `room` from a robot walking through it (0.15 m, 0.08 rad per
// sweep at 10 Hz), odometry first; returns the next utime. Problems are collected.
int64_t drive(PerceptionLocalizer* loc, const Scene& sc, const Room& room, int sweeps, size_t per_sweep, uint32_t seed,
              std::vector<std::string>* problems, const std::vector<int>& only = {}, int64_t t0 = 1000000) {
  const std::vector<double> pts_bim = sample_room(room, 400, 0.02, seed, only);
  std::mt19937 rng(seed + 1);
  double T_map_bim[16];
  bimproj_transform_inverse(sc.T_bim_map, T_map_bim);
  int64_t t = t0;
  double T_map_base[16];
  for (int k = 0; k < sweeps; ++k) {
    double c[3], T_bim_base[16], T_bim_lidar[16], T_lidar_bim[16];
    room.to_bim(room.L * 0.4 + 0.15 * k, room.W * 0.5, 0, c);
    pose(c[0], c[1], 0, room.yaw + 0.4 + 0.08 * k, T_bim_base);
    bimproj_transform_compose(T_map_bim, T_bim_base, T_map_base);
    bimproj_transform_compose(T_bim_base, sc.T_base_lidar, T_bim_lidar);
    bimproj_transform_inverse(T_bim_lidar, T_lidar_bim);
    std::vector<float> scan;
    std::uniform_int_distribution<size_t> pick(0, pts_bim.size() / 3 - 1);
    for (size_t i = 0; i < per_sweep; ++i) {
      double p[3];
      bimproj_transform_apply(T_lidar_bim, &pts_bim[3 * pick(rng)], 1, p);
      scan.insert(scan.end(), {float(p[0]), float(p[1]), float(p[2])});
    }
    for (const std::string& p : {loc->add_odometry(t, T_map_base), loc->add_scan(t, scan.data(), per_sweep, nullptr)})
      if (!p.empty()) problems->push_back(p);
    t += 100000;
  }
  const std::string p = loc->add_odometry(t, T_map_base);
  if (!p.empty()) problems->push_back(p);
  return t + 100000;
}

void expect_near_truth(const AlignmentResult& r, const double truth[16]) {
  double ang = 0, dist = 0;
  ASSERT_EQ(bimproj_transform_distance(r.T_bim_map, truth, &ang, &dist), BIMPROJ_OK);
  EXPECT_LT(dist, 0.05);
  EXPECT_LT(ang, 0.5 * kDeg);
}

}  // namespace

TEST(PerceptionLocalizer, AlignsTheLabRoomFromSweepsAndOdometry) {
  Scene sc;
  const Room room = lab_room();
  add_room(sc.site, room);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  for (uint32_t trial = 0; trial < 3; ++trial) {
    loc.reset();
    std::mt19937 rng(100 + trial);
    std::uniform_real_distribution<double> off(-20, 20), yaw(-kPi, kPi);
    pose(room.ox + off(rng), room.oy + off(rng), 0.3, yaw(rng), sc.T_bim_map);
    std::vector<std::string> problems;
    drive(&loc, sc, room, 4, 15000, 7 + trial, &problems);
    EXPECT_TRUE(problems.empty()) << problems.front();
    const Coverage c = loc.coverage();
    EXPECT_TRUE(c.ready) << c.why;
    EXPECT_EQ(c.directions, 2);
    const AlignmentResult r = loc.align();
    ASSERT_TRUE(r.ok) << trial << ": " << align_outcome_name(r.outcome) << " " << r.message;
    EXPECT_EQ(r.outcome, kAlignOk);
    expect_near_truth(r, sc.T_bim_map);
    EXPECT_GE(r.matched_ratio, 0.95);
    EXPECT_EQ(r.planes_matched, int32_t(r.matches.size()));
    EXPECT_LE(r.distance_mean, 0.03);
    EXPECT_GT(r.score, r.runner_up + sc.cfg.align_ambiguity_margin);
    EXPECT_NEAR(r.score, r.n_geom + 0.6 * r.n_sem, 1e-9);
    uint32_t kinds = 0;
    for (const MapPlane& p : r.planes)
      for (const auto& o : p.openings) kinds |= 1u << o.type;
    EXPECT_EQ(kinds, (1u << BIMPROJ_OPENING_DOOR) | (1u << BIMPROJ_OPENING_WINDOW));
    for (const PlaneMatch& m : r.matches) {
      ASSERT_LT(m.plane_index, r.planes.size());
      EXPECT_EQ(m.surface_guid.rfind("lab-", 0), 0u) << m.surface_guid;
      EXPECT_GE(r.planes[m.plane_index].hull.size(), 9u);
    }
  }
  EXPECT_EQ(loc.stats().sweeps_unplaced, 0);
}

TEST(PerceptionLocalizer, SparseMapIsRightOrNotClaimedAndDoesNotCrash) {
  // One 15k-point sweep: walls ~22% filled, fragmented, openings unseen. libcore's
  // segmentation used to index past its regions here, and its aligner (deciding on S alone)
  // claimed a mirrored pose; the verified aligner must be right or claim nothing, with no
  // wall-fill guard in the daemon (align.min_wall_fill = 0, the default).
  Scene sc;
  ASSERT_EQ(sc.cfg.align_min_wall_fill, 0.0);
  const Room room = lab_room();
  add_room(sc.site, room);
  pose(room.ox + 12, room.oy - 7, 0.1, 2.5, sc.T_bim_map);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  int claimed = 0;
  for (uint32_t seed : {21u, 22u, 23u}) {
    loc.reset();
    std::vector<std::string> problems;
    drive(&loc, sc, room, 1, 15000, seed, &problems);
    const Coverage c = loc.coverage();
    EXPECT_LT(c.wall_fill, 0.3) << "no longer the sparse case this test is about";
    const AlignmentResult r = loc.align();
    if (r.ok) {
      ++claimed;
      EXPECT_EQ(r.outcome, kAlignOk);
      expect_near_truth(r, sc.T_bim_map);
    } else {
      EXPECT_NE(r.outcome, kAlignOk) << seed;
    }
  }
  std::printf("sparse single sweeps: %d of 3 claimed (all within 5 cm / 0.5 deg)\n", claimed);
}

TEST(PerceptionLocalizer, SymmetricRoomIsAmbiguous) {
  Scene sc;
  Room room;
  room.ox = 40, room.oy = 12, room.yaw = 0.7;
  add_room(sc.site, room);
  pose(35, 20, 0.3, -2.0, sc.T_bim_map);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  std::vector<std::string> problems;
  drive(&loc, sc, room, 4, 15000, 9, &problems);
  const AlignmentResult r = loc.align();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.outcome, kAlignAmbiguous) << r.message;
  EXPECT_TRUE(r.has_runner_up);
  EXPECT_LT(r.score - r.runner_up, sc.cfg.align_ambiguity_margin);
}

TEST(PerceptionLocalizer, DifferentBuildingIsRefused) {
  Scene sc;
  add_room(sc.site, lab_room());
  Room other;
  other.ox = 3, other.oy = 4, other.L = 5.5, other.W = 3.6;
  other.holes = {{2, 0.5, 1.0, 0.0, 2.1}};
  pose(3, 4, 0, 0.5, sc.T_bim_map);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  std::vector<std::string> problems;
  drive(&loc, sc, other, 4, 15000, 13, &problems);
  const AlignmentResult r = loc.align();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.outcome, kAlignRefused) << r.message;
}

TEST(PerceptionLocalizer, OneWallIsInsufficientAndNotReady) {
  Scene sc;
  const Room room = lab_room();
  add_room(sc.site, room);
  pose(room.ox, room.oy, 0, 1.0, sc.T_bim_map);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  std::vector<std::string> problems;
  drive(&loc, sc, room, 4, 8000, 17, &problems, {1, 4});  // wall 1 and the floor
  const Coverage c = loc.coverage();
  EXPECT_FALSE(c.ready);
  EXPECT_EQ(c.walls, 1);
  EXPECT_TRUE(c.floor);
  const AlignmentResult r = loc.align();
  EXPECT_EQ(r.outcome, kAlignInsufficient);
  EXPECT_NE(r.message.find("wall plane"), std::string::npos) << r.message;
}

TEST(PerceptionLocalizer, EmptyAndAllNanSweepsAreReportedNotPlaced) {
  Scene sc;
  add_room(sc.site, lab_room());
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  double I[16];
  bimproj_transform_identity(I);
  EXPECT_EQ(loc.add_odometry(1000000, I), "");
  EXPECT_EQ(loc.add_scan(1000000, nullptr, 0, nullptr), "lidar sweep at 1.000 s has no points");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> all_nan(30, nan);
  const std::string p = loc.add_scan(1000000, all_nan.data(), 10, nullptr);
  EXPECT_EQ(p, "lidar sweep at 1.000 s not placed (number is NaN or infinite): all 10 points are NaN/Inf");
  EXPECT_EQ(loc.stats().sweeps_unplaced, 2);
  EXPECT_EQ(loc.map_points(), 0u);
  const AlignmentResult r = loc.align();
  EXPECT_EQ(r.outcome, kAlignInsufficient);
  EXPECT_NE(r.message.find("empty"), std::string::npos) << r.message;
  EXPECT_FALSE(loc.coverage().ready);
}

TEST(PerceptionLocalizer, OdometryJumpRestartsTheMap) {
  Scene sc;
  const Room room = lab_room();
  add_room(sc.site, room);
  pose(room.ox - 5, room.oy + 3, 0.2, -0.7, sc.T_bim_map);
  PerceptionLocalizer loc(sc.cfg);
  loc.set_site_map(sc.site);
  std::vector<std::string> problems;
  const int64_t t = drive(&loc, sc, room, 4, 15000, 31, &problems);
  ASSERT_TRUE(problems.empty());
  ASSERT_GT(loc.map_points(), 10000u);
  double far[16];
  pose(50, 0, 0, 0, far);  // 50 m in 0.1 s
  const std::string p = loc.add_odometry(t, far);
  EXPECT_EQ(p.rfind("odometry jump at", 0), 0u) << p;
  EXPECT_NE(p.find("local map restarted"), std::string::npos) << p;
  EXPECT_EQ(loc.stats().odometry_jumps, 1);
  EXPECT_EQ(loc.map_points(), 0u);
  const AlignmentResult r = loc.align();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.outcome, kAlignInsufficient);
  // The map goes on from the new pose: the next poses are not jumps.
  double next[16];
  pose(50.1, 0, 0, 0, next);
  EXPECT_EQ(loc.add_odometry(t + 100000, next), "");
}

TEST(PerceptionLocalizer, SweepsWaitForOdometryThenAreBoundedInTime) {
  Scene sc;
  PerceptionLocalizer loc(sc.cfg);
  std::vector<float> pts;
  for (int i = 0; i < 500; ++i) pts.insert(pts.end(), {3.0f, -1.0f + 0.004f * i, 1.0f + 0.001f * i});
  // A sweep whose points reach 0.1 s past its utime waits for odometry covering them.
  std::vector<int32_t> toff(500);
  for (int i = 0; i < 500; ++i) toff[i] = i * 200;  // up to 99.8 ms
  double I[16];
  bimproj_transform_identity(I);
  EXPECT_EQ(loc.add_scan(1000000, pts.data(), 500, toff.data()), "");
  EXPECT_EQ(loc.pending_sweeps(), 1u);
  EXPECT_EQ(loc.add_odometry(1000000, I), "");
  EXPECT_EQ(loc.pending_sweeps(), 1u);  // only the first point is covered
  EXPECT_EQ(loc.add_odometry(1100000, I), "");
  EXPECT_EQ(loc.pending_sweeps(), 0u);
  EXPECT_EQ(loc.stats().sweeps_added, 1);
  EXPECT_GT(loc.map_points(), 0u);
  // Without odometry, sweeps older than 1 s behind the newest are dropped, and said so.
  std::string last;
  for (int k = 0; k < 12; ++k) {
    const std::string p = loc.add_scan(2000000 + k * 100000, pts.data(), 500, nullptr);
    if (!p.empty()) last = p;
  }
  EXPECT_LE(loc.pending_sweeps(), PerceptionLocalizer::kMaxPending);
  EXPECT_NE(last.find("dropped: no odometry covered it"), std::string::npos) << last;
  EXPECT_GT(loc.stats().sweeps_unplaced, 0);
}

TEST(PerceptionLocalizer, NoSiteMapFailsWithAReason) {
  Scene sc;
  PerceptionLocalizer loc(sc.cfg);
  const AlignmentResult r = loc.align();
  EXPECT_EQ(r.outcome, kAlignFailed);
  EXPECT_EQ(r.message, "no site map");
  EXPECT_STREQ(align_outcome_name(kAlignAmbiguous), "ambiguous");
}

TEST(PerceptionLocalizer, ConfigReachesLibcoreAndBadSettingsThrow) {
  Config c;
  std::string err;
  ASSERT_TRUE(
      parse_config("map.voxel_size_m = 0.1\nplanes.min_inliers = 50\nalign.min_score = 4\nalign.auto = 0\n"
                   "align.auto_retry_s = 2\nalign.min_wall_fill = 0.4\nmap.icp = 1\n",
                   &c, &err))
      << err;
  EXPECT_DOUBLE_EQ(c.map_voxel_size_m, 0.1);
  EXPECT_EQ(c.planes_min_inliers, 50);
  EXPECT_FALSE(c.align_auto);
  EXPECT_TRUE(c.map_icp);
  EXPECT_NO_THROW(PerceptionLocalizer loc(c));
  for (const char* bad : {"map.voxel_size_m = 0\n", "map.max_points = 5\n", "align.min_match_ratio = 1.5\n",
                          "align.auto = maybe\n", "align.min_wall_fill = -0.1\n", "planes.distance_threshold_m = nan\n",
                          "map.min_range_m = 5\nmap.max_range_m = 2\n", "robot.T_base_lidar = 0 0 0.3 0 0 90\n",
                          "robot.T_base_lidar = 0 0 30 0 0 0\n", "robot.T_base_lidar = 0 0 0.3 0 0\n"}) {
    Config d;
    EXPECT_FALSE(parse_config(bad, &d, &err)) << bad;
  }
  parse_config("map.min_range_m = 5\nmap.max_range_m = 2\n", &c, &err);
  EXPECT_EQ(err, "map.min_range_m must be below map.max_range_m");
  parse_config("robot.T_base_lidar = 0 0 0.3 0 0 90\n", &c, &err);
  EXPECT_EQ(err, "robot.T_base_lidar: roll, pitch, yaw are radians in [-2 pi, 2 pi]");
  // A value config.cpp lets through but libcore refuses is a start-up error, not a silent default.
  Config e;
  e.planes_min_inliers = 1;
  EXPECT_THROW(PerceptionLocalizer loc(e), std::runtime_error);
}
