// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 7 (DESIGN.md §4): least-squares refit of each group's inliers, then the
// split into Euclidean clusters inside the plane. Coplanar surfaces apart (two walls either
// side of a door, the same wall line in two rooms) are separate planes: the inliers are
// rasterised in the plane at cluster_tolerance and 8-connected cells form one cluster.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "perception/plane_segmentation.hpp"
#include "perception/segmentation/moments.hpp"
#include "perception/segmentation/plane_description.hpp"
#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj::segmentation {

/// Clusters of the points `idx` (relative to `origin`) on the plane `fit` with in-plane axes
/// u, v: index lists in order of their first point, each in the order of `idx`.
std::vector<std::vector<uint32_t>> split_clusters(const float* points, const Eigen::Vector3d& origin,
                                                  const std::vector<uint32_t>& idx, const PlaneFit& fit,
                                                  const Eigen::Vector3d& u, const Eigen::Vector3d& v, double tolerance);

/// Every cluster of at least min_inliers points and min_area of each group in `ids`
/// (`inliers` indexed by group), described as a DetectedPlane, in group then cluster order.
PlaneSet refit_and_split(const float* points, const float* view_dirs, const VoxelGrid& grid,
                         const std::vector<int>& ids, const std::vector<std::vector<uint32_t>>& inliers,
                         const PlaneSegmentationSettings& s);

}  // namespace bimproj::segmentation
