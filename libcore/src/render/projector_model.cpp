// SPDX-License-Identifier: Apache-2.0
#include "render/projector_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace bimproj::render {

namespace {

// undistort's Newton iteration: a step cap (it converges in a few where it converges at all),
// the smallest Jacobian determinant taken as no fold-over, the normalised coordinate beyond
// which it has diverged (a ray 1000 x off-axis), the step size that ends it, and the largest
// residual a converged inverse may leave (normalised units; 1e-10 is ~1e-7 px at f = 1000 px).
constexpr int kUndistortMaxIterations = 50;
constexpr double kMinJacobianDet = 1e-9;
constexpr double kMaxNormalisedCoord = 1e3;
constexpr double kConvergedStep = 1e-13;
constexpr double kMaxResidual = 1e-10;
// Margin of the ideal image beyond every node's ray, so bilinear sampling never reads past its edge [px].
constexpr double kRemapPadPx = 2.0;

}  // namespace

Error lens_from_arrays(int width, int height, const double* K, const double* dist, Lens* out) {
  if (width < 1 || height < 1 || width > kMaxImageSidePx || height > kMaxImageSidePx)
    return make_error(BIMPROJ_E_OUT_OF_RANGE,
                      "image size " + std::to_string(width) + "x" + std::to_string(height) + " outside [1, 8192]");
  if (!K) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "K is NULL");
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(K[i])) return make_error(BIMPROJ_E_NOT_FINITE, "K is NaN or infinite");
  if (K[1] != 0.0 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "K must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  if (!(K[0] > 0.0 && K[4] > 0.0)) return make_error(BIMPROJ_E_OUT_OF_RANGE, "fx and fy must be > 0");
  Lens l;
  l.width = width;
  l.height = height;
  l.fx = K[0];
  l.fy = K[4];
  l.cx = K[2];
  l.cy = K[5];
  if (dist) {
    for (int i = 0; i < 5; ++i) {
      if (!std::isfinite(dist[i])) return make_error(BIMPROJ_E_NOT_FINITE, "distortion is NaN or infinite");
      l.dist[i] = dist[i];
    }
  }
  *out = l;
  return Error::ok();
}

void distort(const Lens& l, double x, double y, double* xd, double* yd) {
  const double k1 = l.dist[0], k2 = l.dist[1], p1 = l.dist[2], p2 = l.dist[3], k3 = l.dist[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  *xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  *yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

bool undistort(const Lens& l, double xd, double yd, double* x, double* y) {
  const double k1 = l.dist[0], k2 = l.dist[1], p1 = l.dist[2], p2 = l.dist[3], k3 = l.dist[4];
  double u = *x, v = *y;
  // Newton rather than OpenCV's fixed-point loop: it converges to 1e-12 in a few steps even
  // at strongly distorted image corners, where the remap must be as exact as the test's 0.5 px.
  for (int it = 0; it < kUndistortMaxIterations; ++it) {
    double fu, fv;
    distort(l, u, v, &fu, &fv);
    const double ru = fu - xd, rv = fv - yd;
    const double r2 = u * u + v * v;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d r2
    const double a = radial + 2.0 * u * u * dr + 2.0 * p1 * v + 6.0 * p2 * u;
    const double b = 2.0 * u * v * dr + 2.0 * p1 * u + 2.0 * p2 * v;
    const double d = radial + 2.0 * v * v * dr + 6.0 * p1 * v + 2.0 * p2 * u;
    const double det = a * d - b * b;
    if (!(det > kMinJacobianDet)) return false;  // fold-over: no unique ray
    const double du = (d * ru - b * rv) / det, dv = (a * rv - b * ru) / det;
    u -= du;
    v -= dv;
    if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > kMaxNormalisedCoord ||
        std::abs(v) > kMaxNormalisedCoord)
      return false;
    if (std::abs(du) + std::abs(dv) < kConvergedStep) break;
  }
  double fu, fv;
  distort(l, u, v, &fu, &fv);
  if (std::abs(fu - xd) + std::abs(fv - yd) > kMaxResidual) return false;
  *x = u;
  *y = v;
  return true;
}

bool remap_exact(const Lens& l, const Remap& r, double u, double v, double* s, double* t) {
  const double xd = (u - l.cx) / l.fx, yd = (v - l.cy) / l.fy;
  double x = xd, y = yd;
  if (!undistort(l, xd, yd, &x, &y)) return false;
  // Ideal pixel (OpenCV coordinates, centre at integer) -> texture coordinate (centre at +0.5).
  *s = (x * r.fx + r.cx + 0.5) / r.width;
  *t = (y * r.fy + r.cy + 0.5) / r.height;
  return true;
}

Error compute_remap(const Lens& l, int max_size, Remap* out) {
  Remap r;
  const int W = l.width, H = l.height, S = r.step;
  // Nodes on pixel edges: -0.5 .. W - 0.5 in OpenCV pixel coordinates.
  const int nu = (W + S - 1) / S + 1, nv = (H + S - 1) / S + 1;
  auto node_u = [&](int i) { return std::min(-0.5 + i * S, W - 0.5); };
  auto node_v = [&](int j) { return std::min(-0.5 + j * S, H - 0.5); };
  std::vector<double> ray(static_cast<size_t>(nu) * nv * 2);
  std::vector<char> valid(static_cast<size_t>(nu) * nv, 0);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  size_t nvalid = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double xd = (node_u(i) - l.cx) / l.fx, yd = (node_v(j) - l.cy) / l.fy;
      double x = xd, y = yd;
      if (!undistort(l, xd, yd, &x, &y)) continue;
      const size_t k = static_cast<size_t>(j) * nu + i;
      ray[2 * k] = x;
      ray[2 * k + 1] = y;
      valid[k] = 1;
      ++nvalid;
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
    }
  if (nvalid == 0) return make_error(BIMPROJ_E_GEOMETRY, "the distortion model sends no pixel a valid ray");
  // Ideal image at the output's focal length (same sampling density at the centre), covering
  // every node's ray (the grid includes the image border) plus a 2 px margin so bilinear
  // sampling never reads past the edge.
  const double pad = kRemapPadPx;
  double sc = 1.0;
  const double wx = (xmax - xmin) * l.fx + 2 * pad + 1, wy = (ymax - ymin) * l.fy + 2 * pad + 1;
  if (wx > max_size || wy > max_size) sc = std::min(max_size / wx, max_size / wy);
  r.fx = l.fx * sc;
  r.fy = l.fy * sc;
  r.width = std::min(max_size, std::max(1, static_cast<int>(std::ceil((xmax - xmin) * r.fx + 2 * pad + 1))));
  r.height = std::min(max_size, std::max(1, static_cast<int>(std::ceil((ymax - ymin) * r.fy + 2 * pad + 1))));
  r.cx = -xmin * r.fx + pad;
  r.cy = -ymin * r.fy + pad;
  r.nodes.assign(static_cast<size_t>(nu) * nv * 4, -1.0f);
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const size_t k = static_cast<size_t>(j) * nu + i;
      // Not flipped: output row v is GL row v (see the projection in gl_renderer.cpp).
      r.nodes[4 * k] = static_cast<float>(2.0 * (node_u(i) + 0.5) / W - 1.0);
      r.nodes[4 * k + 1] = static_cast<float>(2.0 * (node_v(j) + 0.5) / H - 1.0);
      if (!valid[k]) continue;
      r.nodes[4 * k + 2] = static_cast<float>((ray[2 * k] * r.fx + r.cx + 0.5) / r.width);
      r.nodes[4 * k + 3] = static_cast<float>((ray[2 * k + 1] * r.fy + r.cy + 0.5) / r.height);
    }
  // Cells with a node the lens cannot serve stay background (a fold-over at the rim of an
  // extreme model), rather than interpolating to a wrong place.
  r.cells_u = nu - 1;
  r.cells_v = nv - 1;
  r.cell_valid.assign(static_cast<size_t>(r.cells_u) * r.cells_v, 0);
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i) {
      const uint32_t a = static_cast<uint32_t>(j * nu + i), b = a + 1, c = a + nu, d = c + 1;
      if (!(valid[a] && valid[b] && valid[c] && valid[d])) continue;
      r.cell_valid[static_cast<size_t>(j) * r.cells_u + i] = 1;
      const uint32_t t[6] = {a, b, d, a, d, c};
      r.triangles.insert(r.triangles.end(), t, t + 6);
    }
  *out = std::move(r);
  return Error::ok();
}

}  // namespace bimproj::render
