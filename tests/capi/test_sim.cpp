// SPDX-License-Identifier: Apache-2.0
// The simulation C API: ray caster, LiDAR, odometry and light model, with every error path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

// Box [1,3] x [-1,1] x [-1,1] as 12 triangles, element 5.
struct Box {
  std::vector<double> v;
  std::vector<uint32_t> t, e;
  Box() {
    for (int i = 0; i < 8; ++i) {
      v.push_back(i & 1 ? 3 : 1);
      v.push_back(i & 2 ? 1 : -1);
      v.push_back(i & 4 ? 1 : -1);
    }
    const uint32_t f[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                            2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    t.assign(f, f + 36);
    e.assign(12, 5);
  }
};

const double kI[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct Caster {
  bimproj_raycaster* rc = nullptr;
  Caster() {
    Box b;
    EXPECT_EQ(bimproj_raycaster_new(b.v.data(), 8, b.t.data(), 12, b.e.data(), &rc), BIMPROJ_OK);
  }
  ~Caster() { bimproj_raycaster_free(rc); }
};

}  // namespace

TEST(CApiSim, RaycasterHitsAndMisses) {
  Caster c;
  size_t nt = 0, nn = 0, depth = 0;
  ASSERT_EQ(bimproj_raycaster_stats(c.rc, &nt, &nn, &depth), BIMPROJ_OK);
  EXPECT_EQ(nt, 12u);
  const double o[3] = {0, 0, 0};
  const double d[6] = {2, 0, 0, -1, 0, 0};
  double t[2], n[6];
  uint32_t tri[2], el[2];
  ASSERT_EQ(bimproj_raycaster_cast(c.rc, o, d, 2, 0.0, INFINITY, t, tri, el, n), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(t[0], 1.0);
  EXPECT_EQ(el[0], 5u);
  EXPECT_EQ(n[0], -1.0);
  EXPECT_TRUE(std::isinf(t[1]));
  EXPECT_EQ(tri[1], BIMPROJ_NO_ELEMENT);
  EXPECT_EQ(el[1], BIMPROJ_NO_ELEMENT);
  const float df[3] = {1, 0.5f, 0};
  ASSERT_EQ(bimproj_raycaster_cast_f(c.rc, o, df, 1, 0.0, INFINITY, t, nullptr, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_NEAR(t[0], std::sqrt(1.25), 1e-7);
  ASSERT_EQ(bimproj_raycaster_set_brute_force(c.rc, 1), BIMPROJ_OK);
  ASSERT_EQ(bimproj_raycaster_cast(c.rc, o, d, 1, 0.0, INFINITY, t, nullptr, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(t[0], 1.0);
  const double from[6] = {0, 0, 0, 0, 2, 0}, to[6] = {5, 0, 0, 5, 2, 0};
  uint8_t blocked[2];
  ASSERT_EQ(bimproj_raycaster_segments_blocked(c.rc, from, to, 2, 1e-3, blocked), BIMPROJ_OK);
  EXPECT_EQ(blocked[0], 1);
  EXPECT_EQ(blocked[1], 0);
}

TEST(CApiSim, RaycasterBadInputChangesNothing) {
  Box b;
  bimproj_raycaster* rc = reinterpret_cast<bimproj_raycaster*>(0x1);
  EXPECT_EQ(bimproj_raycaster_new(b.v.data(), 8, b.t.data(), 0, nullptr, &rc), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(rc, nullptr);
  b.t[5] = 8;
  EXPECT_EQ(bimproj_raycaster_new(b.v.data(), 8, b.t.data(), 12, nullptr, &rc), BIMPROJ_E_OUT_OF_RANGE);
  b.t[5] = 3;
  b.v[4] = NAN;
  EXPECT_EQ(bimproj_raycaster_new(b.v.data(), 8, b.t.data(), 12, nullptr, &rc), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_raycaster_new(nullptr, 8, b.t.data(), 12, nullptr, &rc), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_raycaster_new(b.v.data(), 8, b.t.data(), 12, nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double line[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t t0[3] = {0, 1, 2};
  EXPECT_EQ(bimproj_raycaster_new(line, 3, t0, 1, nullptr, &rc), BIMPROJ_E_GEOMETRY);

  Caster c;
  const double o[3] = {0, 0, 0};
  const double d[6] = {1, 0, 0, 0, 0, 0};
  double t[2] = {-7, -7};
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, o, d, 2, 0.0, INFINITY, t, nullptr, nullptr, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(t[0], -7);  // nothing written
  EXPECT_NE(std::string(bimproj_raycaster_last_error(c.rc)).find("direction 1 is zero"), std::string::npos);
  const double dn[3] = {NAN, 0, 0};
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, o, dn, 1, 0.0, INFINITY, t, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, o, d, 1, -1.0, INFINITY, t, nullptr, nullptr, nullptr),
            BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, o, d, 1, 2.0, 1.0, t, nullptr, nullptr, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, o, d, 1, 0.0, NAN, t, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_raycaster_cast(c.rc, nullptr, d, 1, 0.0, 1.0, t, nullptr, nullptr, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_raycaster_cast(nullptr, o, d, 1, 0.0, 1.0, t, nullptr, nullptr, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_raycaster_set_brute_force(c.rc, 2), BIMPROJ_E_INVALID_ARGUMENT);
  uint8_t bl;
  EXPECT_EQ(bimproj_raycaster_segments_blocked(c.rc, o, dn, 1, 0.0, &bl), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_raycaster_segments_blocked(c.rc, o, d, 1, -1.0, &bl), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_STREQ(bimproj_raycaster_last_error(nullptr), "invalid handle (NULL)");
  bimproj_raycaster_free(nullptr);

  bimproj_site_map* m = nullptr;
  ASSERT_EQ(bimproj_site_map_new(&m), BIMPROJ_OK);
  EXPECT_EQ(bimproj_raycaster_new_from_site_map(m, &rc), BIMPROJ_E_STATE);
  EXPECT_EQ(rc, nullptr);
  ASSERT_EQ(bimproj_site_map_set_mesh(m, b.v.data(), 8, b.t.data(), 12, nullptr, nullptr, 0), BIMPROJ_E_NOT_FINITE);
  b.v[4] = -1;
  ASSERT_EQ(bimproj_site_map_set_mesh(m, b.v.data(), 8, b.t.data(), 12, nullptr, nullptr, 0), BIMPROJ_OK);
  ASSERT_EQ(bimproj_raycaster_new_from_site_map(m, &rc), BIMPROJ_OK);
  double t1;
  ASSERT_EQ(bimproj_raycaster_cast(rc, o, d, 1, 0.0, INFINITY, &t1, nullptr, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(t1, 1.0);
  bimproj_raycaster_free(rc);
  bimproj_site_map_free(m);
}

TEST(CApiSim, LidarProfilesSettingsAndScan) {
  bimproj_lidar* l = nullptr;
  EXPECT_EQ(bimproj_lidar_new("velodyne", &l), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(l, nullptr);
  EXPECT_EQ(bimproj_lidar_new(nullptr, &l), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_lidar_new("os1-128", &l), BIMPROJ_OK);
  size_t nb = 0, maxp = 0;
  int cols = 0;
  double rate = 0;
  ASSERT_EQ(bimproj_lidar_info(l, &nb, &cols, &rate, &maxp), BIMPROJ_OK);
  EXPECT_EQ(nb, 128u);
  EXPECT_EQ(cols, 1024);
  EXPECT_EQ(rate, 10.0);
  EXPECT_EQ(maxp, 128u * 1024u);
  double el[128];
  EXPECT_EQ(bimproj_lidar_beam_elevations(l, el, 64), BIMPROJ_E_BUFFER_TOO_SMALL);
  ASSERT_EQ(bimproj_lidar_beam_elevations(l, el, 128), BIMPROJ_OK);
  EXPECT_NEAR(el[127] - el[0], 45.0 * M_PI / 180, 1e-12);
  // Bad settings are refused and change nothing.
  EXPECT_EQ(bimproj_lidar_set_mode(l, 8, 10.0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_lidar_set_mode(l, 1024, 0.0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_lidar_set_range_noise(l, -0.01), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_lidar_set_range_noise(l, NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_lidar_set_dropout(l, 1.1), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_lidar_set_range_limits(l, 5.0, 1.0), BIMPROJ_E_OUT_OF_RANGE);
  const double unsorted[3] = {0.1, 0.0, 0.2};
  EXPECT_EQ(bimproj_lidar_set_beams(l, unsorted, 3), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_lidar_set_beams(l, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_lidar_info(l, &nb, &cols, &rate, &maxp), BIMPROJ_OK);
  EXPECT_EQ(nb, 128u);
  EXPECT_EQ(cols, 1024);
  // A 3-beam sensor at 64 columns inside the box, looking out from its middle.
  const double beams[3] = {-0.1, 0.0, 0.1};
  ASSERT_EQ(bimproj_lidar_set_beams(l, beams, 3), BIMPROJ_OK);
  ASSERT_EQ(bimproj_lidar_set_mode(l, 64, 20.0), BIMPROJ_OK);
  ASSERT_EQ(bimproj_lidar_set_range_noise(l, 0.0), BIMPROJ_OK);
  ASSERT_EQ(bimproj_lidar_set_range_limits(l, 0.1, 50.0), BIMPROJ_OK);
  Caster c;
  double T[16];
  std::memcpy(T, kI, sizeof T);
  T[3] = 2.0;  // origin (2, 0, 0): inside the box
  std::vector<float> pts(3 * 192), range(192);
  std::vector<int16_t> ring(192);
  std::vector<int32_t> toff(192);
  size_t n = 0;
  EXPECT_EQ(bimproj_lidar_scan(l, c.rc, T, T, 1, pts.data(), ring.data(), toff.data(), range.data(), nullptr, nullptr,
                               100, &n),
            BIMPROJ_E_BUFFER_TOO_SMALL);
  ASSERT_EQ(bimproj_lidar_scan(l, c.rc, T, T, 1, pts.data(), ring.data(), toff.data(), range.data(), nullptr, nullptr,
                               192, &n),
            BIMPROJ_OK);
  EXPECT_EQ(n, 192u);
  EXPECT_EQ(ring[1], 1);
  EXPECT_NEAR(range[1], 1.0, 1e-6);  // column 0, horizontal beam: the face x = 3, 1 m away
  EXPECT_EQ(toff[3], 781);           // 1 / (64 * 20 Hz) = 781.25 us
  double bad[16];
  std::memcpy(bad, kI, sizeof bad);
  bad[0] = 2.0;  // not rigid
  EXPECT_EQ(bimproj_lidar_scan(l, c.rc, bad, T, 1, pts.data(), nullptr, nullptr, nullptr, nullptr, nullptr, 192, &n),
            BIMPROJ_E_GEOMETRY);
  EXPECT_NE(std::string(bimproj_lidar_last_error(l)).find("T_world_lidar_start"), std::string::npos);
  EXPECT_EQ(bimproj_lidar_scan(l, nullptr, T, T, 1, pts.data(), nullptr, nullptr, nullptr, nullptr, nullptr, 192, &n),
            BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_lidar_free(l);
  bimproj_lidar_free(nullptr);
}

TEST(CApiSim, OdometryDrift) {
  bimproj_odometry* o = nullptr;
  EXPECT_EQ(bimproj_odometry_new(kI, 0.6, 0.0, &o), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_odometry_new(kI, NAN, 0.0, &o), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_odometry_new(nullptr, 0.0, 0.0, &o), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_odometry_new(kI, 0.1, 0.0, &o), BIMPROJ_OK);
  double T1[16], out[16], dist = 0;
  std::memcpy(T1, kI, sizeof T1);
  T1[3] = 1.0;
  ASSERT_EQ(bimproj_odometry_update(o, kI, T1, out, &dist), BIMPROJ_OK);
  EXPECT_NEAR(out[3], 1.1, 1e-12);
  EXPECT_NEAR(dist, 1.0, 1e-12);
  double bad[16];
  std::memcpy(bad, kI, sizeof bad);
  bad[5] = NAN;
  EXPECT_EQ(bimproj_odometry_update(o, kI, bad, out, nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_odometry_update(o, kI, T1, nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_odometry_free(o);
  bimproj_odometry_free(nullptr);
}

TEST(CApiSim, LightModelStateAndLookup) {
  bimproj_light* lm = nullptr;
  ASSERT_EQ(bimproj_light_new(&lm), BIMPROJ_OK);
  Caster c;
  const double K[9] = {10, 0, 4.5, 0, 10, 4.5, 0, 0, 1};
  std::vector<uint8_t> img(100, 255);
  std::vector<float> cam(100);
  // Projector at the origin looking along +x: optical z = world x, x = -y, y = -z.
  const double T_wp[16] = {0, 0, 1, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 1};
  EXPECT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 100, cam.data(), nullptr, nullptr, nullptr),
            BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_light_set_projector(lm, 0, 10, K, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  const double Kbad[9] = {-10, 0, 4.5, 0, 10, 4.5, 0, 0, 1};
  EXPECT_EQ(bimproj_light_set_projector(lm, 10, 10, Kbad, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_light_set_projector(lm, 10, 10, K, nullptr), BIMPROJ_OK);
  ASSERT_EQ(bimproj_light_set_camera(lm, 10, 10, K, kI), BIMPROJ_OK);
  EXPECT_EQ(bimproj_light_set_supersample(lm, 0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_light_set_ambient(lm, 2.0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_light_set_ambient(lm, NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_light_set_shadows(lm, 3), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_light_set_ambient(lm, 0.0), BIMPROJ_OK);
  EXPECT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 99, cam.data(), nullptr, nullptr, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  std::vector<double> uv(200), hits(300);
  ASSERT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 100, cam.data(), hits.data(), nullptr, uv.data()),
            BIMPROJ_OK);
  // Camera = projector: each camera pixel is lit by the same projector pixel, on the face x = 1.
  EXPECT_NEAR(cam[55], 1.0f, 1e-6);
  EXPECT_NEAR(uv[2 * 55], 5.0, 1e-9);
  EXPECT_NEAR(uv[2 * 55 + 1], 5.0, 1e-9);
  EXPECT_NEAR(hits[3 * 55], 1.0, 1e-12);
  bimproj_light_free(lm);
  bimproj_light_free(nullptr);
  EXPECT_STREQ(bimproj_light_last_error(nullptr), "invalid handle (NULL)");
}

TEST(CApiSim, LightModelCameraDistortion) {
  bimproj_light* lm = nullptr;
  ASSERT_EQ(bimproj_light_new(&lm), BIMPROJ_OK);
  Caster c;
  const double K[9] = {10, 0, 4.5, 0, 10, 4.5, 0, 0, 1};
  const double dist[5] = {0.12, -0.25, 0.0015, -0.001, 0.1};
  const double T_wp[16] = {0, 0, 1, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 1};
  EXPECT_EQ(bimproj_light_set_camera_distortion(lm, dist), BIMPROJ_E_STATE);
  ASSERT_EQ(bimproj_light_set_projector(lm, 10, 10, K, dist), BIMPROJ_OK);
  ASSERT_EQ(bimproj_light_set_camera(lm, 10, 10, K, kI), BIMPROJ_OK);
  const double nan5[5] = {0.1, NAN, 0, 0, 0};
  EXPECT_EQ(bimproj_light_set_camera_distortion(lm, nan5), BIMPROJ_E_NOT_FINITE);
  const double fold[5] = {-3.0, 0, 0, 0, 0};  // r (1 - 3 r^2) turns back inside the image
  EXPECT_EQ(bimproj_light_set_camera_distortion(lm, fold), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_light_last_error(lm)).find("no unique ray"), std::string::npos);
  std::vector<uint8_t> img(100, 255);
  std::vector<float> cam(100);
  std::vector<double> uv(200);
  // Still the ideal camera after the refused models: the distorted projector's pixel differs.
  ASSERT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 100, cam.data(), nullptr, nullptr, uv.data()), BIMPROJ_OK);
  EXPECT_GT(std::abs(uv[0] - 0.0) + std::abs(uv[1] - 0.0), 0.01);
  // Camera = projector, lens included: every camera pixel is lit by the very same projector pixel,
  // so the camera's rays are the exact inverse of the lens model the projector applies.
  ASSERT_EQ(bimproj_light_set_camera_distortion(lm, dist), BIMPROJ_OK);
  ASSERT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 100, cam.data(), nullptr, nullptr, uv.data()), BIMPROJ_OK);
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) {
      EXPECT_NEAR(uv[2 * (v * 10 + u)], u, 1e-6) << u << "," << v;
      EXPECT_NEAR(uv[2 * (v * 10 + u) + 1], v, 1e-6) << u << "," << v;
    }
  // set_camera puts the camera back to an ideal pinhole.
  ASSERT_EQ(bimproj_light_set_camera(lm, 10, 10, K, kI), BIMPROJ_OK);
  ASSERT_EQ(bimproj_light_render(lm, c.rc, T_wp, img.data(), 100, cam.data(), nullptr, nullptr, uv.data()), BIMPROJ_OK);
  EXPECT_GT(std::abs(uv[0]) + std::abs(uv[1]), 0.01);
  bimproj_light_free(lm);
}
