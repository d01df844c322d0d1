// SPDX-License-Identifier: Apache-2.0
// Hidden-face test of the site-map extraction (docs/plan.md "Site map"): a face is hidden when
// most of a grid of probe points just in front of it lies inside another structural solid.
// Inside-ness is the generalised winding number of that solid's triangles, so it is robust to
// the small gaps of tessellated solids. The rule and its Python reference live in
// bindings/python/bimproj/planning/sitemap_build.py; this is the planner's implementation.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj::sitemap {

constexpr uint32_t kNoSolid = 0xFFFFFFFFu;

/// Up to n x n points inside a face polygon (outer ring minus holes), in the face's frame,
/// exactly as sitemap_build._face_probes computes them (same basis, same grid, same fallback
/// for slivers that no grid point falls in). `rings[0]` is the outer ring.
std::vector<Eigen::Vector3d> face_probes(const Eigen::Vector3d& normal,
                                         const std::vector<std::vector<Eigen::Vector3d>>& rings, int n);

/// Generalised winding number of `q` w.r.t. triangles (v0, v1, v2 each 3 doubles, 9 per
/// triangle), absolute value (as the Python reference).
double winding_number(const Eigen::Vector3d& q, const double* tri9, size_t num_triangles);

struct FaceAnswer {
  uint32_t probes = 0;     ///< probe points placed on the face
  uint32_t inside = 0;     ///< of them inside another solid
  uint32_t by = kNoSolid;  ///< the lowest-index solid holding any probe, or kNoSolid
};

/// The structural solids, read-only after build: many threads may query one set.
class Occluders {
 public:
  /// `triangle_solid[i]` < num_solids names the solid of triangle i; `solid_key[s]` groups
  /// solids: a face is never tested against a solid with its own key (its own element).
  static Error build(const double* vertices, size_t num_vertices, const uint32_t* triangles, size_t num_triangles,
                     const uint32_t* triangle_solid, const uint32_t* solid_key, size_t num_solids, Occluders* out);

  /// One face: probes placed `offset` in front of it along `normal`. A probe counts as inside
  /// when it lies in a solid's box (1e-9 m slack) and that solid's winding number exceeds 0.5.
  FaceAnswer test_face(const Eigen::Vector3d& normal, uint32_t face_key,
                       const std::vector<std::vector<Eigen::Vector3d>>& rings, int grid, double offset) const;

  size_t num_solids() const { return solids_.size(); }

 private:
  struct Solid {
    Eigen::Vector3d lo, hi;
    size_t first = 0, count = 0;  ///< triangles in tri_ (9 doubles each)
    uint32_t key = 0;
  };
  struct Node {
    Eigen::Vector3d lo, hi;
    uint32_t first = 0, count = 0;  ///< leaf: range in order_; inner: count 0, right child index in first
  };
  uint32_t build_node(uint32_t first, uint32_t count);
  /// Lowest-index solid (other than key `skip`) whose box and winding number hold q, or kNoSolid.
  uint32_t first_containing(const Eigen::Vector3d& q, uint32_t skip, std::vector<uint32_t>* scratch) const;

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();  ///< triangles are stored relative to it
  std::vector<double> tri_;
  std::vector<Solid> solids_;
  std::vector<uint32_t> order_;  ///< solid indices in tree-leaf order
  std::vector<Node> nodes_;
};

}  // namespace bimproj::sitemap
