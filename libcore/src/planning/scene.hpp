// SPDX-License-Identifier: Apache-2.0
// The planning scene: BIM elements as triangle meshes in an FCL broad phase
// (DynamicAABBTreeCollisionManager over BVHModel<OBBRSS>), plus the planar faces of each
// element found on demand.
//
// Precision: IFC models sit up to 1e5–1e6 m from the origin. Every vertex is stored
// relative to a scene origin (the bounding-box centre of the first element added), so FCL,
// the ray tests and the 2-D unions work with metre-sized numbers; results are shifted back
// into the bim frame only when they leave the library.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"
#include "planning/planar.hpp"
#include "planning/stand_area.hpp"

namespace fcl {
template <typename S>
class CollisionObject;
template <typename S>
class DynamicAABBTreeCollisionManager;
}  // namespace fcl

namespace bimproj::sim {
class TriangleBvh;
}  // namespace bimproj::sim

namespace bimproj::planning {

/// Role flags (bitmask). Values equal BIMPROJ_ROLE_* in bimproj.h.
enum Role : uint32_t { kRoleCandidate = 1u, kRoleObstacle = 2u, kRoleProjection = 4u };

/// A planar face of an element: coplanar triangles with one outward normal.
struct Face {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();                           ///< unit, away from the element
  double offset = 0.0;                                                         ///< normal . p_local = offset [m]
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();                            ///< point on the plane (scene-local)
  Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();  ///< in-plane axes, u x v = normal
  std::vector<uint32_t> triangles;                                             ///< indices into the element's triangles
  Region2 polygon;    ///< union of the triangles in (u, v) about `origin`
  double area = 0.0;  ///< [m^2]

  Eigen::Vector2d to2(const Eigen::Vector3d& p) const { return {(p - origin).dot(u), (p - origin).dot(v)}; }
  Eigen::Vector3d to3(const Eigen::Vector2d& q) const { return origin + q.x() * u + q.y() * v; }
  /// The same face seen from the other side (normal and ring orientation reversed).
  Face flipped() const;
};

struct Element {
  std::string guid;
  std::string label;  ///< IFC class or label text, e.g. "IfcWall"
  uint32_t role = 0;
  std::vector<Eigen::Vector3d> vertices;                 ///< scene-local [m]
  std::vector<Eigen::Vector3i> triangles;                ///< non-degenerate triangles only
  Eigen::AlignedBox3d box;                               ///< scene-local bounds
  bool closed = false;                                   ///< every edge shared by exactly two triangles
  std::unique_ptr<fcl::CollisionObject<double>> object;  ///< BVHModel<OBBRSS>, identity pose
  mutable bool faces_done = false;                       ///< faces below were found with these tolerances:
  mutable double faces_angle = 0, faces_distance = 0;
  mutable std::vector<Face> faces;

  Element();
  ~Element();
  Element(Element&&) noexcept;
  Element& operator=(Element&&) noexcept;
};

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// Adds an element. `vertices` xyz-interleaved in the bim frame [m], `triangles` 3 indices
  /// each. Errors (nothing changes): empty/NULL arrays INVALID_ARGUMENT, NaN/Inf NOT_FINITE,
  /// index >= num_vertices OUT_OF_RANGE, duplicate GUID INVALID_ARGUMENT, bad role
  /// INVALID_ARGUMENT, only zero-area triangles GEOMETRY.
  Error add_element(const std::string& guid, const std::string& label, uint32_t role, const double* vertices,
                    size_t num_vertices, const uint32_t* triangles, size_t num_triangles, size_t* index);

  size_t size() const { return elements_.size(); }
  const Element& element(size_t i) const { return *elements_[i]; }
  bool find(const std::string& guid, size_t* index) const;
  const Eigen::Vector3d& origin() const { return origin_; }
  /// Scene-local bounds of every element.
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  /// Increments on every change, so cached results can tell they are stale.
  uint64_t revision() const { return revision_; }

  /// The element's planar faces (cached per tolerance pair). Tolerances from ContactSettings.
  const std::vector<Face>& faces(size_t i, double coplanar_angle, double coplanar_distance) const;

  /// Calls fn(index) for every non-projection element whose AABB overlaps `box` and whose
  /// role has a bit of `role_mask`.
  template <class Fn>
  void for_each_overlapping(const Eigen::AlignedBox3d& box, uint32_t role_mask, Fn&& fn) const {
    for (size_t i : overlapping(box, role_mask)) fn(i);
  }
  std::vector<size_t> overlapping(const Eigen::AlignedBox3d& box, uint32_t role_mask) const;

  /// Does `probe` (any FCL geometry with its pose) collide with an element of `role_mask`?
  bool collides(fcl::CollisionObject<double>* probe, uint32_t role_mask) const;

  /// Does the open segment a-b (scene-local) cross a triangle of an element of `role_mask`?
  /// Returns the nearest such element's index in `hit` (may be NULL). Cast on the simulator's
  /// BVH (scene_rays.cpp), so the planner's line of sight and the sim's light agree exactly.
  bool segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b, uint32_t role_mask, size_t* hit) const;

  /// First hit of the ray o + t d, 0 < t <= max_t, with elements of `role_mask` (same BVH).
  bool raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_t, uint32_t role_mask, double* t,
               size_t* hit) const;

  /// The floor the goal search may stand the robot on (bim frame; empty: anywhere).
  StandArea& stand_area() { return stand_area_; }
  const StandArea& stand_area() const { return stand_area_; }

 private:
  void ensure_broadphase() const;
  /// The BVH over the non-projection elements of `role_mask`, built on first use and kept until
  /// the scene changes (one per mask: the planner asks with two). NULL when no element matches.
  const sim::TriangleBvh* rays(uint32_t role_mask) const;

  std::vector<std::unique_ptr<Element>> elements_;
  std::unordered_map<std::string, size_t> by_guid_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d bounds_;
  uint64_t revision_ = 0;
  StandArea stand_area_;
  mutable std::unique_ptr<fcl::DynamicAABBTreeCollisionManager<double>> broadphase_;
  mutable bool broadphase_dirty_ = true;
  struct RayCache;  // scene_rays.cpp
  mutable std::unique_ptr<RayCache> rays_;
};

}  // namespace bimproj::planning
