// SPDX-License-Identifier: Apache-2.0
#include "sim/light.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace bimproj::sim {

namespace {

// Largest image side of the simulated projector and camera [px] (the message spells the value).
constexpr int kMaxImageSidePx = 16384;
// unproject_pixel's Newton iteration (as render::undistort's): a step cap, the smallest Jacobian
// determinant taken as no fold-over, the normalised coordinate beyond which it has diverged,
// the step size that ends it, and the largest residual a converged inverse may leave.
constexpr int kUnprojectMaxIterations = 50;
constexpr double kMinJacobianDet = 1e-9;
constexpr double kMaxNormalisedCoord = 1e3;
constexpr double kConvergedStep = 1e-14;
constexpr double kMaxResidual = 1e-10;

}  // namespace

Error pinhole_validate(const Pinhole& p, bool allow_distortion) {
  if (p.width <= 0 || p.height <= 0 || p.width > kMaxImageSidePx || p.height > kMaxImageSidePx)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "image size must be in [1, 16384] px");
  if (!p.K.allFinite()) return make_error(BIMPROJ_E_NOT_FINITE, "intrinsics are NaN or infinite");
  if (!(p.K(0, 0) > 0.0) || !(p.K(1, 1) > 0.0) || p.K(1, 0) != 0.0 || p.K(2, 0) != 0.0 || p.K(2, 1) != 0.0 ||
      p.K(2, 2) != 1.0)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "K must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  for (double d : p.distortion) {
    if (!std::isfinite(d)) return make_error(BIMPROJ_E_NOT_FINITE, "distortion is NaN or infinite");
    if (d != 0.0 && !allow_distortion)
      return make_error(BIMPROJ_E_UNSUPPORTED, "the camera model is an ideal pinhole: distortion must be zero");
  }
  return Error::ok();
}

bool project_point(const Pinhole& p, const Eigen::Vector3d& x, Eigen::Vector2d* uv) {
  if (!(x.z() > 0.0)) return false;
  const double a = x.x() / x.z(), b = x.y() / x.z();
  const double* k = p.distortion;
  const double r2 = a * a + b * b;
  const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  const double xd = a * radial + 2.0 * k[2] * a * b + k[3] * (r2 + 2.0 * a * a);
  const double yd = b * radial + k[2] * (r2 + 2.0 * b * b) + 2.0 * k[3] * a * b;
  (*uv) << p.K(0, 0) * xd + p.K(0, 1) * yd + p.K(0, 2), p.K(1, 1) * yd + p.K(1, 2);
  return true;
}

namespace {

void distort_normalised(const double* k, double a, double b, double* xd, double* yd) {
  const double r2 = a * a + b * b;
  const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  *xd = a * radial + 2.0 * k[2] * a * b + k[3] * (r2 + 2.0 * a * a);
  *yd = b * radial + k[2] * (r2 + 2.0 * b * b) + 2.0 * k[3] * a * b;
}

}  // namespace

bool unproject_pixel(const Pinhole& p, double u, double v, Eigen::Vector2d* xy) {
  const double* k = p.distortion;
  const double yd = (v - p.K(1, 2)) / p.K(1, 1), xd = (u - p.K(0, 2) - p.K(0, 1) * yd) / p.K(0, 0);
  double a = xd, b = yd;
  for (int it = 0; it < kUnprojectMaxIterations; ++it) {
    double fa, fb;
    distort_normalised(k, a, b, &fa, &fb);
    const double ra = fa - xd, rb = fb - yd;
    const double r2 = a * a + b * b;
    const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    const double dr = k[0] + r2 * (2.0 * k[1] + 3.0 * k[4] * r2);
    const double j00 = radial + 2.0 * a * a * dr + 2.0 * k[2] * b + 6.0 * k[3] * a;
    const double j01 = 2.0 * a * b * dr + 2.0 * k[2] * a + 2.0 * k[3] * b;
    const double j11 = radial + 2.0 * b * b * dr + 6.0 * k[2] * b + 2.0 * k[3] * a;
    const double det = j00 * j11 - j01 * j01;
    if (!(det > kMinJacobianDet)) return false;
    const double da = (j11 * ra - j01 * rb) / det, db = (j00 * rb - j01 * ra) / det;
    a -= da;
    b -= db;
    if (!std::isfinite(a) || !std::isfinite(b) || std::abs(a) > kMaxNormalisedCoord ||
        std::abs(b) > kMaxNormalisedCoord)
      return false;
    if (std::abs(da) + std::abs(db) < kConvergedStep) break;
  }
  double fa, fb;
  distort_normalised(k, a, b, &fa, &fb);
  if (std::abs(fa - xd) + std::abs(fb - yd) > kMaxResidual) return false;
  *xy << a, b;
  return true;
}

Error pinhole_check_invertible(const Pinhole& p) {
  Eigen::Vector2d xy;
  for (int j = 0; j <= p.height; ++j)
    for (int i = 0; i <= p.width; ++i)
      if ((j == 0 || j == p.height || i == 0 || i == p.width) && !unproject_pixel(p, i - 0.5, j - 0.5, &xy))
        return make_error(BIMPROJ_E_INVALID_ARGUMENT, "distortion has no unique ray at pixel corner (" +
                                                          std::to_string(i) + ", " + std::to_string(j) + ")");
  return Error::ok();
}

namespace {

// Stratified jitter from a hash of the pixel and sub-sample: a regular sub-grid would quantise
// every pixel along a straight edge the same way (a bias of up to 1/(2n) px in the edge position);
// jitter makes the per-pixel errors independent and zero-mean, so they average out along edges.
double jitter(uint32_t u, uint32_t v, uint32_t k) {
  uint64_t x = (static_cast<uint64_t>(u) << 40) ^ (static_cast<uint64_t>(v) << 20) ^ k;
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
}

double sample_bilinear(const uint8_t* img, int w, int h, double u, double v) {
  // Pixel centres at integer coordinates; outside the image the projector emits nothing.
  if (!(u > -0.5 && v > -0.5 && u < w - 0.5 && v < h - 0.5)) return 0.0;
  const double fu = std::floor(u), fv = std::floor(v);
  const int u0 = static_cast<int>(fu), v0 = static_cast<int>(fv);
  const double au = u - fu, av = v - fv;
  auto px = [&](int x, int y) -> double {
    x = x < 0 ? 0 : (x >= w ? w - 1 : x);
    y = y < 0 ? 0 : (y >= h ? h - 1 : y);
    return img[static_cast<size_t>(y) * w + x];
  };
  return ((1 - au) * (1 - av) * px(u0, v0) + au * (1 - av) * px(u0 + 1, v0) + (1 - au) * av * px(u0, v0 + 1) +
          au * av * px(u0 + 1, v0 + 1)) /
         255.0;
}

Error check_light_inputs(const Pinhole& proj, const uint8_t* pimg, const Pinhole& cam, const LightSettings& st,
                         const LightOutputs& out) {
  if (!out.image || !pimg) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "image buffers are NULL");
  if (auto e = pinhole_validate(proj, true)) {
    e.message = "projector: " + e.message;
    return e;
  }
  if (auto e = pinhole_validate(cam, true)) {
    e.message = "camera: " + e.message;
    return e;
  }
  if (st.supersample < 1 || st.supersample > kMaxSupersample)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "supersample must be in [1, 16]");
  if (!std::isfinite(st.ambient) || !(st.ambient >= 0.0 && st.ambient <= 1.0))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "ambient must be in [0, 1]");
  if (!std::isfinite(st.shadow_tol) || !(st.shadow_tol >= 0.0))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "shadow tolerance must be >= 0");
  return Error::ok();
}

}  // namespace

Error render_light(const TriangleBvh& bvh, const Eigen::Isometry3d& T_wp, const Pinhole& proj, const uint8_t* pimg,
                   const Eigen::Isometry3d& T_pc, const Pinhole& cam, const LightSettings& st,
                   const LightOutputs& out) {
  if (auto e = check_light_inputs(proj, pimg, cam, st, out)) return e;

  const Eigen::Isometry3d T_wc = T_wp * T_pc, T_pw = T_wp.inverse();
  const Eigen::Vector3d c_w = T_wc.translation(), p_w = T_wp.translation();
  // Camera rays at every pixel corner (normalised x/z, y/z), through its lens.
  const int gw = cam.width + 1;
  std::vector<double> corner(static_cast<size_t>(gw) * (cam.height + 1) * 2);
  for (int j = 0; j <= cam.height; ++j)
    for (int i = 0; i < gw; ++i) {
      Eigen::Vector2d xy;
      if (!unproject_pixel(cam, i - 0.5, j - 0.5, &xy))
        return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera: distortion has no unique ray at pixel corner (" +
                                                          std::to_string(i) + ", " + std::to_string(j) + ")");
      const size_t q = 2 * (static_cast<size_t>(j) * gw + i);
      corner[q] = xy.x();
      corner[q + 1] = xy.y();
    }
  // Ray of the camera point (u + fu - 0.5, v + fv - 0.5), fu, fv in [0, 1] inside pixel (u, v).
  auto cam_ray = [&](int u, int v, double fu, double fv) -> Eigen::Vector3d {
    const size_t q = 2 * (static_cast<size_t>(v) * gw + u), r = q + 2 * static_cast<size_t>(gw);
    const double x =
        (1 - fv) * ((1 - fu) * corner[q] + fu * corner[q + 2]) + fv * ((1 - fu) * corner[r] + fu * corner[r + 2]);
    const double y = (1 - fv) * ((1 - fu) * corner[q + 1] + fu * corner[q + 3]) +
                     fv * ((1 - fu) * corner[r + 1] + fu * corner[r + 3]);
    return (T_wc.linear() * Eigen::Vector3d(x, y, 1.0)).normalized();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int n = st.supersample;
  const double inv_n2 = 1.0 / (n * n);
  RayHit hit, shadow;

  // Light arriving at world point x: projector value at its pixel, 0 when shadowed or outside.
  auto light_at = [&](const Eigen::Vector3d& x, Eigen::Vector2d* uv) -> double {
    if (!project_point(proj, T_pw * x, uv)) return -1.0;
    if (st.shadows) {
      const Eigen::Vector3d to = x - p_w;
      const double dist = to.norm();
      if (dist > 0.0 && bvh.intersect(p_w, to / dist, 0.0, dist - st.shadow_tol, &shadow)) return -1.0;
    }
    return sample_bilinear(pimg, proj.width, proj.height, uv->x(), uv->y());
  };

  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const size_t idx = static_cast<size_t>(v) * cam.width + u;
      double acc = 0.0;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const uint32_t k = static_cast<uint32_t>(2 * (j * n + i));
          const double ju = n > 1 ? jitter(u, v, k) : 0.5, jv = n > 1 ? jitter(u, v, k + 1) : 0.5;
          const Eigen::Vector3d d = cam_ray(u, v, (i + ju) / n, (j + jv) / n);
          double val = st.ambient;
          if (bvh.intersect(c_w, d, 0.0, std::numeric_limits<double>::infinity(), &hit)) {
            Eigen::Vector2d uv;
            const double l = light_at(c_w + hit.t * d, &uv);
            if (l > 0.0) val = st.ambient + (1.0 - st.ambient) * l;
          }
          acc += val;
        }
      }
      out.image[idx] = static_cast<float>(acc * inv_n2);
      if (out.hit_points || out.elements || out.projector_uv) {
        // The exact ray of the pixel centre (the geometry outputs are for tests and pictures).
        Eigen::Vector2d xy;
        const Eigen::Vector3d d =
            unproject_pixel(cam, u, v, &xy)
                ? Eigen::Vector3d((T_wc.linear() * Eigen::Vector3d(xy.x(), xy.y(), 1.0)).normalized())
                : cam_ray(u, v, 0.5, 0.5);
        const bool h = bvh.intersect(c_w, d, 0.0, std::numeric_limits<double>::infinity(), &hit);
        const Eigen::Vector3d x = c_w + hit.t * d;
        if (out.hit_points)
          for (int k = 0; k < 3; ++k) out.hit_points[3 * idx + k] = h ? x[k] : nan;
        if (out.elements) out.elements[idx] = h ? hit.element : kNoElement;
        if (out.projector_uv) {
          Eigen::Vector2d uv(nan, nan);
          if (!h || light_at(x, &uv) < 0.0) uv << nan, nan;
          out.projector_uv[2 * idx] = uv.x();
          out.projector_uv[2 * idx + 1] = uv.y();
        }
      }
    }
  }
  return Error::ok();
}

}  // namespace bimproj::sim
