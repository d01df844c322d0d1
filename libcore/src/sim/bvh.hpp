// SPDX-License-Identifier: Apache-2.0
// Bounding-volume hierarchy over a triangle mesh with exact (double precision) ray casting.
// Built once (binned SAH), then read-only: many threads may cast against one BVH.
// Used by the simulator (LiDAR, projector light) and by the planner for line of sight.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj::sim {

constexpr uint32_t kNoElement = 0xFFFFFFFFu;  ///< triangle has no element / ray hit nothing

struct RayHit {
  double t = std::numeric_limits<double>::infinity();  ///< distance along the unit direction [m]
  uint32_t triangle = kNoElement;                      ///< index of the triangle in the input mesh
  uint32_t element = kNoElement;                       ///< its element index, or kNoElement
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    ///< unit geometric normal, facing the ray origin
};

struct BvhStats {
  size_t num_triangles = 0;
  size_t num_nodes = 0;
  size_t depth = 0;
  size_t max_leaf_size = 0;
};

class TriangleBvh {
 public:
  /// Builds from a mesh (xyz-interleaved vertices, 3 indices per triangle, optional per-triangle
  /// element index). Degenerate (zero-area) triangles are kept out of the tree: no ray can hit them.
  static Error build(const double* vertices, size_t num_vertices, const uint32_t* triangles, size_t num_triangles,
                     const uint32_t* triangle_element, TriangleBvh* out);

  /// First hit of the ray o + t d, t in (t_min, t_max); `d` must be unit length. False = no hit.
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max, RayHit* hit) const;
  /// The same answer by testing every triangle: the reference the tests and benchmark compare to.
  bool intersect_brute_force(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                             RayHit* hit) const;

  const BvhStats& stats() const { return stats_; }
  bool empty() const { return tris_.empty(); }
  /// Bounds of the mesh in the input frame [m].
  Eigen::Vector3d bounds_min() const { return lo_ + origin_; }
  Eigen::Vector3d bounds_max() const { return hi_ + origin_; }

 private:
  // Triangles in leaf order, stored relative to `origin_` so that georeferenced models
  // (coordinates ~1e6 m) keep their precision.
  struct Tri {
    Eigen::Vector3d v0, e1, e2;
    uint32_t id, element;
  };
  struct Node {
    double lo[3], hi[3];
    uint32_t first;  ///< leaf: first triangle; inner: index of the right child (left is this+1)
    uint32_t count;  ///< leaf: number of triangles; 0 for inner nodes
  };

  bool hit_tri(const Tri& tr, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double* t) const;
  void finish(const Tri& tr, double t, const Eigen::Vector3d& d, RayHit* hit) const;

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero(), hi_ = Eigen::Vector3d::Zero();
  std::vector<Tri> tris_;
  std::vector<Node> nodes_;
  BvhStats stats_;
};

}  // namespace bimproj::sim
