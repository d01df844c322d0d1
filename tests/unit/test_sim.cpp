// SPDX-License-Identifier: Apache-2.0
// Simulation internals: BVH ray casting, LiDAR pattern and noise, odometry drift, light model.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "sim/bvh.hpp"
#include "sim/light.hpp"
#include "sim/lidar.hpp"
#include "sim/odometry.hpp"

using namespace bimproj::sim;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct TestMesh {
  std::vector<double> v;
  std::vector<uint32_t> t, e;
  // Axis-aligned box [lo, hi] as 12 triangles, all of element `elem`.
  void box(const Vector3d& lo, const Vector3d& hi, uint32_t elem) {
    const uint32_t b = static_cast<uint32_t>(v.size() / 3);
    for (int i = 0; i < 8; ++i) {
      v.push_back(i & 1 ? hi.x() : lo.x());
      v.push_back(i & 2 ? hi.y() : lo.y());
      v.push_back(i & 4 ? hi.z() : lo.z());
    }
    const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                          {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (auto& tr : f) {
      for (int k = 0; k < 3; ++k) t.push_back(b + tr[k]);
      e.push_back(elem);
    }
  }
  TriangleBvh build() const {
    TriangleBvh bvh;
    auto err = TriangleBvh::build(v.data(), v.size() / 3, t.data(), t.size() / 3, e.data(), &bvh);
    EXPECT_FALSE(err) << err.message;
    return bvh;
  }
};

// A closed room 6 x 4 x 3 m (inside faces of a thin-walled box) plus a pillar box.
TestMesh room() {
  TestMesh m;
  m.box({0, 0, -0.2}, {6, 4, 0}, 0);   // floor slab
  m.box({0, 0, 3}, {6, 4, 3.2}, 1);    // ceiling slab
  m.box({-0.2, 0, 0}, {0, 4, 3}, 2);   // wall x = 0
  m.box({6, 0, 0}, {6.2, 4, 3}, 3);    // wall x = 6
  m.box({0, -0.2, 0}, {6, 0, 3}, 4);   // wall y = 0
  m.box({0, 4, 0}, {6, 4.2, 3}, 5);    // wall y = 4
  m.box({4, 1, 0}, {4.5, 1.5, 3}, 6);  // pillar
  return m;
}

}  // namespace

TEST(SimBvh, ExactHitsOnAnalyticBox) {
  TestMesh m;
  m.box({1, -1, -1}, {3, 1, 1}, 7);
  const TriangleBvh bvh = m.build();
  RayHit h;
  ASSERT_TRUE(bvh.intersect({0, 0, 0}, {1, 0, 0}, 0.0, INFINITY, &h));
  EXPECT_DOUBLE_EQ(h.t, 1.0);
  EXPECT_EQ(h.element, 7u);
  EXPECT_NEAR(h.normal.x(), -1.0, 1e-15);
  // Oblique ray to a known point on the face x = 1: (1, 0.3, -0.4).
  const Vector3d target(1, 0.3, -0.4);
  ASSERT_TRUE(bvh.intersect({0, 0, 0}, target.normalized(), 0.0, INFINITY, &h));
  EXPECT_NEAR(h.t, target.norm(), 1e-12);
  // From inside the box: the far face, normal facing back at the origin.
  ASSERT_TRUE(bvh.intersect({2, 0, 0}, {0, 0, 1}, 0.0, INFINITY, &h));
  EXPECT_NEAR(h.t, 1.0, 1e-12);
  EXPECT_NEAR(h.normal.z(), -1.0, 1e-15);
  // Misses, t_max and t_min gates.
  EXPECT_FALSE(bvh.intersect({0, 0, 0}, {-1, 0, 0}, 0.0, INFINITY, &h));
  EXPECT_FALSE(bvh.intersect({0, 0, 0}, {1, 0, 0}, 0.0, 0.999, &h));
  ASSERT_TRUE(bvh.intersect({0, 0, 0}, {1, 0, 0}, 1.5, INFINITY, &h));
  EXPECT_NEAR(h.t, 3.0, 1e-12);
  // A ray through the shared diagonal edge of the face's two triangles still hits (no crack).
  ASSERT_TRUE(bvh.intersect({0, 0, 0}, Vector3d(1, 0.5, 0.5).normalized(), 0.0, INFINITY, &h));
  EXPECT_NEAR(h.t, Vector3d(1, 0.5, 0.5).norm(), 1e-12);
}

TEST(SimBvh, GeoreferencedCoordinatesKeepPrecision) {
  TestMesh m;
  const Vector3d off(4.5e6, 5.5e6, 300.0);  // UTM-sized offsets
  m.box(off + Vector3d(1, -1, -1), off + Vector3d(3, 1, 1), 0);
  const TriangleBvh bvh = m.build();
  RayHit h;
  ASSERT_TRUE(bvh.intersect(off + Vector3d(0, 0.25, 0.1), {1, 0, 0}, 0.0, INFINITY, &h));
  EXPECT_NEAR(h.t, 1.0, 1e-9);
}

TEST(SimBvh, AgreesWithBruteForceOnRandomRays) {
  TestMesh m = room();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.2, 3.8), un(-1, 1);
  for (int i = 0; i < 40; ++i) {  // clutter: many small boxes so the tree has real depth
    const Vector3d c(u(rng) * 1.5, u(rng), u(rng) * 0.7);
    m.box(c, c + Vector3d(0.2, 0.3, 0.1), 10 + i);
  }
  const TriangleBvh bvh = m.build();
  EXPECT_GT(bvh.stats().depth, 3u);
  int hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vector3d o(u(rng) * 1.5, u(rng), u(rng) * 0.75);
    const Vector3d d = Vector3d(un(rng), un(rng), un(rng)).normalized();
    RayHit a, b;
    const bool ha = bvh.intersect(o, d, 0.0, INFINITY, &a), hb = bvh.intersect_brute_force(o, d, 0.0, INFINITY, &b);
    ASSERT_EQ(ha, hb);
    if (!ha) continue;
    ++hits;
    ASSERT_NEAR(a.t, b.t, 1e-12);
    ASSERT_EQ(a.element, b.element);
  }
  EXPECT_GT(hits, 4900);  // inside a closed room almost every ray hits (rays starting inside clutter may not)
}

TEST(SimBvh, RejectsBadMeshes) {
  TriangleBvh bvh;
  const double v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t t[3] = {0, 1, 5};
  EXPECT_EQ(TriangleBvh::build(v, 3, t, 1, nullptr, &bvh).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(TriangleBvh::build(v, 3, t, 0, nullptr, &bvh).status, BIMPROJ_E_INVALID_ARGUMENT);
  const double vn[9] = {0, 0, 0, NAN, 0, 0, 0, 1, 0};
  const uint32_t t0[3] = {0, 1, 2};
  EXPECT_EQ(TriangleBvh::build(vn, 3, t0, 1, nullptr, &bvh).status, BIMPROJ_E_NOT_FINITE);
  const double vd[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  EXPECT_EQ(TriangleBvh::build(vd, 3, t0, 1, nullptr, &bvh).status, BIMPROJ_E_GEOMETRY);
}

TEST(SimLidar, Os1PatternBeamAnglesAndCounts) {
  for (int beams : {32, 64, 128}) {
    LidarProfile p;
    ASSERT_FALSE(lidar_builtin_profile("os1-" + std::to_string(beams), &p));
    ASSERT_EQ(p.elevation_rad.size(), static_cast<size_t>(beams));
    EXPECT_NEAR(p.elevation_rad.front(), -22.5 * kPi / 180, 1e-12);
    EXPECT_NEAR(p.elevation_rad.back(), 22.5 * kPi / 180, 1e-12);
    EXPECT_NEAR(p.elevation_rad[1] - p.elevation_rad[0], 45.0 / (beams - 1) * kPi / 180, 1e-12);
  }
  LidarProfile p;
  EXPECT_EQ(lidar_builtin_profile("vlp-16", &p).status, BIMPROJ_E_NOT_FOUND);

  // Inside a closed room every ray returns: 32 x 1024 points, rings and times as fired.
  ASSERT_FALSE(lidar_builtin_profile("os1-32", &p));
  p.range_noise_sigma = 0.0;
  const TriangleBvh bvh = room().build();
  Isometry3d T = Isometry3d::Identity();
  T.translation() << 2.0, 2.5, 1.0;
  LidarScan s;
  ASSERT_FALSE(lidar_scan(bvh, p, T, T, 1, &s));
  ASSERT_EQ(s.size(), 32u * 1024u);
  EXPECT_EQ(s.ring[0], 0);
  EXPECT_EQ(s.ring[31], 31);
  EXPECT_EQ(s.time_offset_us[32], static_cast<int32_t>(std::llround(1e5 / 1024)));
  EXPECT_EQ(s.time_offset_us.back(), static_cast<int32_t>(std::llround(1023.0 / 1024 * 1e5)));
  // Measured elevation of each point equals its beam's; column 256 points at azimuth -90 deg.
  for (size_t i = 0; i < s.size(); i += 97) {
    const Vector3d q(s.points[3 * i], s.points[3 * i + 1], s.points[3 * i + 2]);
    EXPECT_NEAR(std::asin(q.z() / q.norm()), p.elevation_rad[s.ring[i]], 1e-6);
  }
  const size_t i256 = 256 * 32 + 16;
  EXPECT_NEAR(std::atan2(s.points[3 * i256 + 1], s.points[3 * i256]), -kPi / 2, 1e-6);
  // Horizontal beam 15/16 straddle 0; the +x wall is 4 m away: a near-horizontal ray of column 0.
  const double e15 = p.elevation_rad[16];
  EXPECT_NEAR(s.range[16], 4.0 / std::cos(e15), 1e-5);
  // 2048 x 10 and 1024 x 20 modes.
  p.columns = 2048;
  ASSERT_FALSE(lidar_scan(bvh, p, T, T, 1, &s));
  EXPECT_EQ(s.size(), 32u * 2048u);
}

TEST(SimLidar, RangeNoiseStatisticsAndDropouts) {
  LidarProfile p;
  ASSERT_FALSE(lidar_builtin_profile("os1-64", &p));
  p.range_noise_sigma = 0.02;
  p.dropout = 0.1;
  const TriangleBvh bvh = room().build();
  Isometry3d T = Isometry3d::Identity();
  T.translation() << 2.0, 2.5, 1.0;
  LidarProfile clean = p;
  clean.range_noise_sigma = 0.0;
  clean.dropout = 0.0;
  LidarScan s, c;
  ASSERT_FALSE(lidar_scan(bvh, p, T, T, 7, &s));
  ASSERT_FALSE(lidar_scan(bvh, clean, T, T, 7, &c));
  ASSERT_EQ(c.size(), 64u * 1024u);
  // Dropout rate within 4 sigma of the binomial expectation.
  const double kept = static_cast<double>(s.size()) / c.size();
  EXPECT_NEAR(kept, 0.9, 4 * std::sqrt(0.09 / c.size()));
  // Match each noisy point to the clean one of the same ring and time: the range error is N(0, 0.02).
  std::vector<double> err;
  size_t j = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    while (c.ring[j] != s.ring[i] || c.time_offset_us[j] != s.time_offset_us[i]) ++j;
    err.push_back(s.range[i] - c.range[j]);
  }
  double mean = 0, var = 0;
  for (double e : err) mean += e;
  mean /= err.size();
  for (double e : err) var += (e - mean) * (e - mean);
  const double sd = std::sqrt(var / (err.size() - 1));
  EXPECT_NEAR(mean, 0.0, 4 * 0.02 / std::sqrt(err.size()));
  EXPECT_NEAR(sd, 0.02, 0.02 * 0.02);  // ~2 %: the sample sd of 59k draws has ~0.3 % spread
  // Same seed, same scan; another seed, another one.
  LidarScan s2;
  ASSERT_FALSE(lidar_scan(bvh, p, T, T, 7, &s2));
  EXPECT_EQ(s2.range, s.range);
  ASSERT_FALSE(lidar_scan(bvh, p, T, T, 8, &s2));
  EXPECT_NE(s2.range, s.range);
}

TEST(SimLidar, MotionDuringTheSweepIsInThePoints) {
  LidarProfile p;
  ASSERT_FALSE(lidar_builtin_profile("os1-32", &p));
  p.range_noise_sigma = 0.0;
  const TriangleBvh bvh = room().build();
  Isometry3d A = Isometry3d::Identity(), B = Isometry3d::Identity();
  A.translation() << 1.0, 2.5, 1.0;
  B.translation() << 1.1, 2.5, 1.0;  // 1 m/s along x during the 0.1 s sweep
  LidarScan s;
  ASSERT_FALSE(lidar_scan(bvh, p, A, B, 3, &s));
  // Each point, placed with the pose interpolated at its own time, lies on the room's surfaces:
  // check the wall x = 6 hits (element 3) land on x = 6.
  int checked = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.element[i] != 3) continue;
    const double frac = s.time_offset_us[i] * 1e-6 / 0.1;
    const Isometry3d T = interpolate_pose(A, B, frac);
    const Vector3d q = T * Vector3d(s.points[3 * i], s.points[3 * i + 1], s.points[3 * i + 2]);
    ASSERT_NEAR(q.x(), 6.0, 2e-5);
    // Placing it with the start pose instead is off by the distance moved so far.
    const Vector3d q0 = A * Vector3d(s.points[3 * i], s.points[3 * i + 1], s.points[3 * i + 2]);
    ASSERT_NEAR(6.0 - q0.x(), 0.1 * frac, 2e-5);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(SimOdometry, ScaleAndYawDriftPerMetre) {
  const OdometryDrift d{0.02, 0.01};  // +2 % distance, 0.01 rad per metre
  OdometryIntegrator odo(Isometry3d::Identity(), d);
  Isometry3d prev = Isometry3d::Identity();
  // Drive 10 m straight along x in 1 cm steps.
  for (int i = 1; i <= 1000; ++i) {
    Isometry3d cur = Isometry3d::Identity();
    cur.translation() << 0.01 * i, 0, 0;
    odo.update(prev, cur);
    prev = cur;
  }
  EXPECT_NEAR(odo.distance(), 10.0, 1e-9);
  const double yaw = std::atan2(odo.pose().linear()(1, 0), odo.pose().linear()(0, 0));
  EXPECT_NEAR(yaw, 0.1, 1e-9);  // 10 m x 0.01 rad/m
  // Path length in the odometry frame is 10.2 m along an arc of total turn 0.1 rad:
  // chord = 2 R sin(theta / 2) with R = L / theta.
  const double L = 10.2, th = 0.1, chord = 2 * (L / th) * std::sin(th / 2);
  EXPECT_NEAR(odo.pose().translation().norm(), chord, 2e-3);
  // Standing still (sway in place) adds no drift.
  const Isometry3d before = odo.pose();
  odo.update(prev, prev);
  EXPECT_TRUE(odo.pose().isApprox(before, 1e-12));
  EXPECT_EQ(odometry_validate({0.7, 0}).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(odometry_validate({NAN, 0}).status, BIMPROJ_E_NOT_FINITE);
}

namespace {
// Projector 1.5 m in front of the wall x = 6 of the room, looking along +x (camera z = world x).
Isometry3d projector_facing_wall() {
  Isometry3d T = Isometry3d::Identity();
  Eigen::Matrix3d R;
  R.col(0) = Vector3d(0, -1, 0);  // image x -> world -y
  R.col(1) = Vector3d(0, 0, -1);  // image y -> world -z
  R.col(2) = Vector3d(1, 0, 0);   // optical axis -> world +x
  T.linear() = R;
  T.translation() << 4.5, 2.0, 1.5;  // in front of the pillar-free part? pillar spans y 1..1.5 at x 4..4.5
  return T;
}
}  // namespace

TEST(SimLight, KnownFrameLandsWhereTheAnalyticProjectionSays) {
  TestMesh m;
  m.box({6, -2, -1}, {6.2, 6, 4}, 3);  // only the wall x = 6
  const TriangleBvh bvh = m.build();
  Pinhole proj;
  proj.width = 640;
  proj.height = 480;
  proj.K << 600, 0, 319.5, 0, 600, 239.5, 0, 0, 1;
  proj.distortion[0] = -0.05;  // real projector lens: the lookup must apply it
  Pinhole cam;
  cam.width = 160;  // a crop around the blob keeps the test fast (also under ASan)
  cam.height = 120;
  cam.K << 300, 0, 40.2, 0, 300, 9.7, 0, 0, 1;
  Isometry3d T_pc = Isometry3d::Identity();
  T_pc.translation() << 0.08, 0.02, 0.0;  // camera 8 cm beside the lens
  T_pc.linear() = Eigen::AngleAxisd(0.05, Vector3d::UnitY()).toRotationMatrix();
  const Isometry3d T_wp = projector_facing_wall();

  // Projector frame: one bright 9x9 square centred at projector pixel (400, 300).
  std::vector<uint8_t> img(640 * 480, 0);
  for (int v = 296; v <= 304; ++v)
    for (int u = 396; u <= 404; ++u) img[v * 640 + u] = 255;
  std::vector<float> out(160 * 120);
  std::vector<double> uv(160 * 120 * 2), hits(160 * 120 * 3);
  LightSettings st;
  st.ambient = 0.0;
  st.supersample = 4;
  ASSERT_FALSE(render_light(bvh, T_wp, proj, img.data(), T_pc, cam, st, {out.data(), hits.data(), nullptr, uv.data()}));

  // Analytic: undistort projector pixel (400, 300), intersect its ray with x = 6, project into the camera.
  Eigen::Vector2d xn((400 - 319.5) / 600, (300 - 239.5) / 600);
  for (int it = 0; it < 50; ++it) {  // fixed-point inversion of the radial model
    const double r2 = xn.squaredNorm();
    xn = Eigen::Vector2d((400 - 319.5) / 600, (300 - 239.5) / 600) / (1 + proj.distortion[0] * r2);
  }
  const Vector3d ray_w = T_wp.linear() * Vector3d(xn.x(), xn.y(), 1.0);
  const double s = (6.0 - T_wp.translation().x()) / ray_w.x();
  const Vector3d X = T_wp.translation() + s * ray_w;
  const Vector3d Xc = (T_wp * T_pc).inverse() * X;
  const Eigen::Vector2d expect(300 * Xc.x() / Xc.z() + 40.2, 300 * Xc.y() / Xc.z() + 9.7);

  // The centroid of the lit blob in the camera is the analytic point, to sub-pixel.
  double su = 0, sv = 0, sw = 0;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const double w = out[v * 160 + u];
      su += w * u;
      sv += w * v;
      sw += w;
    }
  ASSERT_GT(sw, 1.0);
  ASSERT_GT(expect.x(), 20);  // the blob is well inside the crop
  ASSERT_LT(expect.x(), 140);
  ASSERT_GT(expect.y(), 20);
  ASSERT_LT(expect.y(), 100);
  EXPECT_NEAR(su / sw, expect.x(), 0.1);
  EXPECT_NEAR(sv / sw, expect.y(), 0.1);
  // Per-pixel lookup: the projector pixel reported for a camera pixel re-projects exactly.
  const int cu = 100, cv = 80;
  const size_t k = cv * 160 + cu;
  const Vector3d hp(hits[3 * k], hits[3 * k + 1], hits[3 * k + 2]);
  EXPECT_NEAR(hp.x(), 6.0, 1e-12);
  Eigen::Vector2d puv;
  ASSERT_TRUE(project_point(proj, T_wp.inverse() * hp, &puv));
  EXPECT_NEAR(uv[2 * k], puv.x(), 1e-9);
  EXPECT_NEAR(uv[2 * k + 1], puv.y(), 1e-9);
}

TEST(SimLight, OccludedPointsStayDark) {
  TestMesh m;
  m.box({6, -2, -1}, {6.2, 6, 4}, 3);
  m.box({5.0, 1.9, 1.4}, {5.05, 2.1, 1.6}, 4);  // a small plate between projector and wall
  const TriangleBvh bvh = m.build();
  Pinhole proj;
  proj.width = proj.height = 101;
  proj.K << 100, 0, 50, 0, 100, 50, 0, 0, 1;
  Pinhole cam = proj;
  Isometry3d T_pc = Isometry3d::Identity();
  T_pc.translation() << 0.3, 0, 0;  // camera 30 cm aside: sees the wall behind the plate's shadow
  std::vector<uint8_t> img(101 * 101, 255);
  std::vector<float> out(101 * 101);
  std::vector<uint32_t> el(101 * 101);
  LightSettings st;
  st.ambient = 0.0;
  st.supersample = 1;
  ASSERT_FALSE(render_light(bvh, projector_facing_wall(), proj, img.data(), T_pc, cam, st,
                            {out.data(), nullptr, el.data(), nullptr}));
  int dark_wall = 0, lit_wall = 0;
  for (size_t i = 0; i < out.size(); ++i)
    if (el[i] == 3) (out[i] < 0.01 ? dark_wall : lit_wall)++;
  EXPECT_GT(dark_wall, 10);  // the shadow of the plate
  EXPECT_GT(lit_wall, 5000);
  st.shadows = false;
  ASSERT_FALSE(render_light(bvh, projector_facing_wall(), proj, img.data(), T_pc, cam, st,
                            {out.data(), nullptr, el.data(), nullptr}));
  int dark_no_shadow = 0;  // what stays dark now is only wall outside the projector's image
  for (size_t i = 0; i < out.size(); ++i)
    if (el[i] == 3 && out[i] < 0.01) ++dark_no_shadow;
  EXPECT_LE(dark_no_shadow + 10, dark_wall);
}
