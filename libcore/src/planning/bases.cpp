// SPDX-License-Identifier: Apache-2.0
#include "planning/bases.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/narrowphase/distance.h>

namespace bimproj::planning {

Region2 project_onto_face(const Element& object, const Face& face) {
  // v' = v - ((v - p0) . n) n (eq. 2); in the face's orthonormal (u, v) frame that is just
  // dropping the normal component, so projecting and going 2-D are one step.
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(3 * object.triangles.size());
  for (const auto& t : object.triangles)
    for (int k = 0; k < 3; ++k) pts.push_back(face.to2(object.vertices[t[k]]));
  return union_triangles(pts);
}

namespace {

void to_bim(const Region2& r, const Face& f, const Eigen::Vector3d& origin, std::vector<double>* xyz,
            std::vector<uint32_t>* rings) {
  xyz->clear();
  rings->assign(r.ring_start.begin(), r.ring_start.end());
  xyz->reserve(3 * r.points.size());
  for (const auto& q : r.points) {
    const Eigen::Vector3d p = f.to3(q) + origin;
    xyz->insert(xyz->end(), {p.x(), p.y(), p.z()});
  }
}

Marks make_marks(const Base& b, const ContactSettings& s, const Eigen::Vector3d& origin) {
  const Face& f = b.face;
  const Eigen::Vector2d c2 = b.outline.centroid();
  Marks m;
  m.centre = f.to3(c2) + origin;
  Eigen::Vector3d dir;
  if (std::abs(f.normal.z()) < 0.7) {
    // Wall-like: text runs horizontally, left to right for a reader facing the surface.
    dir = Eigen::Vector3d::UnitZ().cross(f.normal).normalized();
  } else {
    // Floor or ceiling: along the face edge nearest the mark, i.e. along the wall that
    // bounds the slab there, which is how people align text on site.
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2d best_dir(1, 0);
    const Region2& poly = f.polygon;
    for (size_t k = 0; k < poly.ring_count(); ++k)
      for (size_t i = poly.ring_start[k]; i < poly.ring_end(k); ++i) {
        const Eigen::Vector2d a = poly.points[i];
        const Eigen::Vector2d e = poly.points[i + 1 < poly.ring_end(k) ? i + 1 : poly.ring_start[k]] - a;
        const double l2 = e.squaredNorm();
        if (l2 < 1e-12) continue;
        const double t = std::clamp((c2 - a).dot(e) / l2, 0.0, 1.0);
        const double d = (a + t * e - c2).norm();
        if (d < best) {
          best = d;
          best_dir = e.normalized();
        }
      }
    dir = (best_dir.x() * f.u + best_dir.y() * f.v).normalized();
    // One reading direction per edge, whichever way the ring runs: prefer +x, then +y.
    if (dir.x() < -1e-9 || (std::abs(dir.x()) <= 1e-9 && dir.y() < 0)) dir = -dir;
  }
  m.text_dir = dir;
  m.text_up = f.normal.cross(dir).normalized();
  double up_max = 0.0, up_min = 0.0;
  const Eigen::Vector3d cl = f.to3(c2);
  for (const auto& q : b.outline.points) {
    const double h = (f.to3(q) - cl).dot(m.text_up);
    up_max = std::max(up_max, h);
    up_min = std::min(up_min, h);
  }
  m.label_anchor = m.centre + (up_max + s.mark_offset) * m.text_up;
  m.id_anchor = m.centre + (up_min - s.mark_offset) * m.text_up;
  return m;
}

}  // namespace

Error find_bases(const Scene& scene, const ContactSettings& s, std::vector<ObjectBases>* out) {
  std::vector<ObjectBases> result;
  for (size_t oi = 0; oi < scene.size(); ++oi) {
    const Element& obj = scene.element(oi);
    if (!(obj.role & kRoleProjection)) continue;
    ObjectBases ob;
    ob.element = oi;
    Eigen::AlignedBox3d probe = obj.box;
    probe.min().array() -= s.contact_tolerance;
    probe.max().array() += s.contact_tolerance;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& v : obj.vertices) centroid += v;
    centroid /= double(obj.vertices.size());

    for (size_t ci : scene.overlapping(probe, kRoleCandidate)) {
      const Element& cand = scene.element(ci);
      fcl::DistanceRequestd req;
      fcl::DistanceResultd res;
      fcl::distance(obj.object.get(), cand.object.get(), req, res);
      const double dist = std::max(0.0, res.min_distance);  // FCL gives <= 0 for intersecting meshes
      if (dist > s.contact_tolerance) continue;
      ob.contacts.push_back(ci);

      // The carrying face: its plane passes within tolerance of the object, and the
      // object's projection covers part of it. Of several (an object at an edge), the one
      // with the largest covered area.
      Base best;
      bool found = false;
      for (const Face& f0 : scene.faces(ci, s.coplanar_angle, s.coplanar_distance)) {
        // Open meshes (single sheets) have no inside: the face looks towards the object.
        const Face f = (!cand.closed && f0.normal.dot(centroid) - f0.offset < 0.0) ? f0.flipped() : f0;
        double smin = std::numeric_limits<double>::infinity(), smax = -smin;
        for (const auto& v : obj.vertices) {
          const double d = f.normal.dot(v) - f.offset;
          smin = std::min(smin, d);
          smax = std::max(smax, d);
        }
        if (smin > s.contact_tolerance || smax < -s.contact_tolerance) continue;
        Region2 outline = project_onto_face(obj, f);
        const double overlap = intersection_area(outline, f.polygon);
        if (overlap < s.min_contact_area) continue;
        if (found && overlap <= best.overlap_area) continue;
        best.element = ci;
        best.face = f;
        best.distance = dist;
        best.overlap_area = overlap;
        best.outline = std::move(outline);
        found = true;
      }
      if (!found) continue;
      const Eigen::Vector3d& o = scene.origin();
      to_bim(best.outline, best.face, o, &best.outline_bim, &best.outline_rings);
      to_bim(best.face.polygon, best.face, o, &best.face_bim, &best.face_rings);
      best.normal_bim = best.face.normal;
      best.offset_bim = best.face.offset + best.face.normal.dot(o);
      best.marks = make_marks(best, s, o);
      ob.bases.push_back(std::move(best));
    }
    ob.status = ob.bases.empty() ? kObjectNoBase : kObjectOk;
    result.push_back(std::move(ob));
  }
  *out = std::move(result);
  return Error::ok();
}

}  // namespace bimproj::planning
