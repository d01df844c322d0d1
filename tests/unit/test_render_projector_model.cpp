// SPDX-License-Identifier: Apache-2.0
// The renderer's lens model: the Newton inverse of the OpenCV distortion, and the warp grid's
// interpolation against the exact per-pixel map (the grid must not eat the 0.5 px budget).
#include <gtest/gtest.h>

#include <cmath>

#include "render/projector_model.hpp"

using bimproj::render::Lens;
using bimproj::render::Remap;

namespace {

Lens lens(double k1, double k2, double p1, double p2, double k3) {
  const double K[9] = {800, 0, 643.25, 0, 790, 397.5, 0, 0, 1};
  const double d[5] = {k1, k2, p1, p2, k3};
  Lens l;
  EXPECT_FALSE(bimproj::render::lens_from_arrays(1280, 800, K, d, &l));
  return l;
}

}  // namespace

TEST(RenderProjectorModel, UndistortInvertsDistort) {
  const Lens l = lens(-0.18, 0.05, 0.0015, -0.002, -0.004);
  for (double x = -0.85; x <= 0.85; x += 0.05)
    for (double y = -0.55; y <= 0.55; y += 0.05) {
      double xd, yd, u = 0, v = 0;
      bimproj::render::distort(l, x, y, &xd, &yd);
      u = xd;
      v = yd;
      ASSERT_TRUE(bimproj::render::undistort(l, xd, yd, &u, &v)) << x << " " << y;
      EXPECT_NEAR(u, x, 1e-10);
      EXPECT_NEAR(v, y, 1e-10);
    }
}

TEST(RenderProjectorModel, FoldOverIsRefused) {
  // Strong barrel: r_d(r) = r (1 - 0.5 r^2) peaks at r = 0.816 (r_d = 0.544); beyond, no ray.
  const Lens l = lens(-0.5, 0, 0, 0, 0);
  double u = 0.7, v = 0.0;
  EXPECT_FALSE(bimproj::render::undistort(l, 0.7, 0.0, &u, &v));
  u = 0.3;
  v = 0.0;
  EXPECT_TRUE(bimproj::render::undistort(l, 0.3, 0.0, &u, &v));
}

TEST(RenderProjectorModel, WarpGridCostsAtMostAFifthOfTheBudget) {
  const Lens l = lens(-0.18, 0.05, 0.0015, -0.002, -0.004);
  Remap r;
  ASSERT_FALSE(bimproj::render::compute_remap(l, 8192, &r));
  EXPECT_GT(r.width, l.width);
  EXPECT_GT(r.height, l.height);
  EXPECT_EQ(r.triangles.size(), static_cast<size_t>(r.cells_u) * r.cells_v * 6);  // every cell has rays
  const int nu = r.cells_u + 1;
  double worst = 0;
  for (int v = 0; v < l.height; v += 3)
    for (int u = 0; u < l.width; u += 3) {
      // Bilinear interpolation of the node coordinates, as the GPU does across a cell's two
      // triangles (for a near-affine cell the two agree).
      const double gu = (u + 0.5) / r.step, gv = (v + 0.5) / r.step;
      const int i = std::min(static_cast<int>(gu), r.cells_u - 1), j = std::min(static_cast<int>(gv), r.cells_v - 1);
      const double a = gu - i, b = gv - j;
      auto node = [&](int ii, int jj, int c) { return static_cast<double>(r.nodes[4 * (jj * nu + ii) + 2 + c]); };
      double st[2];
      for (int c = 0; c < 2; ++c)
        st[c] = (1 - a) * (1 - b) * node(i, j, c) + a * (1 - b) * node(i + 1, j, c) + (1 - a) * b * node(i, j + 1, c) +
                a * b * node(i + 1, j + 1, c);
      double s, t;
      ASSERT_TRUE(bimproj::render::remap_exact(l, r, u, v, &s, &t));
      worst = std::max(worst, std::hypot((st[0] - s) * r.width, (st[1] - t) * r.height));
    }
  EXPECT_LT(worst, 0.1) << "grid interpolation error [ideal px]";  // measured 0.057 for this strong lens
}

TEST(RenderProjectorModel, BadLens) {
  Lens l;
  const double K[9] = {800, 0, 640, 0, 800, 400, 0, 0, 1};
  EXPECT_EQ(bimproj::render::lens_from_arrays(0, 10, K, nullptr, &l).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj::render::lens_from_arrays(10, 10, nullptr, nullptr, &l).status, BIMPROJ_E_INVALID_ARGUMENT);
  const double d[5] = {0, 0, INFINITY, 0, 0};
  EXPECT_EQ(bimproj::render::lens_from_arrays(10, 10, K, d, &l).status, BIMPROJ_E_NOT_FINITE);
}
