// SPDX-License-Identifier: Apache-2.0
#include "planning/planar.hpp"

#include <cmath>
#include <limits>

#include <polyclipping/clipper.hpp>

namespace bimproj::planning {

namespace cl = ClipperLib;

namespace {

cl::IntPoint to_int(const Eigen::Vector2d& p) {
  return cl::IntPoint(static_cast<cl::cInt>(std::llround(p.x() / kPlanarQuantum)),
                      static_cast<cl::cInt>(std::llround(p.y() / kPlanarQuantum)));
}

Eigen::Vector2d to_double(const cl::IntPoint& p) {
  return Eigen::Vector2d(double(p.X) * kPlanarQuantum, double(p.Y) * kPlanarQuantum);
}

cl::Path to_path(const std::vector<Eigen::Vector2d>& pts) {
  cl::Path path;
  path.reserve(pts.size());
  for (const auto& p : pts) path.push_back(to_int(p));
  return path;
}

void add_ring(Region2* r, const cl::Path& path, bool hole) {
  r->ring_start.push_back(static_cast<uint32_t>(r->points.size()));
  r->is_hole.push_back(hole ? 1 : 0);
  for (const auto& p : path) r->points.push_back(to_double(p));
}

// Outer rings in tree order, each followed by its holes; islands inside holes follow as
// outer rings of their own.
void flatten(const cl::PolyNode& node, Region2* r) {
  for (const cl::PolyNode* child : node.Childs) {
    cl::Path outer = child->Contour;
    if (!cl::Orientation(outer)) cl::ReversePath(outer);
    add_ring(r, outer, false);
    for (const cl::PolyNode* hole : child->Childs) {
      cl::Path h = hole->Contour;
      if (cl::Orientation(h)) cl::ReversePath(h);
      add_ring(r, h, true);
    }
    for (const cl::PolyNode* hole : child->Childs) flatten(*hole, r);
  }
}

Region2 run_union(cl::Paths& paths) {
  cl::Clipper c;
  c.AddPaths(paths, cl::ptSubject, true);
  cl::PolyTree tree;
  c.Execute(cl::ctUnion, tree, cl::pftNonZero, cl::pftNonZero);
  Region2 r;
  flatten(tree, &r);
  return r;
}

cl::Paths to_paths(const Region2& r) {
  cl::Paths out;
  for (size_t k = 0; k < r.ring_count(); ++k) {
    cl::Path p;
    for (size_t i = r.ring_start[k]; i < r.ring_end(k); ++i) p.push_back(to_int(r.points[i]));
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

Region2 union_triangles(const std::vector<Eigen::Vector2d>& tri_points) {
  cl::Paths paths;
  paths.reserve(tri_points.size() / 3);
  for (size_t i = 0; i + 2 < tri_points.size(); i += 3) {
    cl::Path t{to_int(tri_points[i]), to_int(tri_points[i + 1]), to_int(tri_points[i + 2])};
    const double a = cl::Area(t);
    if (a == 0.0) continue;         // edge-on triangles (faces perpendicular to the plane) add nothing
    if (a < 0) cl::ReversePath(t);  // NonZero union needs one orientation for all
    paths.push_back(std::move(t));
  }
  return run_union(paths);
}

Region2 union_polygons(const std::vector<std::vector<Eigen::Vector2d>>& polys) {
  cl::Paths paths;
  for (const auto& poly : polys) {
    cl::Path p = to_path(poly);
    const double a = cl::Area(p);
    if (a == 0.0) continue;
    if (a < 0) cl::ReversePath(p);
    paths.push_back(std::move(p));
  }
  return run_union(paths);
}

double intersection_area(const Region2& a, const Region2& b) {
  if (a.empty() || b.empty()) return 0.0;
  cl::Clipper c;
  // Rings already carry hole orientation, so NonZero fill reproduces each region.
  c.AddPaths(to_paths(a), cl::ptSubject, true);
  c.AddPaths(to_paths(b), cl::ptClip, true);
  cl::Paths out;
  c.Execute(cl::ctIntersection, out, cl::pftNonZero, cl::pftNonZero);
  double area = 0.0;
  for (const auto& p : out) area += cl::Area(p);
  return area * kPlanarQuantum * kPlanarQuantum;
}

double Region2::area() const {
  double total = 0.0;
  for (size_t k = 0; k < ring_count(); ++k) {
    const size_t b = ring_start[k], e = ring_end(k);
    double a = 0.0;
    for (size_t i = b; i < e; ++i) {
      const Eigen::Vector2d& p = points[i];
      const Eigen::Vector2d& q = points[i + 1 < e ? i + 1 : b];
      a += (p - points[b]).x() * (q - points[b]).y() - (q - points[b]).x() * (p - points[b]).y();
    }
    total += 0.5 * a;  // holes are clockwise, so they subtract themselves
  }
  return total;
}

Eigen::Vector2d Region2::centroid() const {
  if (empty()) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Vector2d o = points[0];
  double area = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < ring_count(); ++k) {
    const size_t b = ring_start[k], e = ring_end(k);
    for (size_t i = b; i < e; ++i) {
      const Eigen::Vector2d p = points[i] - o, q = points[i + 1 < e ? i + 1 : b] - o;
      const double cr = p.x() * q.y() - q.x() * p.y();
      area += 0.5 * cr;
      c += (p + q) * cr / 6.0;
    }
  }
  if (std::abs(area) < 1e-18) return points[0];
  return o + c / area;
}

bool Region2::contains(const Eigen::Vector2d& p) const {
  // Winding number over all rings (outer CCW +1, holes CW -1), boundary counts as inside.
  const cl::IntPoint q = to_int(p);
  int winding = 0;
  for (size_t k = 0; k < ring_count(); ++k) {
    cl::Path ring;
    for (size_t i = ring_start[k]; i < ring_end(k); ++i) ring.push_back(to_int(points[i]));
    const int pip = cl::PointInPolygon(q, ring);
    if (pip == -1) return true;
    if (pip == 1) winding += is_hole[k] ? -1 : 1;
  }
  return winding > 0;
}

}  // namespace bimproj::planning
