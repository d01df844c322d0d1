// SPDX-License-Identifier: Apache-2.0
#include "perception/plane_segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "perception/segmentation/cluster_split.hpp"
#include "perception/segmentation/inlier_assignment.hpp"
#include "perception/segmentation/normal_field.hpp"
#include "perception/segmentation/plane_fit.hpp"
#include "perception/segmentation/region_growing.hpp"
#include "perception/segmentation/sliver_filter.hpp"
#include "perception/segmentation/surface_labels.hpp"
#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj {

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

namespace {

Error check_input(size_t n, const PlaneSegmentationSettings& s) {
  if (n == 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "no points to segment");
  if (n > 0xFFFFFFF0u) return make_error(BIMPROJ_E_OUT_OF_RANGE, "too many points");
  if (s.door_min_width > s.door_max_width || s.door_min_height > s.door_max_height ||
      s.window_min_width > s.window_max_width || s.window_min_height > s.window_max_height)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "opening size settings: a minimum exceeds its maximum");
  return Error::ok();
}

}  // namespace

// The data flow of DESIGN.md §4.2, one stage per unit in perception/segmentation/: voxel grid,
// normal field, region growing and merge, robust plane per group, full-resolution inliers,
// refit and split into clusters, largest first, corner slivers dropped, labels, openings.
Error segment_planes(const float* points, const float* view_dirs, size_t n, const PlaneSegmentationSettings& s,
                     std::vector<DetectedPlane>* planes_out, std::vector<std::vector<uint32_t>>* inliers_out,
                     SegmentationStats* stats_out) {
  using namespace segmentation;
  SegmentationStats st;
  st.points_in = n;
  if (Error e = check_input(n, s)) return e;
  VoxelGrid grid;
  if (Error e = build_voxel_grid(points, n, s.voxel_size, &grid)) return e;
  st.points_non_finite = grid.non_finite;
  st.voxels = grid.cells.size();

  const NormalField normals = estimate_normal_field(grid);
  const Regions regions = grow_regions(grid, normals, s);
  st.regions = regions.plane.size();
  const RegionGroups groups = merge_coplanar_regions(regions, grid.cells.size(), s);
  const GroupPlanes group_planes = fit_group_planes(grid, groups, s);
  const auto group_inliers = assign_inliers(points, grid, groups, group_planes, s.distance_threshold);
  PlaneSet candidates = refit_and_split(points, view_dirs, grid, group_planes.ids, group_inliers, s);

  PlaneSet out;
  const auto rank = rank_largest_first(candidates.planes, s.max_planes);
  st.slivers_dropped = drop_corner_slivers(points, rank, &candidates, s, &out);
  const double floor_z = label_surfaces(&out.planes, s.floor_band);
  for (size_t k = 0; k < out.planes.size(); ++k) {
    st.points_assigned += out.inliers[k].size();
    if (out.planes[k].orientation == kPlaneVertical)
      classify_openings(points, out.inliers[k], std::isfinite(floor_z) ? floor_z : std::numeric_limits<double>::quiet_NaN(),
                        s, &out.planes[k]);
  }
  *planes_out = std::move(out.planes);
  if (inliers_out) *inliers_out = std::move(out.inliers);
  if (stats_out) *stats_out = st;
  return Error::ok();
}

}  // namespace bimproj
