// SPDX-License-Identifier: Apache-2.0
// 2-D polygon sets for planning: exact union/intersection of triangle and polygon sets in
// a plane (Clipper 6, integer coordinates), area, centroid, point-in-region.
//
// Why integers: the outline of a projection object is the union of its projected
// triangles, which share edges exactly. Rounding every vertex to the same 1 µm grid
// first makes shared edges coincide bit for bit, and Clipper's integer sweep is exact on
// that grid, so the union has no slivers or cracks — a floating-point union of hundreds of
// touching triangles does not give that guarantee. 1 µm is far below the 1 mm layout
// tolerance; callers keep coordinates local (near the object) so values stay < 1e3 m.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace bimproj::planning {

/// Rings of a planar region: outer boundaries counter-clockwise, holes clockwise.
/// Ring k spans [ring_start[k], ring_start[k+1]) of `points`.
struct Region2 {
  std::vector<Eigen::Vector2d> points;  ///< [m], in the caller's 2-D frame
  std::vector<uint32_t> ring_start;
  std::vector<uint8_t> is_hole;  ///< one per ring

  size_t ring_count() const { return ring_start.size(); }
  size_t ring_end(size_t k) const { return k + 1 < ring_start.size() ? ring_start[k + 1] : points.size(); }
  bool empty() const { return ring_start.empty(); }
  double area() const;                            ///< outer area minus holes [m^2]
  Eigen::Vector2d centroid() const;               ///< area centroid (holes subtracted); NaN when empty
  bool contains(const Eigen::Vector2d& p) const;  ///< inside or on the boundary
};

/// Quantum of the integer grid [m].
constexpr double kPlanarQuantum = 1e-6;

/// Union of triangles (3 points each, any orientation). Degenerate triangles vanish.
Region2 union_triangles(const std::vector<Eigen::Vector2d>& tri_points);

/// Union of simple polygons (each any orientation).
Region2 union_polygons(const std::vector<std::vector<Eigen::Vector2d>>& polys);

/// Area of the intersection of two regions [m^2].
double intersection_area(const Region2& a, const Region2& b);

}  // namespace bimproj::planning
