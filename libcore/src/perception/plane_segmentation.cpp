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
#include "perception/segmentation/wall_openings.hpp"

namespace bimproj {

// Where bimprojd's planes.* keys had narrower ranges (distance_threshold, min_inliers, min_area),
// those won here (issue #15): the daemon's keys take their range from this table.
std::vector<SettingEntry> PlaneSegmentationSettings::table() {
  return {
      {"voxel_size", &voxel_size, 0.01, 5.0, false, "m", "normal-field voxel"},
      {"distance_threshold", &distance_threshold, 0.005, 0.5, false, "m", "plane inlier gate"},
      {"normal_angle", &normal_angle, 0.01, 1.0, false, "rad", "region growing: voxel normal vs region normal"},
      {"max_curvature", &max_curvature, 0.001, 0.34, false, "",
       "voxels above this surface variation are not grown into"},
      {"min_inliers", &min_inliers, 10, 1e6, true, "", "smallest plane, in points (voxels of a local map)"},
      {"min_area", &min_area, 0.01, 100.0, false, "m^2", "smallest plane extent"},
      {"cluster_tolerance", &cluster_tolerance, 0.01, 10.0, false, "m",
       "Euclidean clustering gap that splits coplanar regions"},
      {"ransac_iterations", &ransac_iterations, 1, 1e5, true, "", "per-region robust fit"},
      {"seed", &seed, 0, 4294967295.0, true, "", "RNG seed of the RANSAC"},
      {"max_planes", &max_planes, 1, 1e6, true, "", "planes kept at most"},
      {"vertical_tolerance", &vertical_tolerance, 0.0, 0.7, false, "rad",
       "normal within this of horizontal: a vertical plane"},
      {"floor_band", &floor_band, 0.0, 10.0, false, "m", "up-facing planes this close to the lowest one are floor"},
      {"opening_cell", &opening_cell, 0.01, 1.0, false, "m", "raster cell of the void detection"},
      {"door_min_width", &door_min_width, 0.0, 10.0, false, "m", "narrowest door"},
      {"door_max_width", &door_max_width, 0.0, 10.0, false, "m", "widest door"},
      {"door_min_height", &door_min_height, 0.0, 10.0, false, "m", "lowest door"},
      {"door_max_height", &door_max_height, 0.0, 10.0, false, "m", "highest door"},
      {"door_floor_tolerance", &door_floor_tolerance, 0.0, 2.0, false, "m",
       "a void starting this close to the floor is a door"},
      {"window_min_width", &window_min_width, 0.0, 20.0, false, "m", "narrowest window"},
      {"window_max_width", &window_max_width, 0.0, 50.0, false, "m", "widest window"},
      {"window_min_height", &window_min_height, 0.0, 20.0, false, "m", "lowest window"},
      {"window_max_height", &window_max_height, 0.0, 50.0, false, "m", "highest window"},
      {"window_min_sill", &window_min_sill, 0.0, 10.0, false, "m", "windows start at least this far above the floor"},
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
      classify_openings(points, out.inliers[k],
                        std::isfinite(floor_z) ? floor_z : std::numeric_limits<double>::quiet_NaN(), s, &out.planes[k]);
  }
  *planes_out = std::move(out.planes);
  if (inliers_out) *inliers_out = std::move(out.inliers);
  if (stats_out) *stats_out = st;
  return Error::ok();
}

}  // namespace bimproj
