// SPDX-License-Identifier: Apache-2.0
#include "sim/bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace bimproj::sim {

namespace {

constexpr int kBins = 16;
constexpr uint32_t kLeafSize = 4;
constexpr size_t kMedianLevel = 40;  // below: depth <= 40 + log2(n) < kStack
constexpr int kStack = 128;
constexpr double kTraversalCost = 1.0, kTriangleCost = 1.0;
// A node holding more triangles than this is split even when the SAH prefers a leaf (bounds a
// leaf's linear scan).
constexpr uint32_t kMaxLeafCount = 16;
// Relative and absolute widening of a ray's t_max in the slab test, so that hits exactly on a
// box face survive rounding.
constexpr double kSlabSlack = 1e-12;

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void grow(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void grow(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  double area() const {
    if (!(hi.x() >= lo.x())) return 0.0;
    const Eigen::Vector3d e = hi - lo;
    return 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
  }
};

struct Prim {
  Box box;
  Eigen::Vector3d centroid;
  uint32_t tri;
};

struct Builder {
  std::vector<Prim>& prims;
  std::vector<uint32_t> order;
  struct RawNode {
    Box box;
    uint32_t first = 0, count = 0, right = 0;
  };
  std::vector<RawNode> nodes;
  size_t depth = 0, max_leaf = 0;

  uint32_t build(uint32_t first, uint32_t count, size_t level) {
    depth = std::max(depth, level + 1);
    const uint32_t self = static_cast<uint32_t>(nodes.size());
    nodes.emplace_back();
    Box box, cbox;
    for (uint32_t i = first; i < first + count; ++i) {
      box.grow(prims[order[i]].box);
      cbox.grow(prims[order[i]].centroid);
    }
    nodes[self].box = box;
    auto make_leaf = [&] {
      nodes[self].first = first;
      nodes[self].count = count;
      max_leaf = std::max<size_t>(max_leaf, count);
      return self;
    };
    if (count <= kLeafSize) return make_leaf();
    if (level >= kMedianLevel) {
      // Pathological input (SAH keeps peeling off a few triangles): object-median split on the
      // widest axis keeps the depth, and with it the traversal stack, bounded.
      int axis = 0;
      const Eigen::Vector3d ext = cbox.hi - cbox.lo;
      ext.maxCoeff(&axis);
      uint32_t* b = order.data() + first;
      std::nth_element(b, b + count / 2, b + count,
                       [&](uint32_t x, uint32_t y) { return prims[x].centroid[axis] < prims[y].centroid[axis]; });
      build(first, count / 2, level + 1);
      nodes[self].right = build(first + count / 2, count - count / 2, level + 1);
      return self;
    }

    // Binned SAH over the centroid bounds, on all three axes.
    double best_cost = std::numeric_limits<double>::infinity();
    int best_axis = -1, best_split = 0;
    for (int axis = 0; axis < 3; ++axis) {
      const double c0 = cbox.lo[axis], extent = cbox.hi[axis] - cbox.lo[axis];
      if (!(extent > 0.0)) continue;
      std::array<Box, kBins> bins;
      std::array<uint32_t, kBins> cnt{};
      const double scale = kBins / extent;
      for (uint32_t i = first; i < first + count; ++i) {
        const Prim& p = prims[order[i]];
        const int b = std::min(kBins - 1, static_cast<int>((p.centroid[axis] - c0) * scale));
        bins[b].grow(p.box);
        ++cnt[b];
      }
      std::array<double, kBins> right_area{};
      std::array<uint32_t, kBins> right_cnt{};
      Box acc;
      uint32_t n = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(bins[b]);
        n += cnt[b];
        right_area[b] = acc.area();
        right_cnt[b] = n;
      }
      acc = Box();
      n = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        acc.grow(bins[b]);
        n += cnt[b];
        if (n == 0 || right_cnt[b + 1] == 0) continue;
        const double cost = acc.area() * n + right_area[b + 1] * right_cnt[b + 1];
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = axis;
          best_split = b;
        }
      }
    }
    const double leaf_cost = kTriangleCost * count;
    const double split_cost = best_axis < 0 ? std::numeric_limits<double>::infinity()
                                            : kTraversalCost + kTriangleCost * best_cost / box.area();
    uint32_t mid;
    if (best_axis >= 0 && (split_cost < leaf_cost || count > kMaxLeafCount)) {
      const double c0 = cbox.lo[best_axis], scale = kBins / (cbox.hi[best_axis] - cbox.lo[best_axis]);
      auto* it = std::partition(order.data() + first, order.data() + first + count, [&](uint32_t i) {
        const int b = std::min(kBins - 1, static_cast<int>((prims[i].centroid[best_axis] - c0) * scale));
        return b <= best_split;
      });
      mid = static_cast<uint32_t>(it - order.data());
    } else if (count > kMaxLeafCount) {
      // All centroids coincide (or SAH found nothing): split in the middle to bound leaf size.
      mid = first + count / 2;
    } else {
      return make_leaf();
    }
    if (mid == first || mid == first + count) mid = first + count / 2;
    build(first, mid - first, level + 1);
    const uint32_t right = build(mid, first + count - mid, level + 1);
    nodes[self].right = right;
    return self;
  }
};

}  // namespace

Error TriangleBvh::build(const double* v, size_t nv, const uint32_t* t, size_t nt, const uint32_t* te,
                         TriangleBvh* out) {
  if (nt == 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "mesh has no triangles");
  if (!v || !t) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "mesh arrays are NULL");
  if (nt >= kNoElement) return make_error(BIMPROJ_E_OUT_OF_RANGE, "too many triangles");
  for (size_t i = 0; i < 3 * nv; ++i)
    if (!std::isfinite(v[i]))
      return make_error(BIMPROJ_E_NOT_FINITE, "mesh vertex " + std::to_string(i / 3) + " is NaN or infinite");
  for (size_t i = 0; i < 3 * nt; ++i)
    if (t[i] >= nv)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "triangle " + std::to_string(i / 3) + " uses vertex " +
                                                    std::to_string(t[i]) + " >= vertex count " + std::to_string(nv));

  TriangleBvh b;
  Box all;
  for (size_t i = 0; i < nv; ++i) all.grow(Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
  b.origin_ = 0.5 * (all.lo + all.hi);
  auto vert = [&](uint32_t k) -> Eigen::Vector3d {
    return Eigen::Vector3d(v[3 * k], v[3 * k + 1], v[3 * k + 2]) - b.origin_;
  };

  std::vector<Prim> prims;
  std::vector<Tri> raw;
  prims.reserve(nt);
  raw.reserve(nt);
  for (size_t i = 0; i < nt; ++i) {
    const Eigen::Vector3d a = vert(t[3 * i]), c1 = vert(t[3 * i + 1]), c2 = vert(t[3 * i + 2]);
    const Eigen::Vector3d e1 = c1 - a, e2 = c2 - a;
    if (e1.cross(e2).squaredNorm() <= 0.0) continue;  // zero area: invisible to every ray
    Prim p;
    p.box.grow(a);
    p.box.grow(c1);
    p.box.grow(c2);
    p.centroid = (a + c1 + c2) / 3.0;
    p.tri = static_cast<uint32_t>(raw.size());
    prims.push_back(p);
    raw.push_back(Tri{a, e1, e2, static_cast<uint32_t>(i), te ? te[i] : kNoElement});
  }
  if (raw.empty()) return make_error(BIMPROJ_E_GEOMETRY, "every triangle of the mesh has zero area");

  Builder bl{prims, {}, {}, 0, 0};
  bl.order.resize(prims.size());
  for (uint32_t i = 0; i < prims.size(); ++i) bl.order[i] = i;
  bl.nodes.reserve(2 * prims.size());
  bl.build(0, static_cast<uint32_t>(prims.size()), 0);

  b.tris_.resize(prims.size());
  for (size_t i = 0; i < prims.size(); ++i) b.tris_[i] = raw[prims[bl.order[i]].tri];
  b.nodes_.resize(bl.nodes.size());
  for (size_t i = 0; i < bl.nodes.size(); ++i) {
    const auto& r = bl.nodes[i];
    Node& n = b.nodes_[i];
    for (int k = 0; k < 3; ++k) {
      n.lo[k] = r.box.lo[k];
      n.hi[k] = r.box.hi[k];
    }
    n.count = r.count;
    n.first = r.count ? r.first : r.right;
  }
  b.lo_ = all.lo - b.origin_;
  b.hi_ = all.hi - b.origin_;
  b.stats_ = BvhStats{b.tris_.size(), b.nodes_.size(), bl.depth, bl.max_leaf};
  *out = std::move(b);
  return Error::ok();
}

// Möller–Trumbore in double precision; edges inclusive so that a ray through a shared edge
// hits one of the two triangles (no cracks between triangles of one wall).
inline bool TriangleBvh::hit_tri(const Tri& tr, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                 double* t) const {
  const Eigen::Vector3d p = d.cross(tr.e2);
  const double det = tr.e1.dot(p);
  if (det == 0.0) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - tr.v0;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Eigen::Vector3d q = s.cross(tr.e1);
  const double w = d.dot(q) * inv;
  if (w < 0.0 || u + w > 1.0) return false;
  const double tt = tr.e2.dot(q) * inv;
  if (!(tt > t_min && tt < *t)) return false;
  *t = tt;
  return true;
}

void TriangleBvh::finish(const Tri& tr, double t, const Eigen::Vector3d& d, RayHit* hit) const {
  Eigen::Vector3d n = tr.e1.cross(tr.e2).normalized();
  if (n.dot(d) > 0.0) n = -n;
  hit->t = t;
  hit->triangle = tr.id;
  hit->element = tr.element;
  hit->normal = n;
}

bool TriangleBvh::intersect(const Eigen::Vector3d& o_in, const Eigen::Vector3d& d, double t_min, double t_max,
                            RayHit* hit) const {
  if (nodes_.empty()) return false;
  const Eigen::Vector3d o = o_in - origin_;
  const Eigen::Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  // Slab test; t_max slightly widened (relative) so that hits exactly on a box face survive rounding.
  auto box_hit = [&](const Node& n, double tmax, double* tnear) {
    double t0 = t_min, t1 = tmax * (1.0 + kSlabSlack) + kSlabSlack;
    for (int k = 0; k < 3; ++k) {
      double a = (n.lo[k] - o[k]) * inv[k], b = (n.hi[k] - o[k]) * inv[k];
      if (a > b) std::swap(a, b);
      // 0 * inf = NaN when the ray lies in a slab plane: treat as inside the slab.
      if (!(a <= t1)) {
        if (a == a) return false;
        a = t0;
      }
      if (!(b >= t0)) {
        if (b == b) return false;
        b = t1;
      }
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return false;
    }
    *tnear = t0;
    return true;
  };
  double best = t_max;
  int best_tri = -1;
  uint32_t stack[kStack];
  int sp = 0;
  double tn;
  if (!box_hit(nodes_[0], best, &tn)) return false;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& n = nodes_[stack[--sp]];
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i)
        if (hit_tri(tris_[i], o, d, t_min, &best)) best_tri = static_cast<int>(i);
      continue;
    }
    const uint32_t self = static_cast<uint32_t>(&n - nodes_.data());
    const uint32_t l = self + 1, r = n.first;
    double tl, tr;
    const bool hl = box_hit(nodes_[l], best, &tl), hr = box_hit(nodes_[r], best, &tr);
    if (hl && hr) {
      if (tl <= tr) {
        stack[sp++] = r;
        stack[sp++] = l;
      } else {
        stack[sp++] = l;
        stack[sp++] = r;
      }
    } else if (hl) {
      stack[sp++] = l;
    } else if (hr) {
      stack[sp++] = r;
    }
  }
  if (best_tri < 0) return false;
  finish(tris_[best_tri], best, d, hit);
  return true;
}

bool TriangleBvh::intersect_brute_force(const Eigen::Vector3d& o_in, const Eigen::Vector3d& d, double t_min,
                                        double t_max, RayHit* hit) const {
  const Eigen::Vector3d o = o_in - origin_;
  double best = t_max;
  int best_tri = -1;
  for (size_t i = 0; i < tris_.size(); ++i)
    if (hit_tri(tris_[i], o, d, t_min, &best)) best_tri = static_cast<int>(i);
  if (best_tri < 0) return false;
  finish(tris_[best_tri], best, d, hit);
  return true;
}

}  // namespace bimproj::sim
