// SPDX-License-Identifier: Apache-2.0
#include "perception/plane_segmentation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>

#include "perception/voxel_hash.hpp"

namespace bimproj {

namespace {
// Share of a plane's points lying on a larger non-parallel neighbour (within the distance
// threshold, beside its support) from which the plane is a corner sliver, not a surface.
constexpr double kSliverExplainedShare = 0.8;
}  // namespace

std::vector<SettingEntry> PlaneSegmentationSettings::table() {
  return {
      {"voxel_size", &voxel_size, 0.01, 5.0, false},
      {"distance_threshold", &distance_threshold, 0.001, 1.0, false},
      {"normal_angle", &normal_angle, 0.01, 1.0, false},
      {"max_curvature", &max_curvature, 0.001, 0.34, false},
      {"min_inliers", &min_inliers, 3, 1e9, true},
      {"min_area", &min_area, 0.0, 1e6, false},
      {"cluster_tolerance", &cluster_tolerance, 0.01, 10.0, false},
      {"ransac_iterations", &ransac_iterations, 1, 1e5, true},
      {"seed", &seed, 0, 4294967295.0, true},
      {"max_planes", &max_planes, 1, 1e6, true},
      {"vertical_tolerance", &vertical_tolerance, 0.0, 0.7, false},
      {"floor_band", &floor_band, 0.0, 10.0, false},
      {"opening_cell", &opening_cell, 0.01, 1.0, false},
      {"door_min_width", &door_min_width, 0.0, 10.0, false},
      {"door_max_width", &door_max_width, 0.0, 10.0, false},
      {"door_min_height", &door_min_height, 0.0, 10.0, false},
      {"door_max_height", &door_max_height, 0.0, 10.0, false},
      {"door_floor_tolerance", &door_floor_tolerance, 0.0, 2.0, false},
      {"window_min_width", &window_min_width, 0.0, 20.0, false},
      {"window_max_width", &window_max_width, 0.0, 50.0, false},
      {"window_min_height", &window_min_height, 0.0, 20.0, false},
      {"window_max_height", &window_max_height, 0.0, 50.0, false},
      {"window_min_sill", &window_min_sill, 0.0, 10.0, false},
  };
}

std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

namespace {

struct Moments {
  double n = 0;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
  void add(const Eigen::Vector3d& p) {
    n += 1;
    s += p;
    q += p * p.transpose();
  }
  void add(const Moments& o) {
    n += o.n;
    s += o.s;
    q += o.q;
  }
  Eigen::Vector3d mean() const { return s / n; }
  /// Plane fit: normal = smallest eigenvector; returns surface variation l0 / sum.
  double fit(Eigen::Vector3d* normal, Eigen::Vector3d* mean_out, Eigen::Vector3d* ev = nullptr) const {
    const Eigen::Vector3d m = s / n;
    const Eigen::Matrix3d cov = q / n - m * m.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    *normal = es.eigenvectors().col(0).normalized();
    *mean_out = m;
    if (ev) *ev = es.eigenvalues();
    const double tot = es.eigenvalues().sum();
    return tot > 0 ? std::max(0.0, es.eigenvalues()(0)) / tot : 1.0;
  }
};

struct Cell {
  int32_t x, y, z;
  Moments own;
  uint32_t begin = 0, count = 0;  // into the point order
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double curvature = 1.0;
  int32_t region = -1;
  bool tried = false;
};

int find_root(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

struct PlaneFit {
  Eigen::Vector3d n, c;  // origin-relative centroid
  double d;              // n . p_rel = d
};

// Least-squares plane (PCA) of points given by index, origin-relative coordinates.
PlaneFit lsq_fit(const float* pts, const Eigen::Vector3d& o, const std::vector<uint32_t>& idx, double* rms) {
  Moments m;
  for (uint32_t i : idx) m.add(Eigen::Vector3d(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]) - o);
  PlaneFit f;
  Eigen::Vector3d ev;
  m.fit(&f.n, &f.c, &ev);
  f.d = f.n.dot(f.c);
  // The smallest eigenvalue of the covariance is the mean squared distance to the LSQ plane.
  if (rms) *rms = std::sqrt(std::max(0.0, ev(0)));
  return f;
}

void in_plane_axes(const Eigen::Vector3d& n, double vertical_tol, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  // Vertical planes: u horizontal, v up, so opening boxes read as width x height.
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  if (std::abs(n.z()) < std::cos(vertical_tol)) {
    *u = z.cross(n).normalized();
    *v = n.cross(*u);
    if (v->z() < 0) {
      *u = -*u;
      *v = -*v;
    }
  } else {
    const Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
    *u = (ref - ref.dot(n) * n).normalized();
    *v = n.cross(*u);
  }
}

}  // namespace

void classify_openings(const float* pts, const std::vector<uint32_t>& idx, double floor_z,
                       const PlaneSegmentationSettings& s, DetectedPlane* plane) {
  plane->openings.clear();
  plane->opening_mask = 0;
  if (idx.size() < 10) return;
  const Eigen::Vector3d c = plane->centroid;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  std::vector<Eigen::Vector2d> uv(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(pts[3 * idx[k]], pts[3 * idx[k] + 1], pts[3 * idx[k] + 2]) - c;
    uv[k] = {plane->axis_u.dot(p), plane->axis_v.dot(p)};
    umin = std::min(umin, uv[k].x());
    umax = std::max(umax, uv[k].x());
    vmin = std::min(vmin, uv[k].y());
    vmax = std::max(vmax, uv[k].y());
  }
  // Cells large enough to hold ~6 points at this plane's density, so sparse sampling
  // does not read as voids (a far wall in a LiDAR map has a few hundred points per m^2).
  const double density = double(idx.size()) / std::max(1e-6, (umax - umin) * (vmax - vmin));
  const double cell = std::max(s.opening_cell, std::sqrt(6.0 / density));
  const int W = static_cast<int>(std::floor((umax - umin) / cell)) + 1;
  const int H = static_cast<int>(std::floor((vmax - vmin) / cell)) + 1;
  if (W < 3 || H < 3 || double(W) * H > 4e6) return;
  std::vector<int> grid(size_t(W) * H, 0);  // 0 empty, 1 occupied, >1 component id + 2
  for (const auto& q : uv) {
    const int i = std::min(W - 1, static_cast<int>((q.x() - umin) / cell));
    const int j = std::min(H - 1, static_cast<int>((q.y() - vmin) / cell));
    grid[size_t(j) * W + i] = 1;
  }
  if (!std::isfinite(floor_z)) floor_z = c.z() + vmin * plane->axis_v.z();
  std::vector<int> stack;
  int comp = 2;
  for (int j0 = 0; j0 < H; ++j0)
    for (int i0 = 0; i0 < W; ++i0) {
      if (grid[size_t(j0) * W + i0] != 0) continue;
      // Flood fill one void (4-connected); record its box and which borders it touches.
      int i_lo = i0, i_hi = i0, j_lo = j0, j_hi = j0, cells = 0;
      bool side = false, top = false;
      stack.assign(1, j0 * W + i0);
      grid[size_t(j0) * W + i0] = comp;
      while (!stack.empty()) {
        const int at = stack.back();
        stack.pop_back();
        const int i = at % W, j = at / W;
        ++cells;
        i_lo = std::min(i_lo, i), i_hi = std::max(i_hi, i), j_lo = std::min(j_lo, j), j_hi = std::max(j_hi, j);
        if (i == 0 || i == W - 1) side = true;
        if (j == H - 1) top = true;
        const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[0] >= W || q[1] < 0 || q[1] >= H) continue;
          int& g = grid[size_t(q[1]) * W + q[0]];
          if (g == 0) {
            g = comp;
            stack.push_back(q[1] * W + q[0]);
          }
        }
      }
      ++comp;
      // A void reaching the sides or the top of the wall's extent is the wall's outline,
      // not an opening; a door may (must) reach the bottom.
      if (side || top) continue;
      const int box = (i_hi - i_lo + 1) * (j_hi - j_lo + 1);
      if (cells < box / 2) continue;  // ragged gaps from occlusion, not a rectangular opening
      Opening o;
      o.uv_min = {umin + i_lo * cell, vmin + j_lo * cell};
      o.uv_max = {umin + (i_hi + 1) * cell, vmin + (j_hi + 1) * cell};
      o.width = o.uv_max.x() - o.uv_min.x();
      o.height = o.uv_max.y() - o.uv_min.y();
      const double bottom_z = c.z() + o.uv_min.y() * plane->axis_v.z();
      o.sill = std::max(0.0, bottom_z - floor_z);
      const bool at_floor = j_lo == 0 || o.sill <= s.door_floor_tolerance;
      if (at_floor) {
        if (o.width < s.door_min_width || o.width > s.door_max_width) continue;
        if (o.height < s.door_min_height || o.height > s.door_max_height) continue;
        o.type = kOpeningDoor;
      } else {
        if (o.sill < s.window_min_sill) continue;
        if (o.width < s.window_min_width || o.width > s.window_max_width) continue;
        if (o.height < s.window_min_height || o.height > s.window_max_height) continue;
        o.type = kOpeningWindow;
      }
      plane->opening_mask |= opening_bit(o.type);
      plane->openings.push_back(o);
    }
}

Error segment_planes(const float* points, const float* view_dirs, size_t n, const PlaneSegmentationSettings& s,
                     std::vector<DetectedPlane>* planes_out, std::vector<std::vector<uint32_t>>* inliers_out,
                     SegmentationStats* stats_out) {
  SegmentationStats st;
  st.points_in = n;
  if (n == 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "no points to segment");
  if (n > 0xFFFFFFF0u) return make_error(BIMPROJ_E_OUT_OF_RANGE, "too many points");
  if (s.door_min_width > s.door_max_width || s.door_min_height > s.door_max_height ||
      s.window_min_width > s.window_max_width || s.window_min_height > s.window_max_height)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "opening size settings: a minimum exceeds its maximum");
  // Coordinates relative to the first finite point: sums of squares stay well conditioned.
  Eigen::Vector3d o(0, 0, 0);
  bool have_origin = false;
  std::vector<uint8_t> finite(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const float* p = points + 3 * i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      ++st.points_non_finite;
      continue;
    }
    finite[i] = 1;
    if (!have_origin) {
      o = Eigen::Vector3d(p[0], p[1], p[2]);
      have_origin = true;
    }
  }
  if (!have_origin) return make_error(BIMPROJ_E_NOT_FINITE, "all " + std::to_string(n) + " points are NaN/Inf");

  const double inv = 1.0 / s.voxel_size;
  VoxelHash hash;
  hash.reserve(n / 8 + 64);
  std::vector<Cell> cells;
  std::vector<uint32_t> cell_of(n, VoxelHash::kNone);
  for (size_t i = 0; i < n; ++i) {
    if (!finite[i]) continue;
    const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o;
    const int64_t x = voxel_coord(p.x(), inv), y = voxel_coord(p.y(), inv), z = voxel_coord(p.z(), inv);
    if (std::abs(x) >= kMaxVoxelCoord || std::abs(y) >= kMaxVoxelCoord || std::abs(z) >= kMaxVoxelCoord)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "the cloud spans too many voxels for voxel_size");
    const uint32_t c = hash.insert(voxel_key(x, y, z), static_cast<uint32_t>(cells.size()));
    if (c == cells.size()) {
      Cell nc;
      nc.x = int32_t(x), nc.y = int32_t(y), nc.z = int32_t(z);
      cells.push_back(nc);
    }
    cells[c].own.add(p);
    ++cells[c].count;
    cell_of[i] = c;
  }
  st.voxels = cells.size();
  // Points grouped by cell (counting sort) so each cell's points are contiguous.
  {
    uint32_t acc = 0;
    for (Cell& c : cells) {
      c.begin = acc;
      acc += c.count;
      c.count = 0;
    }
  }
  std::vector<uint32_t> order(n - st.points_non_finite);
  for (size_t i = 0; i < n; ++i)
    if (cell_of[i] != VoxelHash::kNone) {
      Cell& c = cells[cell_of[i]];
      order[c.begin + c.count++] = static_cast<uint32_t>(i);
    }
  // The occupied 3x3x3 neighbourhood of every voxel (itself included), looked up once: the
  // normal field, region growing and inlier assignment each walk it, and the hash probes are
  // cache misses. nb_begin[c]..nb_begin[c+1] indexes nb_cells.
  std::vector<uint32_t> nb_begin(cells.size() + 1), nb_cells;
  nb_cells.reserve(cells.size() * 12);
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    const Cell& c = cells[ci];
    nb_begin[ci] = static_cast<uint32_t>(nb_cells.size());
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const uint32_t nb = hash.find(voxel_key(c.x + dx, c.y + dy, c.z + dz));
          if (nb != VoxelHash::kNone) nb_cells.push_back(nb);
        }
  }
  nb_begin[cells.size()] = static_cast<uint32_t>(nb_cells.size());
  // Normal field: PCA over each voxel's 3x3x3 neighbourhood (enough points to beat 2 cm noise).
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    Cell& c = cells[ci];
    Moments m;
    for (uint32_t k = nb_begin[ci]; k < nb_begin[ci + 1]; ++k) m.add(cells[nb_cells[k]].own);
    if (m.n < 6) continue;
    Eigen::Vector3d mean;
    c.curvature = m.fit(&c.normal, &mean);
  }
  // Region growing from the flattest voxels.
  std::vector<uint32_t> seeds;
  for (uint32_t i = 0; i < cells.size(); ++i)
    if (cells[i].curvature < s.max_curvature) seeds.push_back(i);
  std::sort(seeds.begin(), seeds.end(), [&](uint32_t a, uint32_t b) { return cells[a].curvature < cells[b].curvature; });
  const double cos_angle = std::cos(s.normal_angle);
  std::vector<PlaneFit> regions;
  std::vector<std::vector<uint32_t>> region_cells;
  std::vector<std::pair<int, int>> contacts;
  std::vector<uint32_t> queue;
  for (uint32_t seed : seeds) {
    if (cells[seed].region >= 0 || cells[seed].tried) continue;
    const int rid = static_cast<int>(regions.size());
    // Contacts found while growing name `rid`; a region rejected below gives its id to the
    // next one, so its contacts must go with it.
    const size_t contacts_before = contacts.size();
    PlaneFit f;
    f.n = cells[seed].normal;
    f.c = cells[seed].own.mean();
    f.d = f.n.dot(f.c);
    Moments acc = cells[seed].own;
    std::vector<uint32_t> members{seed};
    size_t last_fit = 1;
    cells[seed].region = rid;
    queue.assign(1, seed);
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const uint32_t ci = queue[qi];
      for (uint32_t k = nb_begin[ci]; k < nb_begin[ci + 1]; ++k) {
        const uint32_t nb = nb_cells[k];
        if (nb == ci) continue;
        Cell& m = cells[nb];
        if (m.region == rid) continue;
        if (m.region >= 0) {
          contacts.emplace_back(m.region, rid);
          continue;
        }
        if (m.curvature > s.max_curvature || std::abs(m.normal.dot(f.n)) < cos_angle) continue;
        if (std::abs(f.n.dot(m.own.mean()) - f.d) > s.distance_threshold) continue;
        m.region = rid;
        queue.push_back(nb);
        members.push_back(nb);
        acc.add(m.own);
        if (members.size() >= 2 * last_fit) {
          Eigen::Vector3d nn, cc;
          acc.fit(&nn, &cc);
          if (nn.dot(f.n) < 0) nn = -nn;
          f.n = nn, f.c = cc, f.d = nn.dot(cc);
          last_fit = members.size();
        }
      }
    }
    if (acc.n < s.min_inliers) {
      for (uint32_t m : members) {
        cells[m].region = -1;
        cells[m].tried = true;
      }
      contacts.resize(contacts_before);
      continue;
    }
    regions.push_back(f);
    region_cells.push_back(std::move(members));
  }
  st.regions = regions.size();
  // Merge touching regions that lie on one plane (noise can split a region's growth).
  std::vector<int> parent(regions.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::sort(contacts.begin(), contacts.end());
  contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
  for (const auto& [a, b] : contacts) {
    const PlaneFit &A = regions[a], &B = regions[b];
    if (std::abs(A.n.dot(B.n)) < std::cos(0.5 * s.normal_angle)) continue;
    if (std::abs(A.n.dot(B.c) - A.d) > 0.5 * s.distance_threshold || std::abs(B.n.dot(A.c) - B.d) > 0.5 * s.distance_threshold)
      continue;
    parent[find_root(parent, a)] = find_root(parent, b);
  }
  // Robust plane per merged region: RANSAC over its voxel centroids (weighted by point
  // count), so voxels straddling a corner do not tilt it, then LSQ over the consensus.
  std::vector<std::vector<uint32_t>> group_cells(regions.size());
  for (size_t r = 0; r < regions.size(); ++r) {
    auto& g = group_cells[find_root(parent, static_cast<int>(r))];
    g.insert(g.end(), region_cells[r].begin(), region_cells[r].end());
  }
  std::mt19937 rng(static_cast<uint32_t>(s.seed));
  std::vector<PlaneFit> group_plane(regions.size());
  std::vector<int> group_ids;
  for (size_t r = 0; r < regions.size(); ++r) {
    const auto& g = group_cells[r];
    if (g.empty()) continue;
    for (uint32_t c : g) cells[c].region = static_cast<int>(r);
    double best = -1;
    PlaneFit bestf;
    std::uniform_int_distribution<size_t> pick(0, g.size() - 1);
    const int iters = g.size() < 3 ? 0 : static_cast<int>(s.ransac_iterations);
    for (int it = 0; it < iters; ++it) {
      const Eigen::Vector3d a = cells[g[pick(rng)]].own.mean(), b = cells[g[pick(rng)]].own.mean(),
                            c = cells[g[pick(rng)]].own.mean();
      Eigen::Vector3d nn = (b - a).cross(c - a);
      if (nn.norm() < 1e-9) continue;
      nn.normalize();
      const double d = nn.dot(a);
      double score = 0;
      for (uint32_t k : g)
        if (std::abs(nn.dot(cells[k].own.mean()) - d) <= s.distance_threshold) score += cells[k].own.n;
      if (score > best) best = score, bestf = {nn, a, d};
    }
    Moments acc;
    for (uint32_t k : g)
      if (best < 0 || std::abs(bestf.n.dot(cells[k].own.mean()) - bestf.d) <= s.distance_threshold) acc.add(cells[k].own);
    PlaneFit f;
    acc.fit(&f.n, &f.c);
    f.d = f.n.dot(f.c);
    group_plane[r] = f;
    group_ids.push_back(static_cast<int>(r));
  }
  // Full-resolution inliers: each point goes to the nearest plane among the regions of its
  // voxel and the neighbouring voxels, within the distance threshold.
  std::vector<std::vector<uint32_t>> group_pts(regions.size());
  std::vector<int> cand;
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    const Cell& c = cells[ci];
    cand.clear();
    for (uint32_t k = nb_begin[ci]; k < nb_begin[ci + 1]; ++k) {
      const int r = cells[nb_cells[k]].region;
      if (r >= 0 && std::find(cand.begin(), cand.end(), r) == cand.end()) cand.push_back(r);
    }
    if (cand.empty()) continue;
    for (uint32_t k = c.begin; k < c.begin + c.count; ++k) {
      const uint32_t i = order[k];
      const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o;
      int best = -1;
      double bd = s.distance_threshold;
      for (int r : cand) {
        const double d = std::abs(group_plane[r].n.dot(p) - group_plane[r].d);
        if (d <= bd) bd = d, best = r;
      }
      if (best >= 0) group_pts[best].push_back(i);
    }
  }
  // Refit, then split each plane into Euclidean clusters on a 2-D raster of its inliers.
  std::vector<DetectedPlane> planes;
  std::vector<std::vector<uint32_t>> plane_pts;
  Eigen::Vector3d cloud_c = Eigen::Vector3d::Zero();
  for (const Cell& c : cells) cloud_c += c.own.s;
  cloud_c /= double(n - st.points_non_finite);
  for (int r : group_ids) {
    auto& idx = group_pts[r];
    if (idx.size() < s.min_inliers) continue;
    double region_rms = 0;
    const PlaneFit f = lsq_fit(points, o, idx, &region_rms);
    Eigen::Vector3d u, v;
    in_plane_axes(f.n, s.vertical_tolerance, &u, &v);
    const double cinv = 1.0 / s.cluster_tolerance;
    VoxelHash g2;
    g2.reserve(idx.size() / 4 + 16);
    std::vector<std::pair<int32_t, int32_t>> gcell;
    std::vector<uint32_t> pcell(idx.size());
    for (size_t k = 0; k < idx.size(); ++k) {
      const uint32_t i = idx[k];
      const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o - f.c;
      const int64_t a = voxel_coord(u.dot(p), cinv), b = voxel_coord(v.dot(p), cinv);
      const uint32_t gc = g2.insert(voxel_key(a, b, 0), static_cast<uint32_t>(gcell.size()));
      if (gc == gcell.size()) gcell.emplace_back(int32_t(a), int32_t(b));
      pcell[k] = gc;
    }
    std::vector<int> lab(gcell.size(), -1);
    int nclusters = 0;
    for (size_t s0 = 0; s0 < gcell.size(); ++s0) {
      if (lab[s0] >= 0) continue;
      queue.assign(1, static_cast<uint32_t>(s0));
      lab[s0] = nclusters;
      for (size_t qi = 0; qi < queue.size(); ++qi) {
        const auto [a, b] = gcell[queue[qi]];
        for (int db = -1; db <= 1; ++db)
          for (int da = -1; da <= 1; ++da) {
            const uint32_t nb = g2.find(voxel_key(a + da, b + db, 0));
            if (nb != VoxelHash::kNone && lab[nb] < 0) {
              lab[nb] = nclusters;
              queue.push_back(nb);
            }
          }
      }
      ++nclusters;
    }
    std::vector<std::vector<uint32_t>> parts(nclusters);
    for (size_t k = 0; k < idx.size(); ++k) parts[lab[pcell[k]]].push_back(idx[k]);
    for (auto& part : parts) {
      if (part.size() < s.min_inliers) continue;
      DetectedPlane dp;
      // One cluster: it is the region, whose fit is already known.
      const PlaneFit pf = nclusters == 1 ? f : lsq_fit(points, o, part, &dp.rms);
      if (nclusters == 1) dp.rms = region_rms;
      dp.normal = pf.n;
      dp.centroid = pf.c + o;
      // Orientation: towards the sensor that saw the points, else towards the cloud's centre.
      double side = 0;
      if (view_dirs) {
        for (uint32_t i : part) side += dp.normal.dot(Eigen::Vector3d(view_dirs[3 * i], view_dirs[3 * i + 1], view_dirs[3 * i + 2]));
      } else {
        side = dp.normal.dot(cloud_c - pf.c);
      }
      if (side < 0) dp.normal = -dp.normal;
      dp.offset = dp.normal.dot(dp.centroid);
      dp.num_inliers = part.size();
      in_plane_axes(dp.normal, s.vertical_tolerance, &dp.axis_u, &dp.axis_v);
      const double nz = std::abs(dp.normal.z());
      dp.orientation = nz >= std::cos(s.vertical_tolerance) ? kPlaneHorizontal
                       : nz <= std::sin(s.vertical_tolerance) ? kPlaneVertical
                                                              : kPlaneOther;
      // Hull from the extreme points of each raster cell (the hull of all points to within a cell).
      VoxelHash hc;
      std::vector<std::array<Eigen::Vector2d, 4>> ext;
      std::vector<std::pair<Eigen::Vector2d, int>> occ;  // per cell: sum of (u, v), count
      for (uint32_t i : part) {
        const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - dp.centroid;
        const Eigen::Vector2d q(dp.axis_u.dot(p), dp.axis_v.dot(p));
        const uint32_t e = hc.insert(voxel_key(voxel_coord(q.x(), cinv), voxel_coord(q.y(), cinv), 0),
                                     static_cast<uint32_t>(ext.size()));
        if (e == ext.size()) {
          ext.push_back({q, q, q, q});
          occ.emplace_back(q, 1);
          continue;
        }
        occ[e].first += q;
        ++occ[e].second;
        auto& x = ext[e];
        if (q.x() < x[0].x()) x[0] = q;
        if (q.x() > x[1].x()) x[1] = q;
        if (q.y() < x[2].y()) x[2] = q;
        if (q.y() > x[3].y()) x[3] = q;
      }
      std::vector<Eigen::Vector2d> cand2;
      cand2.reserve(4 * ext.size());
      for (const auto& x : ext) cand2.insert(cand2.end(), x.begin(), x.end());
      const auto hull = convex_hull_2d(std::move(cand2));
      double area = 0;
      for (size_t k = 0; k < hull.size(); ++k) {
        const auto& a = hull[k];
        const auto& b = hull[(k + 1) % hull.size()];
        area += a.x() * b.y() - a.y() * b.x();
      }
      dp.area = 0.5 * std::abs(area);
      if (dp.area < s.min_area) continue;
      for (const auto& q : hull) dp.hull.push_back(dp.centroid + q.x() * dp.axis_u + q.y() * dp.axis_v);
      dp.support_cell = s.cluster_tolerance;
      dp.support.reserve(occ.size());
      for (const auto& [sum, k] : occ) {
        const Eigen::Vector2d q = sum / double(k);
        dp.support.push_back(dp.centroid + q.x() * dp.axis_u + q.y() * dp.axis_v);
      }
      planes.push_back(std::move(dp));
      plane_pts.push_back(std::move(part));
    }
  }
  // Largest first; cap the count.
  std::vector<size_t> rank(planes.size());
  std::iota(rank.begin(), rank.end(), 0);
  std::sort(rank.begin(), rank.end(), [&](size_t a, size_t b) { return planes[a].num_inliers > planes[b].num_inliers; });
  if (rank.size() > s.max_planes) rank.resize(static_cast<size_t>(s.max_planes));
  // Corner slivers: where a surface steps back by less than two distance thresholds (a door
  // leaf set a few cm into its frame, a reveal, a pilaster) the 3x3x3 normal field blends the
  // faces, and the voxels along the step grow into a plane tilted between them that lies on no
  // surface (lab seed 5: 22 deg off the wall, across a door jamb, 210 points, 0.57 m^2). Such a
  // plane is explained by its larger neighbours: nearly all of its points lie within the
  // distance threshold of a larger, non-parallel plane and beside that plane's own support. A
  // real face is not: only its strip within the threshold of the edge it shares is, which for
  // a face above min_area is a minority. Largest first, so a plane is only tested against
  // planes already kept.
  const double cos_parallel = std::cos(s.normal_angle);
  const double near2 = s.cluster_tolerance * s.cluster_tolerance;
  std::vector<DetectedPlane> out;
  std::vector<std::vector<uint32_t>> out_pts;
  for (size_t k : rank) {
    const DetectedPlane& cp = planes[k];
    const auto& pts = plane_pts[k];
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& h : cp.hull) lo = lo.cwiseMin(h), hi = hi.cwiseMax(h);
    std::vector<const DetectedPlane*> nbs;
    for (const DetectedPlane& q : out) {
      if (std::abs(q.normal.dot(cp.normal)) >= cos_parallel) continue;
      Eigen::Vector3d qlo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), qhi = -qlo;
      for (const auto& h : q.hull) qlo = qlo.cwiseMin(h), qhi = qhi.cwiseMax(h);
      if (((qlo.array() - s.cluster_tolerance) > hi.array()).any() || ((qhi.array() + s.cluster_tolerance) < lo.array()).any())
        continue;
      nbs.push_back(&q);
    }
    size_t explained = 0;
    if (!nbs.empty()) {
      // Stops once too many points are unexplained: a real face is decided after a fraction of its points.
      const double max_unexplained = (1.0 - kSliverExplainedShare) * double(pts.size());
      size_t unexplained = 0;
      for (uint32_t i : pts) {
        if (double(unexplained) > max_unexplained) break;
        const Eigen::Vector3d p(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
        bool ok = false;
        for (const DetectedPlane* q : nbs) {
          if (std::abs(q->normal.dot(p) - q->offset) > s.distance_threshold) continue;
          for (const auto& c : q->support)
            if ((c - p).squaredNorm() <= near2) {
              ok = true;
              break;
            }
          if (ok) break;
        }
        explained += ok;
        unexplained += !ok;
      }
    }
    if (!nbs.empty() && double(explained) >= kSliverExplainedShare * double(pts.size())) {
      ++st.slivers_dropped;
      continue;
    }
    out.push_back(std::move(planes[k]));
    out_pts.push_back(std::move(plane_pts[k]));
  }
  // Floor / ceiling by height: the lowest up-facing and highest down-facing planes (and
  // those within floor_band of them); other horizontal planes are furniture, OTHER.
  double floor_z = std::numeric_limits<double>::infinity(), ceil_z = -std::numeric_limits<double>::infinity();
  for (const auto& p : out)
    if (p.orientation == kPlaneHorizontal) {
      if (p.normal.z() > 0) floor_z = std::min(floor_z, p.centroid.z());
      else ceil_z = std::max(ceil_z, p.centroid.z());
    }
  for (auto& p : out) {
    if (p.orientation == kPlaneVertical) p.label = BIMPROJ_LABEL_WALL;
    else if (p.orientation == kPlaneHorizontal && p.normal.z() > 0 && p.centroid.z() <= floor_z + s.floor_band)
      p.label = BIMPROJ_LABEL_FLOOR;
    else if (p.orientation == kPlaneHorizontal && p.normal.z() < 0 && p.centroid.z() >= ceil_z - s.floor_band)
      p.label = BIMPROJ_LABEL_CEILING;
  }
  size_t assigned = 0;
  for (size_t k = 0; k < out.size(); ++k) {
    assigned += out_pts[k].size();
    if (out[k].orientation == kPlaneVertical)
      classify_openings(points, out_pts[k], std::isfinite(floor_z) ? floor_z : std::numeric_limits<double>::quiet_NaN(), s,
                        &out[k]);
  }
  st.points_assigned = assigned;
  *planes_out = std::move(out);
  if (inliers_out) *inliers_out = std::move(out_pts);
  if (stats_out) *stats_out = st;
  return Error::ok();
}

}  // namespace bimproj
