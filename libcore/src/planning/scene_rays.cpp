// SPDX-License-Identifier: Apache-2.0
// The planning scene's ray casts on the simulator's TriangleBvh (sim/bvh.hpp): one ray caster for
// the planner's line of sight and floor search and for the sim's projector light and LiDAR, so the
// two cannot disagree at grazing angles (the planner once had its own Möller–Trumbore with a
// relative "parallel" epsilon, which passed rays the light's exact test stopped). One BVH per role
// mask, built on the first cast after a change of the scene and reused by every goal and plan.
#include <cassert>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <vector>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>

#include "planning/scene.hpp"
#include "sim/bvh.hpp"

namespace bimproj::planning {

struct Scene::RayCache {
  uint64_t revision = 0;
  std::map<uint32_t, std::optional<sim::TriangleBvh>> by_mask;  ///< nullopt: no element of the mask
};

Scene::Scene() = default;
Scene::~Scene() = default;

const sim::TriangleBvh* Scene::rays(uint32_t role_mask) const {
  if (!rays_ || rays_->revision != revision_) {
    rays_ = std::make_unique<RayCache>();
    rays_->revision = revision_;
  }
  auto it = rays_->by_mask.find(role_mask);
  if (it == rays_->by_mask.end()) {
    std::vector<double> v;
    std::vector<uint32_t> t, elem;
    for (size_t i = 0; i < elements_.size(); ++i) {
      const Element& e = *elements_[i];
      // Projection elements are not built yet: like the broad phase, the rays never see them.
      if (!(e.role & role_mask) || (e.role & kRoleProjection)) continue;
      const auto base = static_cast<uint32_t>(v.size() / 3);
      for (const auto& p : e.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
      for (const auto& tri : e.triangles) {
        for (int k = 0; k < 3; ++k) t.push_back(base + static_cast<uint32_t>(tri[k]));
        elem.push_back(static_cast<uint32_t>(i));
      }
    }
    std::optional<sim::TriangleBvh> bvh;
    if (!elem.empty()) {
      bvh.emplace();
      // Element vertices are finite and indices valid (add_element checked), and each element
      // keeps only triangles of non-zero area, so the build cannot fail; if it ever did, no
      // ray would be blocked, so fail loudly in debug builds instead of planning through walls.
      const Error err = sim::TriangleBvh::build(v.data(), v.size() / 3, t.data(), elem.size(), elem.data(), &*bvh);
      assert(!err);
      if (err) bvh.reset();
    }
    it = rays_->by_mask.emplace(role_mask, std::move(bvh)).first;
  }
  return it->second ? &*it->second : nullptr;
}

bool Scene::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_t, uint32_t role_mask, double* t_out,
                    size_t* hit) const {
  const sim::TriangleBvh* bvh = rays(role_mask);
  const double n = d.norm();
  if (!bvh || !(n > 0.0)) return false;
  // The BVH takes a unit direction and an open interval: widen max_t by one ulp to keep it inclusive.
  sim::RayHit h;
  if (!bvh->intersect(o, d / n, 0.0, std::nextafter(max_t * n, std::numeric_limits<double>::infinity()), &h))
    return false;
  if (t_out) *t_out = h.t / n;
  if (hit) *hit = h.element;
  return true;
}

bool Scene::segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b, uint32_t role_mask, size_t* hit) const {
  const sim::TriangleBvh* bvh = rays(role_mask);
  const Eigen::Vector3d d = b - a;
  const double len = d.norm();
  if (!bvh || len <= 0.0) return false;
  // Open interval (0, len), as the light's shadow ray (light.cpp) casts to its surface point.
  sim::RayHit h;
  if (!bvh->intersect(a, d / len, 0.0, len, &h)) return false;
  if (hit) *hit = h.element;
  return true;
}

}  // namespace bimproj::planning
