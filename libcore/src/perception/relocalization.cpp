// SPDX-License-Identifier: Apache-2.0
// Re-localisation on a static scan against the BIM surfaces: see relocalization.hpp.
#include "perception/relocalization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include <Eigen/Eigenvalues>

#include "geometry/polygon.hpp"

namespace bimproj {

// Where bimprojd's reloc.* keys had narrower ranges (voxel_fine, inlier_distance, max_rms,
// max_prior_translation, max_prior_rotation, deviation), those won here (issue #15): the daemon's
// keys take their range from this table, and a 1 m RMS gate means nothing to any caller.
std::vector<SettingEntry> RelocalizationSettings::table() {
  return {
      {"cell", &cell, 0.05, 5.0, false, "m", "surface index voxel edge"},
      {"max_gate", &max_gate, 0.01, 5.0, false, "m", "widest correspondence gate the index serves"},
      {"levels", &levels, 1, 8, true, "", "registration levels, coarse to fine"},
      {"voxel_coarse", &voxel_coarse, 0.005, 5.0, false, "m", "downsampling voxel of the coarsest level"},
      {"voxel_fine", &voxel_fine, 0.01, 0.3, false, "m", "downsampling voxel of the finest level"},
      {"gate_coarse", &gate_coarse, 0.005, 5.0, false, "m", "point-to-plane correspondence gate, coarsest level"},
      {"gate_fine", &gate_fine, 0.005, 5.0, false, "m", "point-to-plane correspondence gate, finest level"},
      {"kernel_coarse", &kernel_coarse, 0.001, 5.0, false, "m", "Geman-McClure scale, coarsest level"},
      {"kernel_fine", &kernel_fine, 0.001, 5.0, false, "m", "Geman-McClure scale, finest level"},
      {"polish_min_scale", &polish_min_scale, 0.001, 1.0, false, "m", "smallest Tukey scale of the final polish"},
      {"polish_points", &polish_points, 100, 1e7, true, "", "raw points (strided) the polish runs on, at least ..."},
      {"polish_share", &polish_share, 0.0, 1.0, false, "", "... or this share of the scan when that is more"},
      {"iterations", &iterations, 1, 200, true, "", "Gauss-Newton steps per level at most"},
      {"convergence", &convergence, 1e-9, 0.1, false, "", "a step below this (m and rad) ends a level"},
      {"min_range", &min_range, 0.0, 100.0, false, "m", "scan points closer than this are skipped"},
      {"sensor_x", &sensor_x, -100.0, 100.0, false, "m",
       "LiDAR origin in the base frame, x (surfaces are seen from their normal side)"},
      {"sensor_y", &sensor_y, -100.0, 100.0, false, "m", "LiDAR origin in the base frame, y"},
      {"sensor_z", &sensor_z, -100.0, 100.0, false, "m", "LiDAR origin in the base frame, z"},
      {"visibility_margin", &visibility_margin, 0.0, 100.0, false, "m",
       "a surface facing away from the sensor by more than this pairs with no point"},
      {"max_range", &max_range, 0.1, 1000.0, false, "m", "scan points farther than this are skipped"},
      {"max_points", &max_points, 100, 1e7, true, "", "points at the fine level; beyond it the voxel grows"},
      {"inlier_distance", &inlier_distance, 0.005, 0.5, false, "m", "|residual| of an inlier at the end"},
      {"min_inlier_ratio", &min_inlier_ratio, 0.0, 1.0, false, "", "fewer inliers: poor fit"},
      {"max_rms", &max_rms, 0.001, 0.5, false, "m", "inlier RMS above this: poor fit"},
      {"min_points", &min_points, 6, 1e7, true, "", "points used and inliers, at least"},
      {"min_constraint", &min_constraint, 0.0, 1.0, false, "",
       "smallest scaled Hessian eigenvalue per inlier; below: degenerate"},
      {"max_prior_translation", &max_prior_translation, 0.01, 10.0, false, "m",
       "estimate farther from the prior (the alignment's pose): poor fit"},
      {"max_prior_rotation", &max_prior_rotation, 0.001, 3.1416, false, "rad",
       "estimate turned farther from the prior: poor fit"},
      {"surface_gate", &surface_gate, 0.005, 5.0, false, "m", "points within this of a surface count in its report"},
      {"deviation", &deviation, 0.001, 1.0, false, "m",
       "|mean residual| above this flags the surface (as-built report)"},
      {"deviation_min_points", &deviation_min_points, 1, 1e7, true, "",
       "points a surface needs before it can be flagged"},
      {"prior_sigma", &prior_sigma, 0.001, 1.0, false, "m",
       "1 sigma of the prior's position: decides between explanations within 3 sigma"},
  };
}

// ------------------------------------------------------------------ surface index ---

namespace {

// Labels the scan is registered to. Door leaves count: closed, as modelled, they are what the
// LiDAR sees in the opening (left out, their points paired with the reveals and the wall
// around them and pulled the lab's pose 2-17 mm); open, they are clutter the kernel rejects.
// Windows are left out: glass returns little and what lies behind it is not in the model.
bool registrable(int label) {
  switch (label) {
    case BIMPROJ_LABEL_DOOR:
    case BIMPROJ_LABEL_WALL:
    case BIMPROJ_LABEL_FLOOR:
    case BIMPROJ_LABEL_CEILING:
    case BIMPROJ_LABEL_SLAB:
    case BIMPROJ_LABEL_COLUMN:
    case BIMPROJ_LABEL_COVERING: return true;
    default: return false;
  }
}

// Packed voxel key of p at 1/inv voxels, or false outside the key's range (or not finite).
// Not voxel_coord: std::floor is a libm call on baseline x86-64 (no SSE4.1 round), and a run
// makes a few hundred thousand of these.
inline bool cell_key(const Eigen::Vector3d& p, double inv, uint64_t* key) {
  int64_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double v = p[a] * inv;
    if (!(std::abs(v) < static_cast<double>(kMaxVoxelCoord))) return false;
    const int64_t i = static_cast<int64_t>(v);  // truncates towards zero ...
    c[a] = i - (static_cast<double>(i) > v);    // ... floor for negatives
  }
  *key = voxel_key(c[0], c[1], c[2]);
  return true;
}

// Pairs (cell key, surface) beyond this are refused rather than exhausting memory on a
// huge model with a tiny cell.
constexpr size_t kMaxIndexEntries = size_t(60) * 1000 * 1000;

double dist_segment_2d(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((q - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - q).norm();
}

// Even-odd containment over all rings (holes flip it back) and the distance to the nearest edge.
void region_test(const std::vector<Eigen::Vector2d>& pts, const std::vector<uint32_t>& ring_start,
                 const Eigen::Vector2d& q, bool* inside, double* edge) {
  *inside = false;
  *edge = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < ring_start.size(); ++k) {
    const size_t b = ring_start[k], e = k + 1 < ring_start.size() ? ring_start[k + 1] : pts.size();
    for (size_t i = b; i < e; ++i) {
      const Eigen::Vector2d& a2 = pts[i];
      const Eigen::Vector2d& b2 = pts[i + 1 < e ? i + 1 : b];
      if ((a2.y() > q.y()) != (b2.y() > q.y())) {
        const double x = a2.x() + (q.y() - a2.y()) * (b2.x() - a2.x()) / (b2.y() - a2.y());
        if (q.x() < x) *inside = !*inside;
      }
      *edge = std::min(*edge, dist_segment_2d(q, a2, b2));
    }
  }
}

}  // namespace

bool SurfaceIndex::within_extent(size_t i, const Eigen::Vector3d& q, double slack) const {
  const Region& r = regions_[i];
  const Eigen::Vector3d d = q - r.o;
  const Eigen::Vector2d p(d.dot(r.u), d.dot(r.v));
  // Parity first, with no square roots: most points tested lie inside; only the others need
  // an edge within the slack, and the first one found settles it.
  bool inside = false;
  const size_t rings = r.ring_start.size();
  for (size_t k = 0; k < rings; ++k) {
    const size_t b = r.ring_start[k], e = k + 1 < rings ? r.ring_start[k + 1] : r.pts.size();
    for (size_t j = b; j < e; ++j) {
      const Eigen::Vector2d& a2 = r.pts[j];
      const Eigen::Vector2d& b2 = r.pts[j + 1 < e ? j + 1 : b];
      if ((a2.y() > p.y()) != (b2.y() > p.y()) &&
          p.x() < a2.x() + (p.y() - a2.y()) * (b2.x() - a2.x()) / (b2.y() - a2.y()))
        inside = !inside;
    }
  }
  if (inside) return true;
  for (size_t k = 0; k < rings; ++k) {
    const size_t b = r.ring_start[k], e = k + 1 < rings ? r.ring_start[k + 1] : r.pts.size();
    for (size_t j = b; j < e; ++j)
      if (dist_segment_2d(p, r.pts[j], r.pts[j + 1 < e ? j + 1 : b]) <= slack) return true;
  }
  return false;
}

Error SurfaceIndex::build(const SiteMap& site, double cell, double max_gate) {
  *this = SurfaceIndex();
  std::vector<size_t> use;
  for (size_t i = 0; i < site.surfaces().size(); ++i)
    if (registrable(site.surfaces()[i].label)) use.push_back(i);
  if (use.empty())
    return make_error(BIMPROJ_E_STATE,
                      "the site map has no wall, floor, ceiling, slab, column, covering or door surface");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (size_t i : use)
    for (const auto& v : site.surfaces()[i].polygon.vertices) lo = lo.cwiseMin(v);
  origin_ = lo;
  inv_cell_ = 1.0 / cell;
  const double reach = max_gate + 0.5 * std::sqrt(3.0) * cell;  // any point of a cell within max_gate
  std::vector<std::pair<uint64_t, uint32_t>> entries;
  std::map<std::string, uint32_t> elements;
  for (size_t li = 0; li < use.size(); ++li) {
    const Surface& s = site.surfaces()[use[li]];
    Polygon3 poly = s.polygon;
    for (auto& v : poly.vertices) v -= origin_;
    Plane pl = s.plane;
    pl.offset = s.plane.offset - s.plane.normal.dot(origin_);
    planes_.push_back({pl.normal, pl.offset});
    surface_index_.push_back(use[li]);
    element_.push_back(elements.emplace(s.guid, static_cast<uint32_t>(elements.size())).first->second);
    Region reg;
    reg.o = poly.vertices[0];
    plane_basis(pl.normal, &reg.u, &reg.v);
    for (const auto& v : poly.vertices) reg.pts.emplace_back((v - reg.o).dot(reg.u), (v - reg.o).dot(reg.v));
    reg.ring_start = poly.ring_start;
    const double half_diag = 0.5 * std::sqrt(3.0) * cell;
    Eigen::Vector3d bmin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), bmax = -bmin;
    for (const auto& v : poly.vertices) {
      bmin = bmin.cwiseMin(v);
      bmax = bmax.cwiseMax(v);
    }
    int64_t c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      c0[a] = voxel_coord(bmin[a] - reach, inv_cell_);
      c1[a] = voxel_coord(bmax[a] + reach, inv_cell_);
      if (c0[a] < -kMaxVoxelCoord || c1[a] > kMaxVoxelCoord)
        return make_error(BIMPROJ_E_OUT_OF_RANGE, "site map too large for the index cell (" + s.guid + ")");
    }
    for (int64_t x = c0[0]; x <= c1[0]; ++x)
      for (int64_t y = c0[1]; y <= c1[1]; ++y)
        for (int64_t z = c0[2]; z <= c1[2]; ++z) {
          const Eigen::Vector3d c((x + 0.5) * cell, (y + 0.5) * cell, (z + 0.5) * cell);
          if (std::abs(pl.signed_distance(c)) > reach) continue;  // cheap test first
          const Eigen::Vector3d dc = c - reg.o;
          bool inside = false;
          double edge = 0;
          region_test(reg.pts, reg.ring_start, Eigen::Vector2d(dc.dot(reg.u), dc.dot(reg.v)), &inside, &edge);
          const double in_plane = inside ? 0.0 : edge;
          if (std::hypot(in_plane, pl.signed_distance(c)) > reach) continue;
          // Cells whose every point projects well inside need no extent test at query time.
          const bool interior = inside && edge > half_diag;
          entries.emplace_back(voxel_key(x, y, z), static_cast<uint32_t>(li) | (interior ? 0u : kEdge));
          if (entries.size() > kMaxIndexEntries)
            return make_error(BIMPROJ_E_OUT_OF_RANGE, "site map index would exceed " +
                                                          std::to_string(kMaxIndexEntries) + " entries: raise cell");
        }
    regions_.push_back(std::move(reg));
  }
  std::sort(entries.begin(), entries.end());
  hash_.reserve(entries.size() / 2 + 16);
  for (size_t i = 0; i < entries.size();) {
    const uint64_t key = entries[i].first;
    hash_.insert(key, static_cast<uint32_t>(cell_begin_.size()));
    cell_begin_.push_back(static_cast<uint32_t>(candidates_.size()));
    for (; i < entries.size() && entries[i].first == key; ++i) candidates_.push_back(entries[i].second);
  }
  cell_begin_.push_back(static_cast<uint32_t>(candidates_.size()));
  return Error::ok();
}

void SurfaceIndex::lookup(const Eigen::Vector3d& p, const uint32_t** begin, const uint32_t** end,
                          LookupCache* cache) const {
  *begin = *end = nullptr;
  uint64_t key;
  if (!cell_key(p, inv_cell_, &key)) return;
  if (cache && cache->key == key) {
    *begin = cache->begin;
    *end = cache->end;
    return;
  }
  const uint32_t c = hash_.find(key);
  if (c != VoxelHash::kNone) {
    *begin = candidates_.data() + cell_begin_[c];
    *end = candidates_.data() + cell_begin_[c + 1];
  }
  if (cache) *cache = {key, *begin, *end};
}

// ------------------------------------------------------------------ registration ---

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// A voxel centroid and how many raw points it stands for. Residuals are weighted by that
// count: with equal weights the sparse voxels at the tails of a noisy wall's thickness pull
// its fitted plane towards the nearer voxel boundary (13 mm at 3 cm range noise).
struct WPoint {
  Eigen::Vector3d p;
  double w;
};
using Cloud = std::vector<WPoint>;

// Voxel centroids of `pts` (base frame), so that each level weighs surfaces by area, not by
// how close the LiDAR stood to them.
Cloud voxel_downsample(const Cloud& pts, double voxel) {
  VoxelHash hash;
  hash.reserve(pts.size() / 2 + 16);
  Cloud out;
  const double inv = 1.0 / voxel;
  uint64_t last_key = ~uint64_t(0);  // consecutive points mostly share a voxel: skip the hash then
  uint32_t last = 0;
  for (const auto& x : pts) {
    const Eigen::Vector3d& p = x.p;
    uint64_t key;
    if (!cell_key(p, inv, &key)) continue;
    const uint32_t i = key == last_key ? last : hash.insert(key, static_cast<uint32_t>(out.size()));
    last_key = key;
    last = i;
    if (i == out.size()) {
      out.push_back({p * x.w, x.w});
    } else {
      out[i].p += p * x.w;
      out[i].w += x.w;
    }
  }
  for (auto& x : out) x.p /= x.w;
  return out;
}

// The first pass, straight from the caller's floats: range filter and the fine voxels in one
// go, with no copy of the raw scan.
Cloud voxel_downsample_raw(const float* xyz, size_t n, double min_range, double max_range, double voxel,
                           size_t* finite) {
  VoxelHash hash;
  hash.reserve(n / 4 + 16);
  Cloud out;
  out.reserve(n / 3 + 16);
  const double inv = 1.0 / voxel, r0 = min_range * min_range, r1 = max_range * max_range;
  *finite = 0;
  // A small direct-mapped table of recent voxels in front of the hash: a spinning LiDAR's scan
  // comes column by column, so a voxel seen one column (one ring count) earlier is usually
  // still in it, and the big table's probe is a cache miss.
  constexpr size_t kRecent = 256;
  uint64_t recent_key[kRecent];
  uint32_t recent_val[kRecent];
  std::fill(recent_key, recent_key + kRecent, ~uint64_t(0));
  for (size_t i = 0; i < n; ++i) {
    const float* f = xyz + 3 * i;
    if (!std::isfinite(f[0]) || !std::isfinite(f[1]) || !std::isfinite(f[2])) continue;
    ++*finite;
    const Eigen::Vector3d p(f[0], f[1], f[2]);
    const double rr = p.squaredNorm();
    if (rr < r0 || rr > r1) continue;
    uint64_t key;
    if (!cell_key(p, inv, &key)) continue;
    const size_t slot = static_cast<size_t>((key * 0x9E3779B97F4A7C15ULL) >> 56);
    uint32_t k;
    if (recent_key[slot] == key) {
      k = recent_val[slot];
    } else {
      k = hash.insert(key, static_cast<uint32_t>(out.size()));
      recent_key[slot] = key;
      recent_val[slot] = k;
    }
    if (k == out.size()) {
      out.push_back({p, 1.0});
    } else {
      out[k].p += p;
      out[k].w += 1.0;
    }
  }
  for (auto& x : out) x.p /= x.w;
  return out;
}

// Raw points, every k-th of the finite ones in range, at most `cap`: the final biweight polish
// runs on these. On voxel centroids its truncation is biased — the layers a voxel grid cuts
// through a noisy wall sit asymmetrically about the wall, and the biweight drops the outer
// layer on one side only (4 mm in the lab at a 6 cm voxel); raw noise is symmetric.
Cloud strided_raw(const float* xyz, size_t n, double min_range, double max_range, size_t cap) {
  const double r0 = min_range * min_range, r1 = max_range * max_range;
  // Stride from the input size, not the usable count: one pass, at most `cap` points.
  const size_t stride = std::max<size_t>(1, (n + cap - 1) / std::max<size_t>(cap, 1));
  Cloud out;
  out.reserve(n / stride + 1);
  for (size_t i = 0; i < n; i += stride) {
    const float* f = xyz + 3 * i;
    const double rr = double(f[0]) * f[0] + double(f[1]) * f[1] + double(f[2]) * f[2];
    if (std::isfinite(rr) && rr >= r0 && rr <= r1) out.push_back({Eigen::Vector3d(f[0], f[1], f[2]), 1.0});
  }
  return out;
}

double total_weight(const Cloud& pts) {
  double w = 0;
  for (const auto& x : pts) w += x.w;
  return w;
}

// Nearest candidate plane of q (relative bim) within `gate` that faces the sensor at `o`;
// returns the local plane index or -1, and the signed residual.
// Nearest candidate plane of q (relative bim) within `gate` that faces the sensor at `o`;
// returns the local plane index or -1, and the signed residual. A point within `corner` of a
// second, non-parallel surface is not paired at all: a voxel centroid straddling a wall-floor
// corner lies off both planes, and walls near the robot have more corners in view than those
// far away, which biased the lab's pose by 1-4 mm towards the nearer wall.
inline int correspond(const SurfaceIndex& index, const Eigen::Vector3d& q, const Eigen::Vector3d& o, double margin,
                      double gate, double corner, double* r, SurfaceIndex::LookupCache* cache = nullptr) {
  const uint32_t *b, *e;
  index.lookup(q, &b, &e, cache);
  int best = -1;
  double best_abs = gate;
  const double reach = std::max(gate, corner);
  const Eigen::Vector3d* near_normal = nullptr;  // another surface within `corner`
  bool at_corner = false;
  for (const uint32_t* it = b; it != e; ++it) {
    const uint32_t k = *it & ~SurfaceIndex::kEdge;
    const auto& pl = index.planes()[k];
    const double d = pl.normal.dot(q) - pl.offset;
    const double ad = std::abs(d);
    if (ad > reach || (ad > best_abs && ad > corner) || pl.normal.dot(o - q) <= -margin) continue;
    // Near an edge or a hole, the point must project onto the surface itself (half the gate
    // of slack): a closed door leaf set into its opening is not the wall around it.
    if ((*it & SurfaceIndex::kEdge) && !index.within_extent(k, q, 0.5 * gate)) continue;
    if (ad <= corner) {
      if (near_normal && std::abs(near_normal->dot(pl.normal)) < 0.9) at_corner = true;
      near_normal = &pl.normal;
    }
    if (ad <= best_abs) {
      best_abs = ad;
      best = static_cast<int>(k);
      *r = d;
    }
  }
  return at_corner ? -1 : best;
}

struct Normal {
  Mat6 H = Mat6::Zero();
  Vec6 b = Vec6::Zero();
  double weight = 0, weighted_sq = 0;
  size_t used = 0;
};

// Normal equations of the left increment (t, w) about `c` at pose T: q' = R(w)(q - c) + c + t.
// A point on plane n with u = q - c has the Jacobian (n, u x n), so a plane's share of the
// normal equations follows from its weighted moments of u (1, u, u u^T) and of the residual:
// 15 sums per point instead of the 27 products of the 6x6 outer product, assembled per plane.
Normal accumulate(const SurfaceIndex& index, const Cloud& pts, const Eigen::Isometry3d& T, const Eigen::Vector3d& c,
                  const Eigen::Vector3d& sensor, double margin, double corner, double gate, double kernel,
                  bool tukey = false, std::vector<int32_t>* assoc = nullptr, bool refresh = true,
                  const std::vector<uint8_t>* skip = nullptr) {
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const Eigen::Vector3d o = T * sensor;
  const double inv_k2 = 1.0 / (kernel * kernel);
  if (assoc && assoc->size() != pts.size()) {
    assoc->assign(pts.size(), -1);
    refresh = true;
  }
  struct Sums {
    double w = 0, wr = 0, wrr = 0;
    double u[3] = {0, 0, 0}, ur[3] = {0, 0, 0};
    double uu[6] = {0, 0, 0, 0, 0, 0};  // upper triangle, row-major
    uint32_t plane = 0;
    size_t n = 0;
  };
  std::vector<int32_t> slot(index.planes().size(), -1);
  std::vector<Sums> sums;
  sums.reserve(64);
  SurfaceIndex::LookupCache cache;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d q = R * pts[i].p + t;
    double r = 0;
    int k;
    if (refresh || !assoc) {
      // The voxel look-up is most of a step's cost; small steps reuse the last pairing.
      k = correspond(index, q, o, margin, gate, corner, &r, &cache);
      if (assoc) (*assoc)[i] = k;
    } else {
      k = (*assoc)[i];
      if (k >= 0) {
        const auto& pl = index.planes()[k];
        r = pl.normal.dot(q) - pl.offset;
        if (std::abs(r) > gate) k = -1;
      }
    }
    if (k < 0 || (skip && (*skip)[k])) continue;
    double w;
    if (tukey) {  // biweight: exactly zero beyond the scale, so a moved wall pulls nothing
      const double v = 1.0 - r * r * inv_k2;
      if (v <= 0) continue;
      w = v * v;
    } else {  // Geman-McClure: never zero, so coarse levels still see far surfaces
      const double u = 1.0 + r * r * inv_k2;
      w = 1.0 / (u * u);
    }
    w *= pts[i].w;
    int32_t& sl = slot[k];
    if (sl < 0) {
      sl = static_cast<int32_t>(sums.size());
      sums.emplace_back();
      sums.back().plane = static_cast<uint32_t>(k);
    }
    Sums& S = sums[sl];
    const double ux = q.x() - c.x(), uy = q.y() - c.y(), uz = q.z() - c.z();
    const double wx = w * ux, wy = w * uy, wz = w * uz;
    S.w += w;
    S.wr += w * r;
    S.wrr += w * r * r;
    S.u[0] += wx;
    S.u[1] += wy;
    S.u[2] += wz;
    S.ur[0] += wx * r;
    S.ur[1] += wy * r;
    S.ur[2] += wz * r;
    S.uu[0] += wx * ux;
    S.uu[1] += wx * uy;
    S.uu[2] += wx * uz;
    S.uu[3] += wy * uy;
    S.uu[4] += wy * uz;
    S.uu[5] += wz * uz;
    ++S.n;
  }
  Normal out;
  for (const Sums& S : sums) {
    const Eigen::Vector3d& nrm = index.planes()[S.plane].normal;
    Eigen::Matrix3d nx;  // nx v = n x v; u x n = -nx u, so sum w (u x n)(u x n)^T = nx (sum w u u^T) nx^T
    nx << 0, -nrm.z(), nrm.y(), nrm.z(), 0, -nrm.x(), -nrm.y(), nrm.x(), 0;
    Eigen::Matrix3d uu;
    uu << S.uu[0], S.uu[1], S.uu[2], S.uu[1], S.uu[3], S.uu[4], S.uu[2], S.uu[4], S.uu[5];
    const Eigen::Vector3d su(S.u[0], S.u[1], S.u[2]), sur(S.ur[0], S.ur[1], S.ur[2]);
    const Eigen::Vector3d m = su.cross(nrm);  // sum w (u x n)
    out.H.block<3, 3>(0, 0) += S.w * nrm * nrm.transpose();
    out.H.block<3, 3>(0, 3) += nrm * m.transpose();
    out.H.block<3, 3>(3, 3) += nx * uu * nx.transpose();
    out.b.head<3>() += S.wr * nrm;
    out.b.tail<3>() += sur.cross(nrm);
    out.weight += S.w;
    out.weighted_sq += S.wrr;
    out.used += S.n;
  }
  out.H.block<3, 3>(3, 0) = out.H.block<3, 3>(0, 3).transpose();
  return out;
}

Eigen::Isometry3d apply_increment(const Eigen::Isometry3d& T, const Vec6& d, const Eigen::Vector3d& c) {
  const Eigen::Vector3d w = d.tail<3>();
  const double a = w.norm();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (a > 0) R = Eigen::AngleAxisd(a, w / a).toRotationMatrix();
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.linear() = R;
  D.translation() = c - R * c + d.head<3>();
  Eigen::Isometry3d out = D * T;
  // Keep the rotation orthonormal over many small steps.
  Eigen::Quaterniond q(out.linear());
  out.linear() = q.normalized().toRotationMatrix();
  return out;
}

Eigen::Vector3d centroid_at(const Cloud& pts, const Eigen::Isometry3d& T) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double w = 0;
  for (const auto& x : pts) c += x.w * (T * x.p), w += x.w;
  return w > 0 ? Eigen::Vector3d(c / w) : c;
}

std::string fmt_vec(const Eigen::Vector3d& v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f)", v.x(), v.y(), v.z());
  return buf;
}

// Gauss-Newton (IRLS under the kernel) at one level until the step is below convergence.
// Returns whether it converged; `used` gets the points with a correspondence at the last step.
bool gauss_newton(const SurfaceIndex& index, const Cloud& pts, Eigen::Isometry3d* T, const Eigen::Vector3d& sensor,
                  const RelocalizationSettings& s, double gate, double kernel, size_t max_iter, size_t* used,
                  size_t* iterations, bool tukey = false, double min_used = 0,
                  double max_move = std::numeric_limits<double>::infinity(), const std::vector<uint8_t>* skip = nullptr,
                  std::vector<int32_t>* fresh = nullptr) {
  const Eigen::Vector3d c = centroid_at(pts, *T);
  const Eigen::Isometry3d T0 = *T;
  // `fresh`: pairings the caller just looked up at *T with this gate; the first step uses them.
  std::vector<int32_t> assoc;
  if (fresh && fresh->size() == pts.size()) assoc.swap(*fresh);
  const bool have_first = !assoc.empty();
  bool refresh = true;
  double recent[4] = {1e9, 1e9, 1e9, 1e9};  // last steps in tolerances
  for (size_t it = 0; it < max_iter; ++it) {
    const Normal ne = accumulate(index, pts, *T, c, sensor, s.visibility_margin, s.voxel_fine, gate, kernel, tukey,
                                 &assoc, refresh && !(it == 0 && have_first), skip);
    ++*iterations;
    *used = ne.used;
    if (ne.used < 6) return false;
    // Too few points in the gate at the start: this level cannot settle from here.
    if (it == 0 && static_cast<double>(ne.used) < min_used * static_cast<double>(pts.size())) return false;
    // A whisper of damping keeps the step finite in a degenerate scene; the checks judge
    // degeneracy on the undamped Hessian.
    const Mat6 H = ne.H + Mat6::Identity() * (1e-9 * std::max(ne.H.trace(), 1e-12));
    const Vec6 d = -H.ldlt().solve(ne.b);
    if (!d.allFinite()) return false;
    *T = apply_increment(*T, d, c);
    // Converged when the step is below `convergence` or a tenth of the pose's own standard
    // deviation (sigma^2 H^-1): at 3 cm range noise the pairing flickers at 1e-5 m, far inside
    // what the data can resolve, and chasing it only burns iterations.
    double tol_t = s.convergence, tol_w = s.convergence;
    if (ne.weight > 12) {
      const double sigma2 = ne.weighted_sq / (ne.weight - 6);
      const Mat6 C = H.ldlt().solve(Mat6::Identity()) * sigma2;
      tol_t = std::max(tol_t, 0.1 * std::sqrt(std::max(0.0, C.block<3, 3>(0, 0).trace())));
      tol_w = std::max(tol_w, 0.1 * std::sqrt(std::max(0.0, C.block<3, 3>(3, 3).trace())));
    }
    const bool small = d.head<3>().norm() < tol_t && d.tail<3>().norm() < tol_w;
    // A biweight with a wall a few sigma off flickers its pairings: steps that stay bounded at a
    // few tolerances for four iterations are converged as far as the data can tell.
    recent[it % 4] = std::max(d.head<3>().norm() / tol_t, d.tail<3>().norm() / tol_w);
    if (it >= 7 && *std::max_element(recent, recent + 4) < 4.0) return true;
    if (small && !refresh) {
      refresh = true;  // converged on reused pairs: confirm with a fresh look-up
      continue;
    }
    if (small) return true;
    // Wandering farther than the caller accepts: stop paying for it.
    const Eigen::Isometry3d D = T0.inverse() * *T;
    if (D.translation().norm() + 3.0 * Eigen::AngleAxisd(D.linear()).angle() > max_move) return false;
    // Pairs are looked up again once the scan has moved by a tenth of the gate.
    refresh = d.head<3>().norm() + 3.0 * d.tail<3>().norm() > 0.1 * gate;
  }
  return false;
}

// The residual pass of check_registration at pose T: each point's surface (for the Hessian),
// the weighted inlier sums and each surface's residual moments within surface_gate.
struct ResidualPass {
  std::vector<int32_t> assoc;
  double inliers = 0, sq = 0, radius_sq = 0, radius_w = 0;
  std::vector<double> cnt, sum, sum_sq;
};

ResidualPass residual_pass(const SurfaceIndex& index, const Cloud& pts, const Eigen::Isometry3d& T,
                           const Eigen::Vector3d& c, const Eigen::Vector3d& sensor, const RelocalizationSettings& s) {
  ResidualPass rp;
  rp.assoc.assign(pts.size(), -1);  // one look-up pass serves the report and the Hessian
  SurfaceIndex::LookupCache cache;
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const Eigen::Vector3d o = T * sensor;
  rp.cnt.assign(index.planes().size(), 0.0);
  rp.sum.assign(index.planes().size(), 0.0);
  rp.sum_sq.assign(index.planes().size(), 0.0);
  for (const auto& x : pts) {
    const Eigen::Vector3d q = R * x.p + t;
    const double pw = x.w;
    double r = 0;
    const int k =
        correspond(index, q, o, s.visibility_margin, std::max(s.surface_gate, s.gate_fine), s.voxel_fine, &r, &cache);
    if (k < 0) continue;
    rp.assoc[&x - pts.data()] = k;
    if (std::abs(r) <= s.surface_gate) {
      rp.cnt[k] += pw;
      rp.sum[k] += pw * r;
      rp.sum_sq[k] += pw * r * r;
    }
    if (std::abs(r) <= s.inlier_distance) {
      rp.inliers += pw;
      rp.sq += pw * r * r;
      rp.radius_sq += pw * (q - c).squaredNorm();
      rp.radius_w += pw;
    }
  }
  return rp;
}

// Degeneracy: the Hessian with rotations scaled to displacements at the scan's RMS radius,
// per unit weight, so one threshold serves small rooms and halls.
void report_degeneracy(const Normal& n, const ResidualPass& rp, const RelocalizationSettings& s,
                       RelocalizationResult* out) {
  const double L = rp.radius_w > 0 ? std::max(0.1, std::sqrt(rp.radius_sq / rp.radius_w)) : 1.0;
  Vec6 scale;
  scale << 1, 1, 1, 1 / L, 1 / L, 1 / L;
  Mat6 Hs = scale.asDiagonal() * n.H * scale.asDiagonal();
  if (n.weight > 0) Hs /= n.weight;
  Eigen::SelfAdjointEigenSolver<Mat6> es(Hs);
  out->eigenvalues = es.eigenvalues();
  out->degenerate.clear();
  for (int i = 0; i < 6; ++i) {
    if (n.weight > 0 && es.eigenvalues()[i] >= s.min_constraint) continue;
    const Vec6 v = es.eigenvectors().col(i);
    DegenerateDirection d;
    if (v.head<3>().norm() >= v.tail<3>().norm()) {
      d.direction = v.head<3>().normalized();
      d.kind = 0;
    } else {
      d.direction = v.tail<3>().normalized();
      d.kind = 1;
    }
    // Report directions with a positive dominant component, so the same degeneracy reads
    // the same way every run.
    int m = 0;
    d.direction.cwiseAbs().maxCoeff(&m);
    if (d.direction[m] < 0) d.direction = -d.direction;
    out->degenerate.push_back(d);
  }
}

// Covariance sigma^2 H^-1 in (t about c, w), moved to increments about the base origin:
// q' = q + w x (q - p0) + t' with t' = t + w x (p0 - c) = t - [p0 - c]x w.
void report_covariance(const Normal& n, const Eigen::Vector3d& t, const Eigen::Vector3d& c, RelocalizationResult* out) {
  const double dof = n.weight - 6.0;
  const double sigma2 = dof > 0 ? n.weighted_sq / dof : std::numeric_limits<double>::infinity();
  Eigen::FullPivLU<Mat6> lu(n.H);
  if (n.weight > 0 && lu.isInvertible() && std::isfinite(sigma2)) {
    const Mat6 C = sigma2 * lu.inverse();
    const Eigen::Vector3d a = t - c;  // p0 - c, p0 = base origin in relative bim
    Eigen::Matrix3d ax;
    ax << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    Mat6 A = Mat6::Identity();
    A.block<3, 3>(0, 3) = -ax;
    out->covariance = A * C * A.transpose();
  } else {
    out->covariance.setConstant(std::numeric_limits<double>::infinity());
  }
}

// Per-surface residuals of the surfaces with enough points, the furthest off first.
void report_surfaces(const SurfaceIndex& index, const ResidualPass& rp, const RelocalizationSettings& s,
                     RelocalizationResult* out) {
  out->surfaces.clear();
  for (size_t k = 0; k < rp.cnt.size(); ++k) {
    if (rp.cnt[k] < s.deviation_min_points) continue;
    SurfaceResidual r;
    r.surface_index = index.surface_of(k);
    r.local = k;
    r.points = static_cast<size_t>(std::lround(rp.cnt[k]));
    r.mean = rp.sum[k] / rp.cnt[k];
    r.rms = std::sqrt(rp.sum_sq[k] / rp.cnt[k]);
    r.flagged = std::abs(r.mean) > s.deviation;
    out->surfaces.push_back(r);
  }
  std::sort(out->surfaces.begin(), out->surfaces.end(),
            [](const SurfaceResidual& a, const SurfaceResidual& b) { return std::abs(a.mean) > std::abs(b.mean); });
}

// Trust checks at the final pose: inliers, RMS, degeneracy, covariance, per-surface residuals.
void check_registration(const SurfaceIndex& index, const Cloud& pts, const Eigen::Isometry3d& T,
                        const RelocalizationSettings& s, RelocalizationResult* out) {
  const Eigen::Vector3d c = centroid_at(pts, T);
  const Eigen::Vector3d sensor(s.sensor_x, s.sensor_y, s.sensor_z);
  ResidualPass rp = residual_pass(index, pts, T, c, sensor, s);
  const Normal n = accumulate(index, pts, T, c, sensor, s.visibility_margin, s.voxel_fine, s.gate_fine, s.kernel_fine,
                              false, &rp.assoc, false);
  const double total = total_weight(pts);
  out->inliers = static_cast<size_t>(std::lround(rp.inliers));
  out->inlier_ratio = total > 0 ? rp.inliers / total : 0.0;
  out->rms = rp.inliers > 0 ? std::sqrt(rp.sq / rp.inliers) : 0.0;
  report_degeneracy(n, rp, s, out);
  report_covariance(n, T.translation(), c, out);
  report_surfaces(index, rp, s, out);
}

std::string degeneracy_text(const std::vector<DegenerateDirection>& d) {
  std::string t;
  for (const auto& x : d) {
    if (!t.empty()) t += ", ";
    t += (x.kind == 0 ? "translation along " : "rotation about ") + fmt_vec(x.direction);
  }
  return t;
}

// Final polish: Tukey's biweight at a scale from the residuals themselves (3 x the MAD sigma
// of the points in the fine gate, within [polish_min_scale, gate_fine]). Geman-McClure never
// lets go of a surface a few sigma off — a wall moved 5 cm still pulled the pose by 3-4 mm
// in the lab — while the biweight gives it exactly zero weight.
bool polish(const SurfaceIndex& index, const Cloud& pts, const Eigen::Vector3d& sensor, const RelocalizationSettings& s,
            Eigen::Isometry3d* T, size_t* iterations, const std::vector<uint8_t>* skip = nullptr) {
  const Eigen::Vector3d o = *T * sensor;
  std::vector<double> res;
  res.reserve(pts.size());
  // The scale's pairings are the ones the first step would look up: it starts from them.
  std::vector<int32_t> assoc(pts.size(), -1);
  SurfaceIndex::LookupCache cache;
  for (size_t i = 0; i < pts.size(); ++i) {
    double r = 0;
    const int k = correspond(index, *T * pts[i].p, o, s.visibility_margin, s.gate_fine, s.voxel_fine, &r, &cache);
    assoc[i] = k;
    if (k >= 0 && !(skip && (*skip)[k])) res.push_back(std::abs(r));
  }
  if (res.size() < 6) return false;
  auto mid = res.begin() + static_cast<long>(res.size() / 2);
  std::nth_element(res.begin(), mid, res.end());
  const double sigma = 1.4826 * *mid;
  const double scale = std::min(s.gate_fine, std::max(s.polish_min_scale, 3.0 * sigma));
  size_t used = 0;
  Eigen::Isometry3d P = *T;
  if (!gauss_newton(index, pts, &P, sensor, s, s.gate_fine, scale, 2 * static_cast<size_t>(s.iterations), &used,
                    iterations, true, 0, std::numeric_limits<double>::infinity(), skip, &assoc) ||
      static_cast<double>(used) < s.min_inlier_ratio * static_cast<double>(pts.size()))
    return false;
  *T = P;
  return true;
}

// How far apart two poses put the scan: displacement at the scan plus rotation at 3 m [m].
double pose_gap(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, const Eigen::Vector3d& at_base) {
  const Eigen::Isometry3d D = A.inverse() * B;
  return (A * at_base - B * at_base).norm() + Eigen::AngleAxisd(D.linear()).angle() * 3.0;
}

// A pose that explains the scan, and which flagged surface it makes fit ("" for the first).
struct Candidate {
  Eigen::Isometry3d T;
  std::string what;
};

// For each of the (up to 3) well-supported flagged surfaces, the pose that makes it fit, when it
// is a converged, well-supported solution distinct from those found before; appended to cands.
// False (out marked ambiguous) when such a pose does not settle.
bool deviation_candidates(const SurfaceIndex& index, const Cloud& pts, const Cloud& raw, const Eigen::Vector3d& sensor,
                          const RelocalizationSettings& s, const Eigen::Vector3d& at, RelocalizationResult* out,
                          std::vector<Candidate>* cands) {
  const Eigen::Isometry3d T = cands->front().T;
  const size_t min_share =
      std::max(static_cast<size_t>(s.deviation_min_points), static_cast<size_t>(total_weight(pts) / 20));
  int tried = 0;
  for (const SurfaceResidual& f : out->surfaces) {
    if (!f.flagged || f.points < min_share) continue;
    if (++tried > 3) break;
    const Eigen::Vector3d& n = index.planes()[f.local].normal;
    // The pose that makes f fit, polished without the surfaces that are off at it: a wall moved
    // 4 cm is inside the biweight's 3 sigma, and near the robot it outweighs the wall facing it,
    // so a polish that kept it would slide back to the pose that follows it.
    Eigen::Isometry3d A = Eigen::Translation3d(-f.mean * n) * T;
    size_t iters = 0;
    RelocalizationResult at_a;
    check_registration(index, pts, A, s, &at_a);
    std::vector<uint8_t> skip(index.planes().size(), 0);
    for (const auto& r : at_a.surfaces)
      if (r.flagged) skip[r.local] = 1;
    // An alternative that cannot be settled cannot be ruled out either: refuse rather than keep
    // the first pose by default (that once kept a pose that followed a moved wall, 40 mm off).
    if (!polish(index, raw, sensor, s, &A, &iters, &skip)) {
      out->ambiguous = true;
      char buf[200];
      std::snprintf(buf, sizeof buf, "surface %zu is %+.0f mm off the BIM and the pose that fits it does not settle",
                    f.surface_index, f.mean * 1e3);
      out->ambiguity = buf;
      return false;
    }
    check_registration(index, pts, A, s, &at_a);
    if (at_a.inlier_ratio < s.min_inlier_ratio) continue;
    bool distinct = true;
    for (const auto& c : *cands) distinct = distinct && pose_gap(c.T, A, at) > 0.5 * s.deviation;
    if (!distinct) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "surface %zu %+.0f mm", f.surface_index, f.mean * 1e3);
    cands->push_back({A, buf});
  }
  return true;
}

// Elements (distinct GUIDs) with a flagged surface at pose T, counted from `evidence` points.
size_t elements_off(const SurfaceIndex& index, const Cloud& pts, const RelocalizationSettings& s,
                    const Eigen::Isometry3d& T, size_t evidence) {
  RelocalizationResult tmp;
  check_registration(index, pts, T, s, &tmp);
  std::set<uint32_t> els;
  for (const auto& r : tmp.surfaces)
    if (r.flagged && r.points >= evidence) els.insert(index.element_of(r.local));
  return els.size();
}

size_t evidence_points(const Cloud& pts, const RelocalizationSettings& s) {
  return std::max(static_cast<size_t>(s.deviation_min_points), static_cast<size_t>(total_weight(pts) / 200));
}

// The better explanation has fewer elements off the BIM: a wall moved 5 cm disagrees alone,
// while the pose that follows it puts the opposite wall and the door leaf set in it off
// together. Keeps the candidates tied on that count (they go to the prior) and returns it.
// Evidence counts from a smaller share than the candidates came from: a door leaf is a few
// per cent of a scan.
size_t keep_fewest_off(const SurfaceIndex& index, const Cloud& pts, const RelocalizationSettings& s,
                       std::vector<Candidate>* cands) {
  const size_t evidence = evidence_points(pts, s);
  std::vector<size_t> off(cands->size());
  for (size_t i = 0; i < cands->size(); ++i) off[i] = elements_off(index, pts, s, (*cands)[i].T, evidence);
  const size_t fewest = *std::min_element(off.begin(), off.end());
  std::vector<Candidate> tied;
  for (size_t i = 0; i < cands->size(); ++i)
    if (off[i] == fewest) tied.push_back((*cands)[i]);
  cands->swap(tied);
  return fewest;
}

// The pose between the explanations: as built every wall is a few centimetres from where it is
// drawn, and two opposite walls that both moved outwards by 1.7-1.9 cm (the mirrored house,
// seed 1) are 3.5 cm apart at either pose that fits one of them, so each candidate has one wall
// "off" while the pose halfway has none. The biweight polish cannot settle there (the middle of
// two walls 3.5 cm apart is its unstable point: it slid to the wall with more points), so the
// middle is solved for directly: the translation, along the flagged surfaces' normals only, that
// best fits every reported surface's mean residual, each surface counted once (each wall's
// offset is its own; counted by points, the nearer wall would win again). False when it is no
// new pose (within half the deviation of a candidate) or too few inliers support it. It is
// taken only with strictly fewer elements off than every candidate: a wall moved 5 cm alone
// stays off halfway too (its candidate, following the walls that did not move, is the answer).
bool compromise_pose(const SurfaceIndex& index, const Cloud& pts, const RelocalizationSettings& s,
                     const RelocalizationResult& at_first, const Eigen::Vector3d& at,
                     const std::vector<Candidate>& cands, Eigen::Isometry3d* out) {
  const size_t evidence = evidence_points(pts, s);
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();  // flagged normals' scatter: its range is where t may go
  for (const auto& r : at_first.surfaces)
    if (r.flagged && r.points >= evidence)
      F += index.planes()[r.local].normal * index.planes()[r.local].normal.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> fe(F);
  std::vector<Eigen::Vector3d> basis;
  for (int i = 0; i < 3; ++i)
    if (fe.eigenvalues()[i] > 0.1) basis.push_back(fe.eigenvectors().col(i));
  if (basis.empty()) return false;
  const int k = static_cast<int>(basis.size());
  Eigen::MatrixXd B(3, k);
  for (int i = 0; i < k; ++i) B.col(i) = basis[i];
  // Minimise sum over surfaces of (mean + n . B x)^2.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(k, k);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(k);
  for (const auto& r : at_first.surfaces) {
    if (r.points < evidence) continue;
    const Eigen::VectorXd a = B.transpose() * index.planes()[r.local].normal;
    H += a * a.transpose();
    g += a * r.mean;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> he(H);
  if (he.eigenvalues()(0) < 0.1) return false;
  const Eigen::Vector3d t = B * Eigen::VectorXd(-H.ldlt().solve(g));
  const Eigen::Isometry3d M = Eigen::Translation3d(t) * cands.front().T;
  for (const auto& c : cands)
    if (pose_gap(c.T, M, at) <= 0.5 * s.deviation) return false;
  RelocalizationResult at_m;
  check_registration(index, pts, M, s, &at_m);
  if (at_m.inlier_ratio < s.min_inlier_ratio) return false;
  *out = M;
  return true;
}

// Several candidates tied: compare where each candidate and the prior put the scan's centre,
// along the line between candidates: the prior's own rotation error moves it off that line for
// every candidate alike and must not count. The prior decides when it lies in the quarter of the
// way nearest one candidate, for every other. The nearest is taken either way; the run is
// marked ambiguous when the prior cannot decide.
void prior_decides(const SurfaceIndex& index, const Cloud& pts, const std::vector<Candidate>& cands,
                   const Eigen::Isometry3d& T_prior, const Eigen::Vector3d& at, const RelocalizationSettings& s,
                   Eigen::Isometry3d* T, RelocalizationResult* out) {
  const Eigen::Vector3d p = T_prior * at;
  size_t best = 0;
  for (size_t i = 1; i < cands.size(); ++i)
    if ((cands[i].T * at - p).norm() < (cands[best].T * at - p).norm()) best = i;
  double worst_t = 0;
  size_t rival = best == 0 ? 1 : 0;
  for (size_t j = 0; j < cands.size(); ++j) {
    if (j == best) continue;
    const Eigen::Vector3d a = cands[best].T * at, d = cands[j].T * at - a;
    const double t = d.squaredNorm() > 0 ? (p - a).dot(d) / d.squaredNorm() : 1.0;
    if (t >= worst_t) worst_t = t, rival = j;
  }
  if (cands[best].T.matrix() != T->matrix()) {
    *T = cands[best].T;
    check_registration(index, pts, *T, s, out);
  }
  // ... and only a prior near the candidates can: one 0.3 m off says nothing about 5 cm.
  if (worst_t >= 0.25 || (cands[best].T * at - p).norm() > 3 * s.prior_sigma) {
    out->ambiguous = true;
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "%zu poses %.0f mm apart explain the scan, each with other surfaces off the BIM, "
                  "and the prior (%.0f mm from the nearest) cannot tell them apart",
                  cands.size(), (cands[best].T * at - cands[rival].T * at).norm() * 1e3,
                  (cands[best].T * at - p).norm() * 1e3);
    out->ambiguity = buf;
  }
}

// A surface that disagrees with the BIM may be the one that moved — or the pose may have
// followed a moved surface and left the one facing it "off" (a rectangular room constrains each
// axis by two opposite walls only). For each flagged surface, try the pose that makes it fit:
// if that is also a converged, well-supported solution, the scan has two explanations. The
// prior (the aligned pose, good to a centimetre or two) decides when it is clearly nearer one;
// otherwise the run is marked ambiguous, never claimed.
void resolve_deviations(const SurfaceIndex& index, const Cloud& pts, const Cloud& raw, const Eigen::Isometry3d& T_prior,
                        const Eigen::Vector3d& sensor, const RelocalizationSettings& s, Eigen::Isometry3d* T,
                        RelocalizationResult* out) {
  const Eigen::Vector3d at =
      pts.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(centroid_at(pts, Eigen::Isometry3d::Identity()));
  std::vector<Candidate> cands{{*T, ""}};
  if (!deviation_candidates(index, pts, raw, sensor, s, at, out, &cands)) return;
  if (cands.size() == 1) return;
  Eigen::Isometry3d M;
  const bool have_m = compromise_pose(index, pts, s, *out, at, cands, &M);
  const size_t fewest = keep_fewest_off(index, pts, s, &cands);
  if (have_m && elements_off(index, pts, s, M, evidence_points(pts, s)) < fewest) cands.assign(1, {M, "between"});
  if (cands.size() == 1) {
    if (cands[0].T.matrix() != T->matrix()) {
      *T = cands[0].T;
      check_registration(index, pts, *T, s, out);
    }
    return;
  }
  prior_decides(index, pts, cands, T_prior, at, s, T, out);
}

// Fine first: the aligned pose is usually within a centimetre or two, and then the nearest
// minimum is the right one. True (T moved) when the fine level alone settles near the prior
// with most points in its gate; the coarse levels then need not run.
bool settle_fine(const SurfaceIndex& index, const Cloud& fine, const Eigen::Vector3d& sensor,
                 const RelocalizationSettings& s, Eigen::Isometry3d* T, size_t* iterations) {
  const size_t max_iter = static_cast<size_t>(s.iterations);
  // A look at every 8th point first: from a far prior most fall outside the fine gate, and the
  // fine level is not worth a full pass.
  size_t probe = 0, probe_in = 0;
  {
    const Eigen::Vector3d o = *T * sensor;
    SurfaceIndex::LookupCache cache;
    for (size_t i = 0; i < fine.size(); i += 8, ++probe) {
      double r = 0;
      if (correspond(index, *T * fine[i].p, o, s.visibility_margin, s.gate_fine, s.voxel_fine, &r, &cache) >= 0)
        ++probe_in;
    }
  }
  if (static_cast<double>(probe_in) < s.min_inlier_ratio * static_cast<double>(probe)) return false;
  Eigen::Isometry3d Tf = *T;
  size_t used = 0;
  const bool conv = gauss_newton(index, fine, &Tf, sensor, s, s.gate_fine, s.kernel_fine, 2 * max_iter, &used,
                                 iterations, false, s.min_inlier_ratio, 0.5 * s.gate_fine);
  const Eigen::Isometry3d D = T->inverse() * Tf;
  const double moved = D.translation().norm() + Eigen::AngleAxisd(D.linear()).angle() * 3.0;
  if (!(conv && moved < 0.5 * s.gate_fine &&
        static_cast<double>(used) >= s.min_inlier_ratio * static_cast<double>(fine.size())))
    return false;
  *T = Tf;
  return true;
}

// Coarse to fine Geman-McClure levels. Coarse levels average every surface in their wide gates,
// which can carry the pose to the wrong side of a bimodal problem (a wall moved 5 cm and the
// wall facing it: both explain the scan), so they run only when settle_fine did not settle.
void coarse_levels(const SurfaceIndex& index, const Cloud& fine, const Eigen::Vector3d& sensor,
                   const RelocalizationSettings& s, Eigen::Isometry3d* T, size_t* iterations) {
  const int levels = static_cast<int>(s.levels);
  const size_t max_iter = static_cast<size_t>(s.iterations);
  for (int l = 0; l < levels; ++l) {
    const double f = levels == 1 ? 1.0 : static_cast<double>(l) / (levels - 1);
    auto interp = [f](double a, double b) { return a * std::pow(b / a, f); };
    const double voxel = interp(s.voxel_coarse, s.voxel_fine);
    const double gate = interp(s.gate_coarse, s.gate_fine), kernel = interp(s.kernel_coarse, s.kernel_fine);
    // Coarser levels are drawn from the fine centroids: one pass over the raw points only.
    // The finest level's Geman-McClure pass is left to the biweight polish that follows.
    if (l == levels - 1 && levels > 1) break;
    const Cloud lp = l == levels - 1 ? fine : voxel_downsample(fine, voxel);
    if (lp.size() < static_cast<size_t>(s.min_points)) continue;
    size_t used = 0;
    gauss_newton(index, lp, T, sensor, s, gate, kernel, max_iter, &used, iterations);
  }
}

// Surfaces now known to be off the BIM are left out of one more polish: a wall moved 4 cm sits
// inside the biweight's 3 sigma and still tilted the lab's pose by 0.06 deg.
void polish_without_flagged(const SurfaceIndex& index, const Cloud& fine, const Cloud& raw,
                            const Eigen::Vector3d& sensor, const RelocalizationSettings& s, Eigen::Isometry3d* T,
                            RelocalizationResult* out) {
  std::vector<uint8_t> skip(index.planes().size(), 0);
  bool any = false;
  for (const auto& r : out->surfaces)
    if (r.flagged) skip[r.local] = 1, any = true;
  Eigen::Isometry3d P = *T;
  if (any && polish(index, raw, sensor, s, &P, &out->iterations, &skip)) {
    *T = P;
    check_registration(index, fine, *T, s, out);
  }
}

// The outcome and its reason, from the checks in the order a user should hear them.
void judge(const RelocalizationSettings& s, RelocalizationResult* out) {
  const size_t min_points = static_cast<size_t>(s.min_points);
  char buf[256];
  if (out->points_used < min_points) {
    out->outcome = kRelocNoData;
    std::snprintf(buf, sizeof buf,
                  "only %zu usable points in the static scan (%zu finite, range %.1f-%.0f m; need %zu)",
                  out->points_used, out->points_in, s.min_range, s.max_range, min_points);
    out->reason = buf;
    out->has_estimate = false;
  } else if (out->inliers < min_points) {
    out->outcome = kRelocNoData;
    std::snprintf(buf, sizeof buf,
                  "only %zu of %zu points lie on a site-map surface (need %zu): wrong site, or no surface in range",
                  out->inliers, out->points_used, min_points);
    out->reason = buf;
  } else if (!out->degenerate.empty()) {
    out->outcome = kRelocDegenerate;
    out->reason =
        "the scan does not constrain " + degeneracy_text(out->degenerate) + " (one wall or a corridor in view)";
  } else if (out->ambiguous) {
    out->outcome = kRelocPoorFit;
    out->reason = "as-built ambiguous: " + out->ambiguity;
  } else if (out->inlier_ratio < s.min_inlier_ratio) {
    out->outcome = kRelocPoorFit;
    std::snprintf(buf, sizeof buf, "inlier ratio %.2f below %.2f", out->inlier_ratio, s.min_inlier_ratio);
    out->reason = buf;
  } else if (out->rms > s.max_rms) {
    out->outcome = kRelocPoorFit;
    std::snprintf(buf, sizeof buf, "inlier RMS %.1f mm above %.1f mm", out->rms * 1e3, s.max_rms * 1e3);
    out->reason = buf;
  } else if (!out->converged) {
    out->outcome = kRelocPoorFit;
    out->reason = "registration did not converge in " + std::to_string(static_cast<int>(s.iterations)) + " iterations";
  } else if (out->prior_translation > s.max_prior_translation || out->prior_rotation > s.max_prior_rotation) {
    out->outcome = kRelocPoorFit;
    std::snprintf(buf, sizeof buf, "estimate %.3f m / %.2f deg from the aligned pose (limits %.2f m / %.1f deg)",
                  out->prior_translation, out->prior_rotation * 180 / M_PI, s.max_prior_translation,
                  s.max_prior_rotation * 180 / M_PI);
    out->reason = buf;
  } else {
    out->outcome = kRelocOk;
  }
}

}  // namespace

Error relocalize(const SurfaceIndex& index, const float* points_base, size_t n,
                 const Eigen::Isometry3d& T_bim_base_prior, const RelocalizationSettings& s,
                 RelocalizationResult* out) {
  const auto t0 = std::chrono::steady_clock::now();
  *out = RelocalizationResult();
  if (index.empty()) return make_error(BIMPROJ_E_STATE, "no site map set");
  if (s.voxel_fine > s.voxel_coarse || s.gate_fine > s.gate_coarse || s.kernel_fine > s.kernel_coarse)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "fine voxel, gate and kernel must not exceed their coarse values");
  if (s.gate_coarse > s.max_gate || s.surface_gate > s.max_gate)
    return make_error(BIMPROJ_E_OUT_OF_RANGE,
                      "gate_coarse and surface_gate must not exceed max_gate (the index's reach)");

  // Work relative to the index origin (georeferenced models sit 1e5 m from zero).
  Eigen::Isometry3d T = Eigen::Translation3d(-index.origin()) * T_bim_base_prior;
  const Eigen::Isometry3d T_prior_rel = T;
  const Eigen::Vector3d sensor(s.sensor_x, s.sensor_y, s.sensor_z);
  Cloud fine = voxel_downsample_raw(points_base, n, s.min_range, s.max_range, s.voxel_fine, &out->points_in);
  for (double v = s.voxel_fine * 1.25; fine.size() > static_cast<size_t>(s.max_points); v *= 1.25)
    fine = voxel_downsample(fine, v);
  const Cloud raw =
      strided_raw(points_base, n, s.min_range, s.max_range,
                  std::max(static_cast<size_t>(s.polish_points), static_cast<size_t>(s.polish_share * double(n))));
  if (!settle_fine(index, fine, sensor, s, &T, &out->iterations))
    coarse_levels(index, fine, sensor, s, &T, &out->iterations);
  // Raw points in range, which the fine voxels stand for (inliers count the same way).
  out->points_used = static_cast<size_t>(std::lround(total_weight(fine)));
  // The biweight polish decides convergence: the Geman-McClure levels only bring it into its basin.
  out->converged = polish(index, raw, sensor, s, &T, &out->iterations);
  check_registration(index, fine, T, s, out);
  resolve_deviations(index, fine, raw, T_prior_rel, sensor, s, &T, out);
  if (!out->ambiguous) polish_without_flagged(index, fine, raw, sensor, s, &T, out);
  out->T_bim_base = Eigen::Translation3d(index.origin()) * T;
  out->has_estimate = true;
  const Eigen::Isometry3d D = T_prior_rel.inverse() * T;
  out->prior_translation = D.translation().norm();
  out->prior_rotation = Eigen::AngleAxisd(D.linear()).angle();
  out->time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  judge(s, out);
  return Error::ok();
}

}  // namespace bimproj
