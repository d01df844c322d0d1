// SPDX-License-Identifier: Apache-2.0
// Planar faces of one tessellated element, for the site map (docs/plan.md "Site map"): the
// algorithm of bindings/python/bimproj/planning/sitemap_build.planar_faces, step for step —
// vertices welded, triangles grouped greedily by coplanarity (largest first), each group split
// into edge-connected components, each component's boundary chained into rings (T-junctions
// split), collinear vertices dropped, the largest counter-clockwise ring the outer boundary and
// the clockwise rings inside it its holes.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace bimproj::sitemap {

struct PlanarSettings {
  double weld_tol = 1e-5;           ///< vertices closer than this are one [m]
  double cos_normal_tol = 0.99985;  ///< coplanar triangles' normals agree within acos of this
  double plane_tol = 0.005;         ///< coplanar triangles' vertices lie within this of the plane [m]
  double min_area = 0.2;            ///< smallest component and face kept [m^2]
};

struct PlanarFace {
  Eigen::Vector3d normal;                           ///< outward unit normal (area-weighted group mean)
  double offset = 0.0;                              ///< normal . p = offset [m]
  std::vector<std::vector<Eigen::Vector3d>> rings;  ///< outer ring (CCW about normal), then holes
  double area = 0.0;                                ///< outer minus holes [m^2]
};

/// The faces of one element (xyz-interleaved vertices, 3 indices per triangle, all < nv).
std::vector<PlanarFace> planar_faces(const double* vertices, size_t num_vertices, const uint32_t* triangles,
                                     size_t num_triangles, const PlanarSettings& s);

}  // namespace bimproj::sitemap
