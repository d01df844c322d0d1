// SPDX-License-Identifier: Apache-2.0
#include "sitemap/site_map.hpp"

#include <cmath>
#include <limits>

namespace bimproj {

Error SiteMap::add_surface(Surface s, double plane_tol, size_t* index) {
  if (s.guid.empty()) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "surface GUID is empty");
  if (s.label < 0 || s.label >= BIMPROJ_LABEL_COUNT)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "surface label " + std::to_string(s.label) + " is not a bimproj_label");
  if (!(plane_tol >= 0.0) || !std::isfinite(plane_tol))
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "planarity tolerance must be a finite number >= 0");
  if (auto e = fit_polygon_plane(s.polygon, plane_tol, &s.plane, &s.area)) {
    e.message = "surface " + s.guid + ": " + e.message;
    return e;
  }
  surfaces_.push_back(std::move(s));
  if (index) *index = surfaces_.size() - 1;
  return Error::ok();
}

Error SiteMap::set_mesh(Mesh m) {
  if (m.vertices.size() % 3 != 0 || m.triangles.size() % 3 != 0)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "mesh arrays must hold whole xyz vertices and triangles");
  const size_t nv = m.vertices.size() / 3, nt = m.triangles.size() / 3;
  for (double x : m.vertices)
    if (!std::isfinite(x)) return make_error(BIMPROJ_E_NOT_FINITE, "mesh vertex is NaN or infinite");
  for (uint32_t i : m.triangles)
    if (i >= nv)
      return make_error(BIMPROJ_E_OUT_OF_RANGE,
                        "triangle index " + std::to_string(i) + " >= vertex count " + std::to_string(nv));
  if (!m.triangle_element.empty()) {
    if (m.triangle_element.size() != nt)
      return make_error(BIMPROJ_E_INVALID_ARGUMENT, "triangle_element must have one entry per triangle");
    for (uint32_t e : m.triangle_element)
      if (e >= m.element_guids.size())
        return make_error(BIMPROJ_E_OUT_OF_RANGE, "triangle element index " + std::to_string(e) + " >= element count " +
                                                      std::to_string(m.element_guids.size()));
  }
  mesh_ = std::move(m);
  return Error::ok();
}

bool SiteMap::nearest_surface(const Eigen::Vector3d& p, uint32_t mask, size_t* index, double* distance) const {
  double best = std::numeric_limits<double>::infinity();
  size_t bi = 0;
  for (size_t i = 0; i < surfaces_.size(); ++i) {
    const Surface& s = surfaces_[i];
    if (mask != 0 && !(mask & (1u << s.label))) continue;
    const double d = distance_to_polygon(s.polygon, s.plane, p);
    if (d < best) {
      best = d;
      bi = i;
    }
  }
  if (!std::isfinite(best)) return false;
  *index = bi;
  *distance = best;
  return true;
}

namespace {

// 64-bit FNV-1a: its offset basis and prime (a stable hash, the same on every platform).
constexpr uint64_t kFnvOffsetBasis = 1469598103934665603ull, kFnvPrime = 1099511628211ull;

}  // namespace

uint64_t SiteMap::content_hash() const {
  const std::string p = payload();
  uint64_t h = kFnvOffsetBasis;
  for (unsigned char c : p) {
    h ^= c;
    h *= kFnvPrime;
  }
  return h;
}

}  // namespace bimproj
