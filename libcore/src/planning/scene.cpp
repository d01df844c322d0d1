// SPDX-License-Identifier: Apache-2.0
#include "planning/scene.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include "geometry/polygon.hpp"

namespace bimproj::planning {

using Model = fcl::BVHModel<fcl::OBBRSSd>;

/// Largest |coordinate| an element vertex may have [m] (bimproj.h, bimproj_scene_add_element).
constexpr double kMaxCoordinate = 1e9;

Element::Element() = default;
Element::~Element() = default;
Element::Element(Element&&) noexcept = default;
Element& Element::operator=(Element&&) noexcept = default;

// Scene::Scene and ~Scene are in scene_rays.cpp, where the ray cache's type is complete.

Face Face::flipped() const {
  Face f = *this;
  f.normal = -normal;
  f.offset = -offset;
  f.v = -v;  // keeps u x v = normal; 2-D y flips, so rings are mirrored and reversed
  for (auto& p : f.polygon.points) p.y() = -p.y();
  for (size_t k = 0; k < f.polygon.ring_count(); ++k)
    std::reverse(f.polygon.points.begin() + f.polygon.ring_start[k], f.polygon.points.begin() + f.polygon.ring_end(k));
  return f;
}

Error Scene::add_element(const std::string& guid, const std::string& label, uint32_t role, const double* vertices,
                         size_t num_vertices, const uint32_t* triangles, size_t num_triangles, size_t* index) {
  if (guid.empty()) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "element GUID is empty");
  if (by_guid_.count(guid)) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "element GUID " + guid + " added twice");
  if (role == 0 || (role & ~7u) || ((role & kRoleProjection) && role != kRoleProjection))
    return make_error(BIMPROJ_E_INVALID_ARGUMENT,
                      "role must be a non-empty mix of CANDIDATE and OBSTACLE, or PROJECTION alone (got " +
                          std::to_string(role) + ")");
  if (!vertices || !triangles || num_vertices < 3 || num_triangles < 1)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT,
                      "element " + guid + ": empty mesh (needs >= 3 vertices and >= 1 triangle)");
  for (size_t i = 0; i < 3 * num_vertices; ++i) {
    if (!std::isfinite(vertices[i]))
      return make_error(BIMPROJ_E_NOT_FINITE,
                        "element " + guid + ": vertex " + std::to_string(i / 3) + " is NaN or infinite");
    // Finite but absurd (1e300 m: a damaged file) overflows the squared norms below and FCL's
    // bounding volumes, which then crashed; no building lies a million km from its origin.
    if (std::abs(vertices[i]) > kMaxCoordinate)
      return make_error(BIMPROJ_E_OUT_OF_RANGE,
                        "element " + guid + ": vertex " + std::to_string(i / 3) + " lies beyond 1e9 m from the origin");
  }
  for (size_t i = 0; i < 3 * num_triangles; ++i)
    if (triangles[i] >= num_vertices)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "element " + guid + ": triangle " + std::to_string(i / 3) +
                                                    " uses vertex " + std::to_string(triangles[i]) +
                                                    " >= " + std::to_string(num_vertices));

  const Eigen::Vector3d origin = [&] {
    if (!elements_.empty()) return origin_;
    Eigen::AlignedBox3d b;
    for (size_t i = 0; i < num_vertices; ++i)
      b.extend(Eigen::Vector3d(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]));
    return Eigen::Vector3d(b.center());
  }();

  auto e = std::make_unique<Element>();
  e->guid = guid;
  e->label = label;
  e->role = role;
  e->vertices.resize(num_vertices);
  for (size_t i = 0; i < num_vertices; ++i) {
    e->vertices[i] = Eigen::Vector3d(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]) - origin;
    e->box.extend(e->vertices[i]);
  }
  const double extent = std::max(e->box.diagonal().norm(), 1e-9);
  for (size_t t = 0; t < num_triangles; ++t) {
    const Eigen::Vector3i tri(int(triangles[3 * t]), int(triangles[3 * t + 1]), int(triangles[3 * t + 2]));
    const Eigen::Vector3d n =
        (e->vertices[tri[1]] - e->vertices[tri[0]]).cross(e->vertices[tri[2]] - e->vertices[tri[0]]);
    if (n.norm() <= 1e-12 * extent * extent) continue;  // slivers carry no surface
    e->triangles.push_back(tri);
  }
  if (e->triangles.empty()) return make_error(BIMPROJ_E_GEOMETRY, "element " + guid + ": every triangle has zero area");

  // Closed = each undirected edge used exactly twice (a watertight solid from the tessellator).
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : e->triangles)
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      ++edges[{a, b}];
    }
  e->closed = std::all_of(edges.begin(), edges.end(), [](const auto& kv) { return kv.second == 2; });

  auto model = std::make_shared<Model>();
  std::vector<fcl::Vector3d> pts(e->vertices.begin(), e->vertices.end());
  std::vector<fcl::Triangle> tris;
  tris.reserve(e->triangles.size());
  for (const auto& t : e->triangles) tris.emplace_back(size_t(t[0]), size_t(t[1]), size_t(t[2]));
  model->beginModel(int(tris.size()), int(pts.size()));
  model->addSubModel(pts, tris);
  model->endModel();
  e->object = std::make_unique<fcl::CollisionObjectd>(model, fcl::Transform3d::Identity());
  e->object->computeAABB();
  const size_t idx = elements_.size();
  e->object->setUserData(reinterpret_cast<void*>(idx + 1));  // 0 marks probes

  origin_ = origin;
  bounds_.extend(e->box);
  by_guid_[guid] = idx;
  elements_.push_back(std::move(e));
  broadphase_dirty_ = true;
  ++revision_;
  if (index) *index = idx;
  return Error::ok();
}

bool Scene::find(const std::string& guid, size_t* index) const {
  auto it = by_guid_.find(guid);
  if (it == by_guid_.end()) return false;
  *index = it->second;
  return true;
}

void Scene::ensure_broadphase() const {
  if (!broadphase_dirty_ && broadphase_) return;
  broadphase_ = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  std::vector<fcl::CollisionObjectd*> objs;
  for (const auto& e : elements_)
    if (!(e->role & kRoleProjection)) objs.push_back(e->object.get());
  broadphase_->registerObjects(objs);
  broadphase_->setup();
  broadphase_dirty_ = false;
}

namespace {

struct OverlapData {
  const std::vector<std::unique_ptr<Element>>* elements;
  uint32_t mask;
  std::vector<size_t> hits;
};

size_t index_of(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b) {
  auto ua = reinterpret_cast<size_t>(a->getUserData());
  auto ub = reinterpret_cast<size_t>(b->getUserData());
  return (ua ? ua : ub) - 1;
}

bool overlap_cb(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* d = static_cast<OverlapData*>(data);
  const size_t i = index_of(a, b);
  if ((*d->elements)[i]->role & d->mask) d->hits.push_back(i);
  return false;  // keep going: we want every overlapping element
}

}  // namespace

std::vector<size_t> Scene::overlapping(const Eigen::AlignedBox3d& box, uint32_t role_mask) const {
  ensure_broadphase();
  if (box.isEmpty()) return {};
  const Eigen::Vector3d size = box.sizes().cwiseMax(1e-9);
  auto shape = std::make_shared<fcl::Boxd>(size);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = box.center();
  fcl::CollisionObjectd probe(shape, tf);
  probe.computeAABB();
  OverlapData data{&elements_, role_mask, {}};
  broadphase_->collide(&probe, &data, overlap_cb);
  std::sort(data.hits.begin(), data.hits.end());
  return data.hits;
}

bool Scene::collides(fcl::CollisionObjectd* probe, uint32_t role_mask) const {
  ensure_broadphase();
  probe->computeAABB();
  struct Data {
    const Scene* scene;
    uint32_t mask;
    bool hit = false;
  } data{this, role_mask};
  broadphase_->collide(probe, &data, [](fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* raw) {
    auto* d = static_cast<Data*>(raw);
    const size_t i = index_of(a, b);
    if (!(d->scene->elements_[i]->role & d->mask)) return false;
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(a, b, req, res);
    if (res.isCollision()) d->hit = true;
    return d->hit;  // true stops the broad phase
  });
  return data.hit;
}

const std::vector<Face>& Scene::faces(size_t i, double coplanar_angle, double coplanar_distance) const {
  const Element& e = *elements_[i];
  if (e.faces_done && e.faces_angle == coplanar_angle && e.faces_distance == coplanar_distance) return e.faces;
  // Outward orientation: a closed tessellated solid has consistent winding; its signed
  // volume tells whether that winding points out (> 0) or in (< 0).
  double volume = 0.0;
  const Eigen::Vector3d c0 = e.box.center();
  for (const auto& t : e.triangles)
    volume += (e.vertices[t[0]] - c0).dot((e.vertices[t[1]] - c0).cross(e.vertices[t[2]] - c0)) / 6.0;
  const double sign = (e.closed && volume < 0.0) ? -1.0 : 1.0;
  const double cos_tol = std::cos(coplanar_angle);

  struct Acc {
    Eigen::Vector3d n_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal;
    double offset_sum = 0.0, area = 0.0;
    std::vector<uint32_t> tris;
  };
  std::vector<Acc> acc;
  for (uint32_t ti = 0; ti < e.triangles.size(); ++ti) {
    const auto& t = e.triangles[ti];
    const Eigen::Vector3d& a = e.vertices[t[0]];
    const Eigen::Vector3d cr = sign * (e.vertices[t[1]] - a).cross(e.vertices[t[2]] - a);
    const double area = 0.5 * cr.norm();
    const Eigen::Vector3d n = cr.normalized();
    const Eigen::Vector3d centre = (a + e.vertices[t[1]] + e.vertices[t[2]]) / 3.0;
    Acc* match = nullptr;
    for (auto& f : acc) {
      if (f.normal.dot(n) < cos_tol) continue;
      if (std::abs(f.normal.dot(centre) - f.offset_sum / f.area) > coplanar_distance) continue;
      match = &f;
      break;
    }
    if (!match) {
      acc.emplace_back();
      match = &acc.back();
      match->normal = n;
    }
    match->n_sum += area * n;
    match->normal = match->n_sum.normalized();
    match->offset_sum += area * match->normal.dot(centre);
    match->area += area;
    match->tris.push_back(ti);
  }
  e.faces.clear();
  for (auto& f : acc) {
    Face face;
    face.normal = f.normal;
    face.offset = f.offset_sum / f.area;
    face.triangles = std::move(f.tris);
    const Eigen::Vector3d& p0 = e.vertices[e.triangles[face.triangles[0]][0]];
    face.origin = p0 - (face.normal.dot(p0) - face.offset) * face.normal;
    plane_basis(face.normal, &face.u, &face.v);
    std::vector<Eigen::Vector2d> pts;
    pts.reserve(3 * face.triangles.size());
    for (uint32_t ti : face.triangles)
      for (int k = 0; k < 3; ++k) pts.push_back(face.to2(e.vertices[e.triangles[ti][k]]));
    face.polygon = union_triangles(pts);
    face.area = face.polygon.area();
    e.faces.push_back(std::move(face));
  }
  e.faces_done = true;
  e.faces_angle = coplanar_angle;
  e.faces_distance = coplanar_distance;
  return e.faces;
}

}  // namespace bimproj::planning
