// SPDX-License-Identifier: Apache-2.0
#include "planning/bases.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/narrowphase/distance.h>

#include "perception/plane_segmentation.hpp"  // convex_hull_2d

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

// Objects in an opening (a window or door filling a wall's opening, a hatch in a slab): they
// touch only the opening's reveals (the jambs, the sill, the soffit under the lintel), and the
// touching face with the largest covered area is the soffit, a strip the object's depth wide
// (FZK-Haus: a 2.0 x 1.2 m window laid out on the 0.15 m^2 face under its lintel, lit at 1 % IoU).
// A site crew marks such an object on the host's face around the opening: its outline
// projected onto that plane (the rough opening on the wall). docs/plan.md "Objects in openings".
constexpr double kOpeningProbe = 0.5;  // the room side is judged this far in front of the face [m]
constexpr int kOpeningRays = 16;       // horizontal rays of that test (plus up and down)

struct HostFace {
  Face face;
  Region2 outline;
  double depth = 0.0;    // object centroid behind the face [m]
  double overlap = 0.0;  // outline area inside the face's convex hull [m^2]
};

// The convex hull of a region's points (the segmentation's convex_hull_2d) as a region: the face with its
// openings closed, also those at its edge (a door's opening is a notch in the wall's face).
Region2 hull_region(const Region2& r) {
  const std::vector<Eigen::Vector2d> h = bimproj::convex_hull_2d(r.points);
  if (h.size() < 3) return {};
  return union_polygons({h});
}

// Faces of `cand` that have the object in an opening: the object's centroid lies behind the face
// and within the element (no deeper than the element reaches behind it), and its projection on
// the face's plane falls mostly in a gap of the face (less than half on the face) inside the
// face's convex hull (at least half). A jamb or soffit fails the first test (the object is in
// front of it), a wall's top or end face the second (the projection lies on it).
std::vector<HostFace> host_faces(const Scene& scene, size_t ci, const Element& obj, const Eigen::Vector3d& centroid,
                                 const ContactSettings& s) {
  const Element& cand = scene.element(ci);
  std::vector<HostFace> out;
  if (!cand.closed) return out;  // a sheet has no inside for an object to sit in
  for (const Face& f : scene.faces(ci, s.coplanar_angle, s.coplanar_distance)) {
    const double sc = f.normal.dot(centroid) - f.offset;
    if (sc > -s.contact_tolerance) continue;
    double reach = 0.0;
    for (const auto& v : cand.vertices) reach = std::max(reach, f.offset - f.normal.dot(v));
    if (-sc > reach) continue;
    HostFace h;
    h.outline = project_onto_face(obj, f);
    const double a = h.outline.area();
    if (!(a >= s.min_contact_area) || intersection_area(h.outline, f.polygon) >= 0.5 * a) continue;
    h.overlap = intersection_area(h.outline, hull_region(f.polygon));
    if (h.overlap < 0.5 * a) continue;
    h.face = f;
    h.depth = -sc;
    out.push_back(std::move(h));
  }
  return out;
}

// How enclosed the space in front of a host face is: rays from a point kOpeningProbe in front of
// the outline's centroid, horizontally all round and up and down, that hit an element. Rays back
// towards the face are left out (they would pass through the opening). In a room nearly all hit
// (walls, floor, ceiling); outdoors most escape: so of a wall's two faces around a window the
// room side counts more, and the robot can stand there.
int enclosure(const Scene& scene, const HostFace& h) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr uint32_t kEverything = kRoleCandidate | kRoleObstacle;
  const Eigen::Vector3d p = h.face.to3(h.outline.centroid()) + kOpeningProbe * h.face.normal;
  const double reach = 2.0 * scene.bounds().diagonal().norm() + 1.0;
  std::vector<Eigen::Vector3d> dirs{Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  for (int k = 0; k < kOpeningRays; ++k)
    dirs.emplace_back(std::cos(2 * kPi * k / kOpeningRays), std::sin(2 * kPi * k / kOpeningRays), 0.0);
  int hits = 0;
  for (const auto& d : dirs)
    if (d.dot(h.face.normal) >= -0.5 && scene.raycast(p, d, reach, kEverything, nullptr, nullptr)) ++hits;
  return hits;
}

// The base on the host's face (the room side of several, by enclosure, then the nearer face).
bool opening_base(const Scene& scene, size_t ci, const Element& obj, const Eigen::Vector3d& centroid,
                  const ContactSettings& s, Base* out) {
  std::vector<HostFace> hosts = host_faces(scene, ci, obj, centroid, s);
  if (hosts.empty()) return false;
  size_t best = 0;
  int best_enc = hosts.size() > 1 ? enclosure(scene, hosts[0]) : 0;
  for (size_t k = 1; k < hosts.size(); ++k) {
    const int e = enclosure(scene, hosts[k]);
    if (e > best_enc || (e == best_enc && hosts[k].depth < hosts[best].depth)) {
      best = k;
      best_enc = e;
    }
  }
  out->element = ci;
  out->opening = true;
  out->face = hosts[best].face;
  out->overlap_area = hosts[best].overlap;
  out->outline = std::move(hosts[best].outline);
  return true;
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
      // In an opening: the host's face replaces the reveal, unless the object is carried on a
      // face parallel to it (a radiator in a wall niche stands on the niche's back).
      Base host;
      if (opening_base(scene, ci, obj, centroid, s, &host)) {
        const bool carried = found && std::abs(best.face.normal.dot(host.face.normal)) >= std::cos(10.0 * kDeg) &&
                             best.overlap_area >= 0.5 * best.outline.area();
        if (!carried) {
          host.distance = dist;
          best = std::move(host);
          found = true;
        }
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
    // Laid out on the wall around its opening, the object's other faces across that wall are
    // the opening's too (the floor under a door closes its opening's foot, inside the wall's
    // thickness and hidden by its jambs from most stands): they are not bases.
    auto host = std::find_if(ob.bases.begin(), ob.bases.end(), [](const Base& b) { return b.opening; });
    if (host != ob.bases.end()) {
      const Eigen::Vector3d n = host->face.normal;
      ob.bases.erase(std::remove_if(ob.bases.begin(), ob.bases.end(),
                                    [&](const Base& b) {
                                      return !b.opening && std::abs(b.face.normal.dot(n)) < std::cos(10.0 * kDeg);
                                    }),
                     ob.bases.end());
    }
    ob.status = ob.bases.empty() ? kObjectNoBase : kObjectOk;
    result.push_back(std::move(ob));
  }
  *out = std::move(result);
  return Error::ok();
}

}  // namespace bimproj::planning
