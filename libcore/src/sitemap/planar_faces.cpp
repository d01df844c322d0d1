// SPDX-License-Identifier: Apache-2.0
#include "sitemap/planar_faces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "geometry/tolerances.hpp"

namespace bimproj::sitemap {

namespace {

// A triangle whose doubled area is below this is degenerate (no normal) [m^2].
constexpr double kMinTwiceAreaM2 = 1e-12;
// A vertex splits an edge only strictly inside it: its parameter along the edge beyond this of either end.
constexpr double kEdgeParamEps = 1e-9;
// Boundary rings are traced and simplified at this multiple of the weld tolerance.
constexpr int kRingTolOfWeld = 10;
// A component's area as sitemap_build computed it, ported as it was: 0.5 * |sum of the triangles'
// signed areas|, i.e. 0.25 * |sum of their doubled (shoelace) areas|. So half the component's
// area is what is compared with min_area.
constexpr double kComponentAreaOfShoelace = 0.25;

using Vec2 = Eigen::Vector2d;
using Ring2 = std::vector<Vec2>;

uint64_t edge_key(uint32_t p, uint32_t q) { return (static_cast<uint64_t>(p) << 32) | q; }

double signed_area(const Ring2& r) {
  double a = 0.0, b = 0.0;
  const size_t n = r.size();
  for (size_t i = 0; i < n; ++i) {
    a += r[i].x() * r[(i + 1) % n].y();
    b += r[(i + 1) % n].x() * r[i].y();
  }
  return 0.5 * (a - b);
}

bool inside(const Vec2& pt, const Ring2& ring) {
  bool in = false;
  const size_t n = ring.size();
  for (size_t i = 0; i < n; ++i) {
    const double x1 = ring[i].x(), y1 = ring[i].y(), x2 = ring[(i + 1) % n].x(), y2 = ring[(i + 1) % n].y();
    if ((y1 > pt.y()) != (y2 > pt.y()) && pt.x() < x1 + (pt.y() - y1) * (x2 - x1) / (y2 - y1)) in = !in;
  }
  return in;
}

// Welded vertices in the order of their quantised keys (as numpy's unique over rows), each the
// first input vertex with that key; `inv` maps input vertices to welded ones.
void weld(const double* v, size_t nv, double tol, std::vector<Eigen::Vector3d>* out, std::vector<uint32_t>* inv) {
  Eigen::Vector3d base = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < nv; ++i) base = base.cwiseMin(Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
  std::vector<std::array<int64_t, 3>> key(nv);
  for (size_t i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) key[i][c] = static_cast<int64_t>(std::nearbyint((v[3 * i + c] - base[c]) / tol));
  std::vector<uint32_t> order(nv);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  inv->assign(nv, 0);
  out->clear();
  for (size_t k = 0; k < nv; ++k) {
    const uint32_t i = order[k];
    if (k == 0 || key[i] != key[order[k - 1]]) out->emplace_back(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    (*inv)[i] = static_cast<uint32_t>(out->size() - 1);
  }
}

struct Group {
  Eigen::Vector3d normal;
  double offset;
  std::vector<uint32_t> tris;  // ascending triangle ids
};

std::vector<Group> plane_groups(const std::vector<Eigen::Vector3d>& v, const std::vector<std::array<uint32_t, 3>>& t,
                                const PlanarSettings& s) {
  const size_t m = t.size();
  std::vector<Eigen::Vector3d> n(m, Eigen::Vector3d::Zero());
  std::vector<double> area2(m);
  std::vector<char> unassigned(m);
  for (size_t i = 0; i < m; ++i) {
    const Eigen::Vector3d &a = v[t[i][0]], &b = v[t[i][1]], &c = v[t[i][2]];
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    area2[i] = cr.norm();
    unassigned[i] = area2[i] > kMinTwiceAreaM2;
    if (unassigned[i]) n[i] = cr / area2[i];
  }
  std::vector<uint32_t> order(m);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return area2[x] > area2[y]; });
  std::vector<Group> groups;
  for (const uint32_t seed : order) {
    if (!unassigned[seed]) continue;
    const Eigen::Vector3d ns = n[seed];
    const double ds = ns.dot(v[t[seed][0]]);
    Group g;
    for (uint32_t i = 0; i < m; ++i) {
      if (!unassigned[i] || !(n[i].dot(ns) >= s.cos_normal_tol)) continue;
      double dist = 0.0;
      for (int k = 0; k < 3; ++k) dist = std::max(dist, std::abs(v[t[i][k]].dot(ns) - ds));
      if (dist <= s.plane_tol) g.tris.push_back(i);
    }
    Eigen::Vector3d nm = Eigen::Vector3d::Zero();
    double wsum = 0.0;
    for (const uint32_t i : g.tris) {
      unassigned[i] = 0;
      nm += n[i] * area2[i];
    }
    nm /= nm.norm();
    double off = 0.0;
    for (const uint32_t i : g.tris) {
      const Eigen::Vector3d cent = (v[t[i][0]] + v[t[i][1]] + v[t[i][2]]) / 3.0;
      off += cent.dot(nm) * area2[i];
      wsum += area2[i];
    }
    g.normal = nm;
    g.offset = off / wsum;
    groups.push_back(std::move(g));
  }
  return groups;
}

// Edge-connected components of `tris` (indices into it), ordered by their smallest member.
std::vector<std::vector<uint32_t>> components(const std::vector<std::array<uint32_t, 3>>& tris) {
  std::vector<uint32_t> parent(tris.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t i) {
    while (parent[i] != i) {
      parent[i] = parent[parent[i]];
      i = parent[i];
    }
    return i;
  };
  std::unordered_map<uint64_t, uint32_t> owner;
  owner.reserve(3 * tris.size());
  for (uint32_t k = 0; k < tris.size(); ++k) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t p = tris[k][e], q = tris[k][(e + 1) % 3];
      const auto it = owner.emplace(edge_key(std::min(p, q), std::max(p, q)), k).first;
      if (it->second != k) {
        const uint32_t ra = find(it->second), rb = find(k);
        if (ra != rb) parent[ra] = rb;
      }
    }
  }
  std::vector<std::vector<uint32_t>> out;
  std::unordered_map<uint32_t, size_t> slot;
  for (uint32_t k = 0; k < tris.size(); ++k) {
    const auto it = slot.emplace(find(k), out.size()).first;
    if (it->second == out.size()) out.emplace_back();
    out[it->second].push_back(k);
  }
  return out;
}

// Directed edges without an opposite twin, each as often as its count exceeds its twin's, in
// the order of first occurrence (Python's dict order).
std::vector<std::pair<uint32_t, uint32_t>> unmatched(const std::vector<std::pair<uint32_t, uint32_t>>& all) {
  std::unordered_map<uint64_t, int> count;
  std::vector<std::pair<uint32_t, uint32_t>> first;
  count.reserve(2 * all.size());
  for (const auto& e : all)
    if (count[edge_key(e.first, e.second)]++ == 0) first.push_back(e);
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (const auto& e : first) {
    const int k = count[edge_key(e.first, e.second)];
    const auto o = count.find(edge_key(e.second, e.first));
    const int opp = o == count.end() ? 0 : o->second;
    for (int i = 0; i < k - opp; ++i) out.push_back(e);
  }
  return out;
}

std::vector<std::vector<uint32_t>> boundary_loops(const std::vector<Vec2>& p2,
                                                  const std::vector<std::array<uint32_t, 3>>& tris, double tol) {
  std::vector<std::pair<uint32_t, uint32_t>> all;
  all.reserve(3 * tris.size());
  for (const auto& t : tris) {
    all.emplace_back(t[0], t[1]);
    all.emplace_back(t[1], t[2]);
    all.emplace_back(t[2], t[0]);
  }
  std::vector<std::pair<uint32_t, uint32_t>> edges = unmatched(all);
  // T-junctions: a boundary vertex lying inside another boundary edge splits it.
  std::vector<uint32_t> verts;
  for (const auto& e : edges) {
    verts.push_back(e.first);
    verts.push_back(e.second);
  }
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  if (!verts.empty()) {
    std::vector<std::pair<uint32_t, uint32_t>> split;
    std::vector<std::pair<double, uint32_t>> ids;
    for (const auto& [p, q] : edges) {
      const Vec2 d = p2[q] - p2[p];
      const double L2 = d.dot(d);
      if (L2 <= 0) continue;
      const double L = std::sqrt(L2);
      ids.clear();
      for (const uint32_t i : verts) {
        const Vec2 rel = p2[i] - p2[p];
        const double tpar = rel.dot(d) / L2;
        const double perp = std::abs(rel.x() * d.y() - rel.y() * d.x()) / L;
        if (tpar > kEdgeParamEps && tpar < 1 - kEdgeParamEps && perp <= tol) ids.emplace_back(rel.dot(d), i);
      }
      if (ids.empty()) {
        split.emplace_back(p, q);
        continue;
      }
      std::stable_sort(ids.begin(), ids.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      uint32_t prev = p;
      for (const auto& [_, i] : ids) {
        split.emplace_back(prev, i);
        prev = i;
      }
      split.emplace_back(prev, q);
    }
    edges = unmatched(split);
  }
  // Chain: successors per vertex (taken last first), starting from the first vertex still
  // holding an edge, in insertion order.
  std::unordered_map<uint32_t, size_t> slot;
  std::vector<uint32_t> keys;
  std::vector<std::vector<uint32_t>> succ;
  for (const auto& [p, q] : edges) {
    const auto it = slot.emplace(p, keys.size()).first;
    if (it->second == keys.size()) {
      keys.push_back(p);
      succ.emplace_back();
    }
    succ[it->second].push_back(q);
  }
  std::vector<std::vector<uint32_t>> loops;
  size_t first_live = 0;
  while (true) {
    while (first_live < keys.size() && succ[first_live].empty()) ++first_live;
    if (first_live == keys.size()) break;
    const uint32_t start = keys[first_live];
    std::vector<uint32_t> loop{start};
    uint32_t cur = start;
    for (size_t step = 0; step < edges.size() + 1; ++step) {
      const auto it = slot.find(cur);
      if (it == slot.end() || succ[it->second].empty()) break;
      const uint32_t nxt = succ[it->second].back();
      succ[it->second].pop_back();
      if (nxt == start) break;
      loop.push_back(nxt);
      cur = nxt;
    }
    if (loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

// Drop vertices on a straight line between their neighbours (triangulation leaves many).
Ring2 simplify(Ring2 pts, double tol) {
  bool changed = true;
  while (changed && pts.size() > 3) {
    changed = false;
    const size_t n = pts.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2 &a = pts[(i + n - 1) % n], &b = pts[i], &c = pts[(i + 1) % n];
      const Vec2 d = c - a;
      const double L = std::hypot(d.x(), d.y());
      if (L == 0 || std::abs((b.x() - a.x()) * d.y() - (b.y() - a.y()) * d.x()) / L <= tol) {
        pts.erase(pts.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        break;
      }
    }
  }
  return pts;
}

Vec2 mean2(const Ring2& r) {
  Vec2 s = Vec2::Zero();
  for (const auto& p : r) s += p;
  return s / static_cast<double>(r.size());
}

}  // namespace

std::vector<PlanarFace> planar_faces(const double* vertices, size_t nv, const uint32_t* triangles, size_t nt,
                                     const PlanarSettings& s) {
  std::vector<PlanarFace> faces;
  if (nt == 0 || nv == 0) return faces;
  std::vector<Eigen::Vector3d> v;
  std::vector<uint32_t> inv;
  weld(vertices, nv, s.weld_tol, &v, &inv);
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& p : v) origin += p;
  origin /= static_cast<double>(v.size());
  for (auto& p : v) p -= origin;  // local coordinates keep the 2-D work precise far from the bim origin
  std::vector<std::array<uint32_t, 3>> t(nt);
  for (size_t i = 0; i < nt; ++i)
    for (int k = 0; k < 3; ++k) t[i][k] = inv[triangles[3 * i + k]];
  const double ring_tol = s.weld_tol * kRingTolOfWeld;
  std::vector<Vec2> p2(v.size());
  for (const Group& g : plane_groups(v, t, s)) {
    // in-plane basis (u, w) with u x w = n, so CCW in 2-D is CCW about the normal
    const Eigen::Vector3d& nrm = g.normal;
    const Eigen::Vector3d helper =
        std::abs(nrm.z()) < kHelperAxisMaxAbsZ ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(1, 0, 0);
    Eigen::Vector3d u = helper.cross(nrm);
    u /= u.norm();
    const Eigen::Vector3d w = nrm.cross(u);
    for (size_t i = 0; i < v.size(); ++i) p2[i] = Vec2(v[i].dot(u), v[i].dot(w));
    std::vector<std::array<uint32_t, 3>> gt;
    gt.reserve(g.tris.size());
    for (const uint32_t i : g.tris) gt.push_back(t[i]);
    for (const auto& comp : components(gt)) {
      std::vector<std::array<uint32_t, 3>> tris;
      tris.reserve(comp.size());
      double a2 = 0.0;
      for (const uint32_t k : comp) {
        const auto& tr = gt[k];
        tris.push_back(tr);
        const Vec2 &a = p2[tr[0]], &b = p2[tr[1]], &c = p2[tr[2]];
        a2 += (a.x() * b.y() + b.x() * c.y() + c.x() * a.y()) - (b.x() * a.y() + c.x() * b.y() + a.x() * c.y());
      }
      if (kComponentAreaOfShoelace * std::abs(a2) < s.min_area) continue;
      std::vector<Ring2> outers, holes;
      for (const auto& lp : boundary_loops(p2, tris, ring_tol)) {
        Ring2 r;
        r.reserve(lp.size());
        for (const uint32_t i : lp) r.push_back(p2[i]);
        r = simplify(std::move(r), ring_tol);
        if (r.size() < 3) continue;
        const double a = signed_area(r);
        if (a > 0) outers.push_back(std::move(r));
        else if (a < 0) holes.push_back(std::move(r));
      }
      std::stable_sort(outers.begin(), outers.end(),
                       [](const Ring2& a, const Ring2& b) { return signed_area(a) > signed_area(b); });
      for (const Ring2& outer : outers) {
        std::vector<Ring2> mine, rest;
        for (auto& h : holes) (inside(mean2(h), outer) ? mine : rest).push_back(std::move(h));
        holes = std::move(rest);
        double area = signed_area(outer);
        for (const auto& h : mine) area += signed_area(h);
        if (area < s.min_area) continue;
        PlanarFace f;
        f.normal = nrm;
        f.offset = g.offset + nrm.dot(origin);
        f.area = area;
        auto lift = [&](const Ring2& r) {
          std::vector<Eigen::Vector3d> out;
          out.reserve(r.size());
          for (const auto& p : r) out.push_back(origin + p.x() * u + p.y() * w + g.offset * nrm);
          return out;
        };
        f.rings.push_back(lift(outer));
        for (const auto& h : mine) f.rings.push_back(lift(h));
        faces.push_back(std::move(f));
      }
    }
  }
  return faces;
}

}  // namespace bimproj::sitemap
