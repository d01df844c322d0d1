// SPDX-License-Identifier: Apache-2.0
// The re-localisation C API as an outside user links it: exact statuses on every error path,
// and a box room re-localised from a perturbed prior through the shared library.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

// Box room 6 x 4 x 2.8 m at (200, -50), inner faces with normals into the room.
void build_box(bimproj_site_map* m) {
  const double x0 = 200, y0 = -50, x1 = 206, y1 = -46, h = 2.8;
  struct Q {
    const char* guid;
    int label;
    double v[12];
  };
  const Q q[] = {
      {"s", BIMPROJ_LABEL_WALL, {x0, y0, 0, x1, y0, 0, x1, y0, h, x0, y0, h}},
      {"n", BIMPROJ_LABEL_WALL, {x1, y1, 0, x0, y1, 0, x0, y1, h, x1, y1, h}},
      {"w", BIMPROJ_LABEL_WALL, {x0, y1, 0, x0, y0, 0, x0, y0, h, x0, y1, h}},
      {"e", BIMPROJ_LABEL_WALL, {x1, y0, 0, x1, y1, 0, x1, y1, h, x1, y0, h}},
      {"f", BIMPROJ_LABEL_FLOOR, {x0, y0, 0, x0, y1, 0, x1, y1, 0, x1, y0, 0}},
      {"c", BIMPROJ_LABEL_CEILING, {x0, y0, h, x1, y0, h, x1, y1, h, x0, y1, h}},
  };
  // The rings above run clockwise seen from inside; reversed, every normal faces the room (the
  // side the LiDAR sees them from, which re-localisation requires).
  for (const auto& s : q) {
    double v[12];
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) v[3 * k + a] = s.v[3 * (3 - k) + a];
    ASSERT_EQ(bimproj_site_map_add_surface(m, s.guid, "", s.label, v, 4, nullptr, 0, 1e-6, nullptr), BIMPROJ_OK);
  }
}

// Points sampled on the box's faces, seen from the base at (203, -48) with yaw 0.3, base frame.
// n points from point(i, a, b, noise, p): p in the BIM frame from two uniform draws a, b in [0, 1)
// and noise() (1 cm sigma), returned in the frame of the base at (203, -48) with yaw 0.3
// (T_bim_base). One seeded generator, drawn in the same order for every caller.
template <class Point>
std::vector<float> scan_from_base(int n, double* T_bim_base, Point point) {
  const double xyz[3] = {203, -48, 0}, rpy[3] = {0, 0, 0.3};
  bimproj_transform_from_xyz_rpy(xyz, rpy, T_bim_base);
  double T_base_bim[16];
  bimproj_transform_inverse(T_bim_base, T_base_bim);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise_draw(0, 0.01);
  const auto noise = [&] { return noise_draw(rng); };
  std::vector<float> out;
  for (int i = 0; i < n; ++i) {
    double p[3];
    const double a = u(rng), b = u(rng);
    point(i, a, b, noise, p);
    double q[3];
    bimproj_transform_apply(T_base_bim, p, 1, q);
    out.insert(out.end(), {float(q[0]), float(q[1]), float(q[2])});
  }
  return out;
}

std::vector<float> box_scan(double* T_bim_base) {
  return scan_from_base(20000, T_bim_base, [](int i, double a, double b, auto noise, double* p) {
    switch (i % 6) {
      case 0: p[0] = 200 + 6 * a, p[1] = -50 + noise(), p[2] = 2.8 * b; break;
      case 1: p[0] = 200 + 6 * a, p[1] = -46 + noise(), p[2] = 2.8 * b; break;
      case 2: p[0] = 200 + noise(), p[1] = -50 + 4 * a, p[2] = 2.8 * b; break;
      case 3: p[0] = 206 + noise(), p[1] = -50 + 4 * a, p[2] = 2.8 * b; break;
      case 4: p[0] = 200 + 6 * a, p[1] = -50 + 4 * b, p[2] = noise(); break;
      default: p[0] = 200 + 6 * a, p[1] = -50 + 4 * b, p[2] = 2.8 + noise(); break;
    }
  });
}

TEST(RelocalizerCapi, ErrorPaths) {
  EXPECT_EQ(bimproj_relocalizer_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_relocalizer* rl = nullptr;
  ASSERT_EQ(bimproj_relocalizer_new(&rl), BIMPROJ_OK);
  EXPECT_EQ(bimproj_relocalizer_set_param(rl, "nope", 1), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_relocalizer_set_param(rl, "max_rms", std::nan("")), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_relocalizer_set_param(rl, "levels", 2.5), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_relocalizer_set_param(rl, nullptr, 1), BIMPROJ_E_INVALID_ARGUMENT);
  double v = 0;
  ASSERT_EQ(bimproj_relocalizer_get_param(rl, "levels", &v), BIMPROJ_OK);
  EXPECT_EQ(v, 3);
  EXPECT_EQ(bimproj_relocalizer_set_site_map(rl, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const float p[3] = {1, 2, 3};
  EXPECT_EQ(bimproj_relocalizer_run(rl, p, 1, I, nullptr), BIMPROJ_E_STATE);  // no site map
  EXPECT_NE(std::string(bimproj_relocalizer_last_error(rl)).find("site map"), std::string::npos);
  int outcome = -1;
  EXPECT_EQ(bimproj_relocalizer_verdict(rl, &outcome, nullptr), BIMPROJ_E_STATE);  // nothing ran
  double T[16], cov[36];
  EXPECT_EQ(bimproj_relocalizer_transform(rl, T), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_relocalizer_covariance(rl, cov, nullptr), BIMPROJ_E_STATE);

  // A site map with only a window: nothing to register to.
  bimproj_site_map* win = nullptr;
  ASSERT_EQ(bimproj_site_map_new(&win), BIMPROJ_OK);
  const double wv[] = {0, 0, 1, 1, 0, 1, 1, 0, 2, 0, 0, 2};
  ASSERT_EQ(bimproj_site_map_add_surface(win, "g", "IfcWindow", BIMPROJ_LABEL_WINDOW, wv, 4, nullptr, 0, 1e-6, nullptr),
            BIMPROJ_OK);
  EXPECT_EQ(bimproj_relocalizer_set_site_map(rl, win), BIMPROJ_E_STATE);
  bimproj_site_map_free(win);

  bimproj_site_map* box = nullptr;
  ASSERT_EQ(bimproj_site_map_new(&box), BIMPROJ_OK);
  build_box(box);
  ASSERT_EQ(bimproj_relocalizer_set_site_map(rl, box), BIMPROJ_OK);
  bimproj_site_map_free(box);  // the relocalizer keeps its own copy
  EXPECT_EQ(bimproj_relocalizer_run(rl, nullptr, 5, I, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double bad[16] = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(bimproj_relocalizer_run(rl, p, 1, bad, nullptr), BIMPROJ_E_GEOMETRY);
  // An empty scan runs and is refused with a reason: never a pose.
  ASSERT_EQ(bimproj_relocalizer_run(rl, nullptr, 0, I, &outcome), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_RELOC_NO_DATA);
  const char* why = nullptr;
  ASSERT_EQ(bimproj_relocalizer_verdict(rl, &outcome, &why), BIMPROJ_OK);
  EXPECT_NE(std::string(why).find("usable points"), std::string::npos);
  EXPECT_EQ(bimproj_relocalizer_transform(rl, T), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_relocalizer_estimate(rl, T), BIMPROJ_E_STATE);
  size_t n = 0;
  EXPECT_EQ(bimproj_relocalizer_surface_get(rl, 0, nullptr, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_relocalizer_degenerate_get(rl, 99, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_relocalizer_metrics(rl, nullptr, 0, &n), BIMPROJ_OK);
  EXPECT_EQ(n, size_t(BIMPROJ_RELOC_METRIC_COUNT));
  EXPECT_STREQ(bimproj_reloc_outcome_str(BIMPROJ_RELOC_DEGENERATE), "degenerate");
  EXPECT_EQ(bimproj_reloc_outcome_str(42), nullptr);
  bimproj_relocalizer_free(rl);
  bimproj_relocalizer_free(nullptr);
}

TEST(RelocalizerCapi, BoxRoomFromAPerturbedPrior) {
  bimproj_relocalizer* rl = nullptr;
  bimproj_site_map* box = nullptr;
  ASSERT_EQ(bimproj_relocalizer_new(&rl), BIMPROJ_OK);
  ASSERT_EQ(bimproj_site_map_new(&box), BIMPROJ_OK);
  build_box(box);
  ASSERT_EQ(bimproj_relocalizer_set_param(rl, "sensor_z", 0.4), BIMPROJ_OK);
  ASSERT_EQ(bimproj_relocalizer_set_site_map(rl, box), BIMPROJ_OK);
  double T_true[16];
  const std::vector<float> pts = box_scan(T_true);
  const double dxyz[3] = {0.2, -0.15, 0.02}, drpy[3] = {0.005, -0.004, 0.06};
  double D[16], prior[16];
  bimproj_transform_from_xyz_rpy(dxyz, drpy, D);
  bimproj_transform_compose(T_true, D, prior);
  int outcome = -1;
  ASSERT_EQ(bimproj_relocalizer_run(rl, pts.data(), pts.size() / 3, prior, &outcome), BIMPROJ_OK);
  const char* why = nullptr;
  bimproj_relocalizer_verdict(rl, &outcome, &why);
  ASSERT_EQ(outcome, BIMPROJ_RELOC_OK) << why;
  double T[16], angle = 0, dist = 0;
  ASSERT_EQ(bimproj_relocalizer_transform(rl, T), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_distance(T, T_true, &angle, &dist), BIMPROJ_OK);
  EXPECT_LT(dist, 0.001);
  EXPECT_LT(angle, 0.0005);
  double cov[36], ev[6];
  ASSERT_EQ(bimproj_relocalizer_covariance(rl, cov, ev), BIMPROJ_OK);
  for (int i = 0; i < 6; ++i) EXPECT_GT(cov[7 * i], 0) << i;
  for (int i = 1; i < 6; ++i) EXPECT_LE(ev[i - 1], ev[i]);
  size_t nd = 1;
  ASSERT_EQ(bimproj_relocalizer_degenerate_count(rl, &nd), BIMPROJ_OK);
  EXPECT_EQ(nd, 0u);
  size_t ns = 0;
  ASSERT_EQ(bimproj_relocalizer_surface_count(rl, &ns), BIMPROJ_OK);
  EXPECT_EQ(ns, 6u);  // every face reported, none flagged
  for (size_t i = 0; i < ns; ++i) {
    int flagged = 1;
    double mean = 1;
    ASSERT_EQ(bimproj_relocalizer_surface_get(rl, i, nullptr, nullptr, &mean, nullptr, &flagged), BIMPROJ_OK);
    EXPECT_EQ(flagged, 0);
    EXPECT_LT(std::fabs(mean), 0.002);
  }
  bimproj_site_map_free(box);
  bimproj_relocalizer_free(rl);
}

// As built, the south wall is 17 mm and the north wall 19 mm outside their drawn places (the
// mirrored house's seed 1: walls jittered up to 2 cm); the robot stands nearer the south wall,
// which gets three times the points. A pose that fits either wall leaves the other 36 mm off,
// and the prior, halfway, cannot choose: the library before this test refused such a scan
// ("as-built ambiguous: 2 poses 36 mm apart"), 15.5 mm off the truth. Halfway every surface is
// within the as-built tolerance: that pose is taken, 1 mm from the truth along y.
// The moved wall of the same room (north 5 cm out alone) is still named and not followed.
std::vector<float> as_built_scan(double south_out, double north_out, double* T_bim_base) {
  return scan_from_base(24000, T_bim_base, [&](int i, double a, double b, auto noise, double* p) {
    switch (i % 8) {
      case 1: p[0] = 200 + 6 * a, p[1] = -46 + north_out + noise(), p[2] = 2.8 * b; break;
      case 2: p[0] = 200 + noise(), p[1] = -50 + 4 * a, p[2] = 2.8 * b; break;
      case 3: p[0] = 206 + noise(), p[1] = -50 + 4 * a, p[2] = 2.8 * b; break;
      case 4: p[0] = 200 + 6 * a, p[1] = -50 + 4 * b, p[2] = noise(); break;
      case 5: p[0] = 200 + 6 * a, p[1] = -50 + 4 * b, p[2] = 2.8 + noise(); break;
      default: p[0] = 200 + 6 * a, p[1] = -50 - south_out + noise(), p[2] = 2.8 * b; break;
    }
  });
}

TEST(RelocalizerCapi, TwoOppositeWallsBothOutTakesThePoseBetweenThem) {
  bimproj_relocalizer* rl = nullptr;
  bimproj_site_map* box = nullptr;
  ASSERT_EQ(bimproj_relocalizer_new(&rl), BIMPROJ_OK);
  ASSERT_EQ(bimproj_site_map_new(&box), BIMPROJ_OK);
  build_box(box);
  ASSERT_EQ(bimproj_relocalizer_set_param(rl, "sensor_z", 0.4), BIMPROJ_OK);
  ASSERT_EQ(bimproj_relocalizer_set_site_map(rl, box), BIMPROJ_OK);
  struct Case {
    double south, north, want_dy;
    int flagged;
  };
  // Halfway the pose is (north - south) / 2 = 1 mm off along y; the moved wall's pose is exact.
  for (const Case& c : {Case{0.017, 0.019, 0.001, 0}, Case{0.0, 0.05, 0.0, 1}}) {
    double T_true[16];
    const std::vector<float> pts = as_built_scan(c.south, c.north, T_true);
    int outcome = -1;
    ASSERT_EQ(bimproj_relocalizer_run(rl, pts.data(), pts.size() / 3, T_true, &outcome), BIMPROJ_OK);
    const char* why = nullptr;
    bimproj_relocalizer_verdict(rl, &outcome, &why);
    ASSERT_EQ(outcome, BIMPROJ_RELOC_OK) << c.north << ": " << why;
    double T[16];
    ASSERT_EQ(bimproj_relocalizer_transform(rl, T), BIMPROJ_OK);
    EXPECT_NEAR(T[7] - T_true[7], c.want_dy, 0.002) << c.north;  // row-major: [7] is y
    size_t ns = 0;
    ASSERT_EQ(bimproj_relocalizer_surface_count(rl, &ns), BIMPROJ_OK);
    int flagged_total = 0;
    for (size_t i = 0; i < ns; ++i) {
      int flagged = 0;
      ASSERT_EQ(bimproj_relocalizer_surface_get(rl, i, nullptr, nullptr, nullptr, nullptr, &flagged), BIMPROJ_OK);
      flagged_total += flagged;
    }
    EXPECT_EQ(flagged_total, c.flagged) << c.north;
  }
  bimproj_site_map_free(box);
  bimproj_relocalizer_free(rl);
}

}  // namespace
