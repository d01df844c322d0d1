// SPDX-License-Identifier: Apache-2.0
#include "geometry/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "geometry/tolerances.hpp"

namespace bimproj {

Error validate_polygon(const Polygon3& poly) {
  if (poly.vertices.size() < 3) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "polygon needs at least 3 vertices");
  if (poly.ring_start.empty() || poly.ring_start[0] != 0)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "first ring must start at vertex 0");
  for (size_t k = 0; k < poly.ring_count(); ++k) {
    const size_t b = poly.ring_begin(k), e = poly.ring_end(k);
    if (e > poly.vertices.size() || b >= e || e - b < 3)
      return make_error(BIMPROJ_E_INVALID_ARGUMENT,
                        "ring " + std::to_string(k) + " has fewer than 3 vertices or bad start");
  }
  for (const auto& v : poly.vertices)
    if (!v.allFinite()) return make_error(BIMPROJ_E_NOT_FINITE, "polygon vertex is NaN or infinite");
  return Error::ok();
}

Eigen::Vector3d newell_normal(const std::vector<Eigen::Vector3d>& v, size_t begin, size_t end) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  // Relative to the first vertex: IFC coordinates can be 1e5 m from the origin, and the
  // cross products of raw coordinates would cancel catastrophically.
  const Eigen::Vector3d o = v[begin];
  for (size_t i = begin; i < end; ++i) {
    const Eigen::Vector3d a = v[i] - o;
    const Eigen::Vector3d b = v[i + 1 < end ? i + 1 : begin] - o;
    n += a.cross(b);
  }
  return n;
}

namespace {

// A polygon's area counts as zero below kMinAreaM2, or below kMinAreaOfExtent2 of its extent
// squared (a sliver of collinear vertices, at any scale).
constexpr double kMinAreaM2 = 1e-12;
constexpr double kMinAreaOfExtent2 = 1e-9;

}  // namespace

Error fit_polygon_plane(const Polygon3& poly, double tol, Plane* plane, double* area) {
  if (auto e = validate_polygon(poly)) return e;
  const Eigen::Vector3d n = newell_normal(poly.vertices, poly.ring_begin(0), poly.ring_end(0));
  const double a = 0.5 * n.norm();
  double extent = 0.0;
  const Eigen::Vector3d o = poly.vertices[0];
  for (const auto& v : poly.vertices) extent = std::max(extent, (v - o).norm());
  if (!(a > kMinAreaM2) || a < kMinAreaOfExtent2 * extent * extent)
    return make_error(BIMPROJ_E_GEOMETRY, "polygon has zero area (collinear or repeated vertices)");
  Plane p;
  p.normal = n / n.norm();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t i = poly.ring_begin(0); i < poly.ring_end(0); ++i) c += poly.vertices[i] - o;
  c /= double(poly.ring_end(0) - poly.ring_begin(0));
  p.offset = p.normal.dot(c + o);
  for (const auto& v : poly.vertices) {
    const double d = std::abs(p.signed_distance(v));
    if (d > tol)
      return make_error(BIMPROJ_E_GEOMETRY,
                        "polygon is not planar: a vertex is " + std::to_string(d) + " m off its plane");
  }
  *plane = p;
  if (area) *area = a;
  return Error::ok();
}

void plane_basis(const Eigen::Vector3d& n, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d ref =
      std::abs(n.z()) < kHelperAxisMaxAbsZ ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  *u = ref.cross(n).normalized();
  *v = n.cross(*u);
}

namespace {

double dist_point_segment_2d(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

double distance_to_polygon(const Polygon3& poly, const Plane& plane, const Eigen::Vector3d& p) {
  Eigen::Vector3d u, v;
  plane_basis(plane.normal, &u, &v);
  const Eigen::Vector3d o = poly.vertices[0];
  auto to2 = [&](const Eigen::Vector3d& x) { return Eigen::Vector2d((x - o).dot(u), (x - o).dot(v)); };
  const Eigen::Vector2d q = to2(p);
  const double h = plane.signed_distance(p);
  bool inside = false;
  double edge = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < poly.ring_count(); ++k) {
    const size_t b = poly.ring_begin(k), e = poly.ring_end(k);
    for (size_t i = b; i < e; ++i) {
      const Eigen::Vector2d a2 = to2(poly.vertices[i]);
      const Eigen::Vector2d b2 = to2(poly.vertices[i + 1 < e ? i + 1 : b]);
      // Even-odd rule over all rings: holes flip "inside" back off.
      if ((a2.y() > q.y()) != (b2.y() > q.y())) {
        const double x = a2.x() + (q.y() - a2.y()) * (b2.x() - a2.x()) / (b2.y() - a2.y());
        if (q.x() < x) inside = !inside;
      }
      edge = std::min(edge, dist_point_segment_2d(q, a2, b2));
    }
  }
  if (inside) return std::abs(h);
  return std::sqrt(h * h + edge * edge);
}

}  // namespace bimproj
