// SPDX-License-Identifier: Apache-2.0
// Plane segmentation of a map point cloud (DESIGN.md §4.2, paper §3.2.1): planes found
// by region growing on a voxel-grid normal field, each fitted robustly (RANSAC on the
// region's voxel centroids), inliers collected at full resolution, least-squares refit,
// split into Euclidean clusters inside the plane (two coplanar walls either side of a
// door are two planes), labelled by gravity (the map is z-up) and, for walls, classified
// solid / door / window from the voids of their inliers. Each of these stages is a unit of
// its own under perception/segmentation/; segment_planes composes them.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "perception/settings_table.hpp"

namespace bimproj {

/// Orientation classes (values equal BIMPROJ_PLANE_*).
enum PlaneOrientation { kPlaneOther = 0, kPlaneHorizontal = 1, kPlaneVertical = 2 };
/// Opening types (values equal BIMPROJ_OPENING_*), also bits of DetectedPlane::opening_mask.
enum OpeningType { kOpeningDoor = 1, kOpeningWindow = 2 };

struct Opening {
  int type = kOpeningDoor;
  Eigen::Vector2d uv_min, uv_max;  ///< box in the plane's (axis_u, axis_v) coordinates about `origin` [m]
  double width = 0, height = 0;    ///< [m]
  double sill = 0;                 ///< bottom above the floor [m]
};

struct DetectedPlane {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< map [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, towards the side the sensor saw
  double offset = 0.0;                                 ///< normal . p = offset [m]
  Eigen::Vector3d axis_u, axis_v;                      ///< in-plane basis; vertical planes: u horizontal, v up
  std::vector<Eigen::Vector3d> hull;  ///< convex hull of the inliers in the plane, map [m], CCW about normal
  double area = 0.0;                  ///< hull area [m^2]
  size_t num_inliers = 0;
  double rms = 0.0;  ///< fit RMS [m]
  int orientation = kPlaneOther;
  int label = BIMPROJ_LABEL_OTHER;  ///< WALL, FLOOR, CEILING or OTHER
  uint32_t opening_mask = 0;        ///< bits (1 << OpeningType)... see opening_bit()
  std::vector<Opening> openings;
  /// Where the plane was actually seen: the mean of its inliers in each occupied cell of a
  /// square grid in the plane (edge `support_cell`), projected onto the plane, map [m]. The
  /// aligner weighs point-level evidence by this occupied area, not by the (convex, often
  /// much larger) hull of a sparse or fragmented plane. Empty for planes given by hand.
  std::vector<Eigen::Vector3d> support;
  double support_cell = 0.0;  ///< [m]
};

inline uint32_t opening_bit(int type) { return 1u << type; }

struct PlaneSegmentationSettings {
  double voxel_size = 0.1;           ///< normal-field voxel [m]
  double distance_threshold = 0.06;  ///< inlier gate (3 sigma of 2 cm noise) [m]
  double normal_angle = 0.2;         ///< region growing: voxel normal vs region normal [rad]
  double max_curvature = 0.08;       ///< voxels above this surface variation are not grown into
  double min_inliers = 150;          ///< smallest plane [points]
  double min_area = 0.3;             ///< smallest plane [m^2]
  double cluster_tolerance = 0.2;    ///< Euclidean clustering gap inside a plane [m]
  double ransac_iterations = 64;     ///< per-region robust fit
  double seed = 1;                   ///< RNG seed of the RANSAC
  double max_planes = 500;
  double vertical_tolerance = 0.1745;                   ///< normal within this of horizontal = vertical plane [rad]
  double floor_band = 0.3;                              ///< up-facing planes this close to the lowest one are floor [m]
  double opening_cell = 0.1;                            ///< raster cell for void detection [m]
  double door_min_width = 0.6, door_max_width = 2.5;    ///< [m]
  double door_min_height = 1.6, door_max_height = 3.2;  ///< [m]
  double door_floor_tolerance = 0.2;                    ///< a void starting this close to the floor is a door [m]
  double window_min_width = 0.3, window_max_width = 6.0;    ///< [m]
  double window_min_height = 0.3, window_max_height = 3.0;  ///< [m]
  double window_min_sill = 0.2;                             ///< windows start at least this far above the floor [m]

  std::vector<SettingEntry> table();
};

struct SegmentationStats {
  size_t points_in = 0, points_non_finite = 0, points_assigned = 0, voxels = 0, regions = 0;
  size_t slivers_dropped = 0;  ///< corner slivers explained by larger neighbours (not planes)
};

/// Segments `n` points (xyz floats, map frame). `view_dirs` (3n floats, point->sensor
/// directions, may be null) orients the normals towards the sensor; without it normals
/// face the centroid of the cloud. `inliers` (may be null) receives each plane's point indices.
Error segment_planes(const float* points, const float* view_dirs, size_t n, const PlaneSegmentationSettings& s,
                     std::vector<DetectedPlane>* planes, std::vector<std::vector<uint32_t>>* inliers,
                     SegmentationStats* stats);

/// 2-D convex hull (Andrew's monotone chain), counter-clockwise, no collinear points.
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> pts);

}  // namespace bimproj
