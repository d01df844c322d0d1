#include "render/projector_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace bimproj::render {

Error lens_from_arrays(int width, int height, const double* K, const double* dist, Lens* out) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                                                  " outside [1, 8192]");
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
  for (int it = 0; it < 50; ++it) {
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
    if (!(det > 1e-9)) return false;  // fold-over: no unique ray
    const double du = (d * ru - b * rv) / det, dv = (a * rv - b * ru) / det;
    u -= du;
    v -= dv;
    if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > 1e3 || std::abs(v) > 1e3) return false;
    if (std::abs(du) + std::abs(dv) < 1e-13) break;
  }
  double fu, fv;
  distort(l, u, v, &fu, &fv);
  if (std::abs(fu - xd) + std::abs(fv - yd) > 1e-10) return false;
  *x = u;
  *y = v;
  return true;
}

Error compute_remap(const Lens& l, int max_size, Remap* out) {
  const int W = l.width, H = l.height;
  std::vector<double> ray(static_cast<size_t>(W) * H * 2);
  std::vector<char> valid(static_cast<size_t>(W) * H, 0);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  size_t nvalid = 0;
  for (int v = 0; v < H; ++v) {
    // Warm start from the row's previous pixel: neighbours have nearly the same ray.
    double gx = (0 - l.cx) / l.fx, gy = (v - l.cy) / l.fy;
    for (int u = 0; u < W; ++u) {
      const double xd = (u - l.cx) / l.fx, yd = (v - l.cy) / l.fy;
      double x = gx, y = gy;
      bool ok = undistort(l, xd, yd, &x, &y);
      if (!ok) {  // retry from the distorted point itself
        x = xd;
        y = yd;
        ok = undistort(l, xd, yd, &x, &y);
      }
      const size_t i = static_cast<size_t>(v) * W + u;
      if (ok) {
        ray[2 * i] = x;
        ray[2 * i + 1] = y;
        valid[i] = 1;
        ++nvalid;
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
        gx = x;
        gy = y;
      }
    }
  }
  if (nvalid == 0) return make_error(BIMPROJ_E_GEOMETRY, "the distortion model sends no pixel a valid ray");
  // Ideal image at the output's focal length (same sampling density at the centre), covering
  // every pixel's ray plus a 2 px margin so bilinear sampling never reads past the edge.
  const double pad = 2.0;
  double s = 1.0;
  const double wx = (xmax - xmin) * l.fx + 2 * pad + 1, wy = (ymax - ymin) * l.fy + 2 * pad + 1;
  if (wx > max_size || wy > max_size) s = std::min(max_size / wx, max_size / wy);
  Remap r;
  r.fx = l.fx * s;
  r.fy = l.fy * s;
  r.width = std::max(1, static_cast<int>(std::ceil((xmax - xmin) * r.fx + 2 * pad + 1)));
  r.height = std::max(1, static_cast<int>(std::ceil((ymax - ymin) * r.fy + 2 * pad + 1)));
  r.width = std::min(r.width, max_size);
  r.height = std::min(r.height, max_size);
  r.cx = -xmin * r.fx + pad;
  r.cy = -ymin * r.fy + pad;
  r.uv.assign(static_cast<size_t>(W) * H * 2, -1.0f);
  for (size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    // Ideal pixel (OpenCV coordinates, centre at integer) -> texture coordinate (centre at +0.5).
    const double ui = ray[2 * i] * r.fx + r.cx, vi = ray[2 * i + 1] * r.fy + r.cy;
    r.uv[2 * i] = static_cast<float>((ui + 0.5) / r.width);
    r.uv[2 * i + 1] = static_cast<float>((vi + 0.5) / r.height);
  }
  *out = std::move(r);
  return Error::ok();
}

}  // namespace bimproj::render
