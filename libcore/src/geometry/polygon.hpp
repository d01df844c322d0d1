// SPDX-License-Identifier: Apache-2.0
// Planar polygons in 3-D (outer ring + holes): plane fit, area, distance queries.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj {

/// Plane n . p = d with unit n.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;  ///< [m]
  double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset; }
};

/// A planar polygon: rings concatenated in `vertices`, ring k spans [ring_start[k], ring_start[k+1]).
struct Polygon3 {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<uint32_t> ring_start{0};  ///< ring 0 = outer boundary, others holes

  size_t ring_count() const { return ring_start.size(); }
  size_t ring_begin(size_t k) const { return ring_start[k]; }
  size_t ring_end(size_t k) const { return k + 1 < ring_start.size() ? ring_start[k + 1] : vertices.size(); }
};

/// Checks ring layout: starts from 0, strictly increasing, every ring >= 3 vertices, finite.
Error validate_polygon(const Polygon3& poly);

/// Newell normal of a ring (length = 2 * area), not normalised.
Eigen::Vector3d newell_normal(const std::vector<Eigen::Vector3d>& v, size_t begin, size_t end);

/// Fits the plane of the polygon; normal follows the outer ring (counter-clockwise).
/// Fails with BIMPROJ_E_GEOMETRY when the outer ring has near-zero area or a vertex is
/// farther than `tol` [m] from the plane. `area` receives the outer ring area [m^2].
Error fit_polygon_plane(const Polygon3& poly, double tol, Plane* plane, double* area);

/// Euclidean distance [m] from p to the polygon region (holes excluded).
double distance_to_polygon(const Polygon3& poly, const Plane& plane, const Eigen::Vector3d& p);

/// Two unit in-plane axes (u, v) with u x v = n, for 2-D work on a plane.
void plane_basis(const Eigen::Vector3d& n, Eigen::Vector3d* u, Eigen::Vector3d* v);

}  // namespace bimproj
