// SPDX-License-Identifier: Apache-2.0
#include "sitemap/hidden_faces.hpp"

#include "geometry/tolerances.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace bimproj::sitemap {

namespace {

constexpr double kBoxSlack = 1e-9;  // as the Python reference's broad phase
constexpr uint32_t kLeafSize = 2;
// A face too thin for any grid probe is probed at its outer ring's vertices moved to this
// fraction of their distance from the centroid (10 % inwards: inside the ring, not on its edge).
constexpr double kSliverProbePull = 0.9;
// |winding number| above this: inside the solid (it is 0 outside a closed mesh and 1 inside;
// halfway leaves room for an imperfectly closed one).
constexpr double kInsideWinding = 0.5;
// Traversal stack of the solids' tree: median splits of <= 2^32 solids stay far below 64 levels.
constexpr int kTreeStackDepth = 64;

// sitemap_build._inside: crossing test, written term for term so that a probe on the same side
// of an edge in Python is on the same side here.
bool inside_ring(double x, double y, const std::vector<Eigen::Vector2d>& ring) {
  bool in = false;
  const size_t n = ring.size();
  for (size_t i = 0; i < n; ++i) {
    const double x1 = ring[i].x(), y1 = ring[i].y();
    const double x2 = ring[(i + 1) % n].x(), y2 = ring[(i + 1) % n].y();
    if ((y1 > y) != (y2 > y) && x < x1 + (y - y1) * (x2 - x1) / (y2 - y1)) in = !in;
  }
  return in;
}

Eigen::Vector3d mean_of(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& p : pts) s += p;
  return s / static_cast<double>(pts.size());
}

}  // namespace

std::vector<Eigen::Vector3d> face_probes(const Eigen::Vector3d& normal,
                                         const std::vector<std::vector<Eigen::Vector3d>>& rings, int n) {
  std::vector<Eigen::Vector3d> out;
  if (rings.empty() || rings[0].empty() || n <= 0) return out;
  const Eigen::Vector3d o = mean_of(rings[0]);
  const Eigen::Vector3d helper =
      std::abs(normal.z()) < kHelperAxisMaxAbsZ ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(1, 0, 0);
  Eigen::Vector3d u = helper.cross(normal);
  u /= u.norm();
  const Eigen::Vector3d w = normal.cross(u);
  std::vector<std::vector<Eigen::Vector2d>> r2(rings.size());
  for (size_t k = 0; k < rings.size(); ++k) {
    r2[k].reserve(rings[k].size());
    for (const auto& p : rings[k]) {
      const Eigen::Vector3d d = p - o;
      r2[k].emplace_back(d.dot(u), d.dot(w));
    }
  }
  Eigen::Vector2d lo = r2[0][0], hi = r2[0][0];
  for (const auto& p : r2[0]) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < n; ++i) {
    const double x = lo.x() + ((i + 0.5) / n) * (hi.x() - lo.x());
    for (int j = 0; j < n; ++j) {
      const double y = lo.y() + ((j + 0.5) / n) * (hi.y() - lo.y());
      if (!inside_ring(x, y, r2[0])) continue;
      bool in_hole = false;
      for (size_t h = 1; h < r2.size() && !in_hole; ++h) in_hole = inside_ring(x, y, r2[h]);
      if (!in_hole) pts.emplace_back(x, y);
    }
  }
  if (pts.empty()) {  // thin sliver: the ring's vertices pulled towards its centroid
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : r2[0]) c += p;
    c /= static_cast<double>(r2[0].size());
    for (const auto& p : r2[0]) pts.push_back(c + kSliverProbePull * (p - c));
  }
  out.reserve(pts.size());
  for (const auto& p : pts) out.push_back(o + p.x() * u + p.y() * w);
  return out;
}

double winding_number(const Eigen::Vector3d& q, const double* t, size_t nt) {
  double sum = 0.0;
  for (size_t i = 0; i < nt; ++i, t += 9) {
    const Eigen::Vector3d a(t[0] - q.x(), t[1] - q.y(), t[2] - q.z());
    const Eigen::Vector3d b(t[3] - q.x(), t[4] - q.y(), t[5] - q.z());
    const Eigen::Vector3d c(t[6] - q.x(), t[7] - q.y(), t[8] - q.z());
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double div = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    sum += std::atan2(det, div);
  }
  return std::abs(2.0 * sum / (4.0 * M_PI));
}

Error Occluders::build(const double* v, size_t nv, const uint32_t* t, size_t nt, const uint32_t* ts,
                       const uint32_t* key, size_t ns, Occluders* out) {
  // The vertices are read (finiteness, bounds) whether or not a triangle uses them.
  if ((nv > 0 && !v) || (nt > 0 && (!v || !t || !ts)))
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "mesh arrays are NULL");
  if (ns > 0 && !key) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "solid_key is NULL");
  if (ns >= kNoSolid) return make_error(BIMPROJ_E_OUT_OF_RANGE, "too many solids");
  for (size_t i = 0; i < 3 * nv; ++i)
    if (!std::isfinite(v[i]))
      return make_error(BIMPROJ_E_NOT_FINITE, "vertex " + std::to_string(i / 3) + " is NaN or infinite");
  for (size_t i = 0; i < nt; ++i) {
    for (int k = 0; k < 3; ++k)
      if (t[3 * i + k] >= nv)
        return make_error(BIMPROJ_E_OUT_OF_RANGE, "triangle " + std::to_string(i) + " uses vertex " +
                                                      std::to_string(t[3 * i + k]) + " >= vertex count " +
                                                      std::to_string(nv));
    if (ts[i] >= ns)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "triangle " + std::to_string(i) + " names solid " +
                                                    std::to_string(ts[i]) + " >= solid count " + std::to_string(ns));
  }
  Occluders o;
  if (nv > 0) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < nv; ++i) lo = lo.cwiseMin(Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
    o.origin_ = lo;  // local coordinates: georeferenced models sit ~1e6 m from the bim origin
  }
  // Triangles grouped by solid (stable, so each solid keeps its own triangle order).
  std::vector<size_t> count(ns, 0);
  for (size_t i = 0; i < nt; ++i) ++count[ts[i]];
  std::vector<size_t> start(ns + 1, 0);
  for (size_t s = 0; s < ns; ++s) start[s + 1] = start[s] + count[s];
  o.tri_.resize(9 * nt);
  std::vector<size_t> fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < nt; ++i) {
    double* d = &o.tri_[9 * fill[ts[i]]++];
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) d[3 * k + c] = v[3 * t[3 * i + k] + c] - o.origin_[c];
  }
  o.solids_.resize(ns);
  for (size_t s = 0; s < ns; ++s) {
    Solid& so = o.solids_[s];
    so.first = start[s];
    so.count = count[s];
    so.key = key[s];
    so.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    so.hi = -so.lo;
    // data() + offset, not &tri_[offset]: a solid without triangles starts at the end (or in an
    // empty array), where operator[] would be out of range.
    const double* d = o.tri_.data() + 9 * so.first;
    for (size_t k = 0; k < 3 * so.count; ++k) {
      const Eigen::Vector3d p(d[3 * k], d[3 * k + 1], d[3 * k + 2]);
      so.lo = so.lo.cwiseMin(p);
      so.hi = so.hi.cwiseMax(p);
    }
    if (so.count) o.order_.push_back(static_cast<uint32_t>(s));  // a solid with no triangles holds nothing
  }
  if (!o.order_.empty()) {
    o.nodes_.reserve(2 * o.order_.size());
    o.build_node(0, static_cast<uint32_t>(o.order_.size()));
  }
  *out = std::move(o);
  return Error::ok();
}

uint32_t Occluders::build_node(uint32_t first, uint32_t count) {
  const uint32_t self = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  Eigen::Vector3d clo = lo, chi = hi;
  for (uint32_t i = first; i < first + count; ++i) {
    const Solid& s = solids_[order_[i]];
    lo = lo.cwiseMin(s.lo);
    hi = hi.cwiseMax(s.hi);
    const Eigen::Vector3d c = 0.5 * (s.lo + s.hi);
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  nodes_[self].lo = lo;
  nodes_[self].hi = hi;
  if (count <= kLeafSize) {
    nodes_[self].first = first;
    nodes_[self].count = count;
    return self;
  }
  // Median split of the box centres on the widest axis: element boxes are few (thousands) and
  // queried by points, so a balanced tree is all that is needed.
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  uint32_t* b = order_.data() + first;
  std::nth_element(b, b + count / 2, b + count, [&](uint32_t x, uint32_t y) {
    return solids_[x].lo[axis] + solids_[x].hi[axis] < solids_[y].lo[axis] + solids_[y].hi[axis];
  });
  build_node(first, count / 2);
  const uint32_t right = build_node(first + count / 2, count - count / 2);
  nodes_[self].first = right;
  nodes_[self].count = 0;
  return self;
}

uint32_t Occluders::first_containing(const Eigen::Vector3d& q, uint32_t skip, std::vector<uint32_t>* cand) const {
  cand->clear();
  if (nodes_.empty()) return kNoSolid;
  auto in_box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    return (q.array() >= lo.array() - kBoxSlack).all() && (q.array() <= hi.array() + kBoxSlack).all();
  };
  uint32_t stack[kTreeStackDepth];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const uint32_t ni = stack[--sp];
    const Node& n = nodes_[ni];
    if (!in_box(n.lo, n.hi)) continue;
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        const Solid& s = solids_[order_[i]];
        if (s.key != skip && in_box(s.lo, s.hi)) cand->push_back(order_[i]);
      }
      continue;
    }
    stack[sp++] = n.first;
    stack[sp++] = ni + 1;
  }
  // The reference walks the solids in order and credits the first that holds a probe: test the
  // candidates in index order and stop at the first hit.
  std::sort(cand->begin(), cand->end());
  for (const uint32_t si : *cand) {
    const Solid& s = solids_[si];
    if (winding_number(q, &tri_[9 * s.first], s.count) > kInsideWinding) return si;
  }
  return kNoSolid;
}

FaceAnswer Occluders::test_face(const Eigen::Vector3d& normal, uint32_t face_key,
                                const std::vector<std::vector<Eigen::Vector3d>>& rings, int grid, double offset) const {
  FaceAnswer a;
  const std::vector<Eigen::Vector3d> probes = face_probes(normal, rings, grid);
  a.probes = static_cast<uint32_t>(probes.size());
  std::vector<uint32_t> scratch;
  for (const auto& p : probes) {
    const Eigen::Vector3d q = (p + offset * normal) - origin_;
    const uint32_t s = first_containing(q, face_key, &scratch);
    if (s == kNoSolid) continue;
    ++a.inside;
    a.by = std::min(a.by, s);
  }
  return a;
}

}  // namespace bimproj::sitemap
