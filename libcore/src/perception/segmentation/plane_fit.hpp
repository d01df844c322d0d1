// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 5 (DESIGN.md §4): one robust plane per merged region group, and the
// least-squares plane of indexed points the later stages refit with. The group's plane is a
// RANSAC over its voxel centroids (weighted by point count) followed by a least-squares fit
// over the consensus voxels: voxels straddling a corner would tilt a plain fit.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "perception/plane_segmentation.hpp"
#include "perception/segmentation/moments.hpp"
#include "perception/segmentation/region_growing.hpp"
#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj::segmentation {

/// Least-squares (PCA) plane of the points `idx` of `pts` (xyz floats), relative to `origin`;
/// `rms` (may be null) receives the RMS distance of the points to it.
PlaneFit lsq_fit(const float* pts, const Eigen::Vector3d& origin, const std::vector<uint32_t>& idx, double* rms);

struct GroupPlanes {
  std::vector<PlaneFit> plane;  ///< indexed like RegionGroups::cells; set for groups only
  std::vector<int> ids;         ///< the groups (non-empty RegionGroups::cells), ascending
};

/// One RNG seeded from s.seed runs through the groups in ascending order, so the result
/// depends on the settings alone.
GroupPlanes fit_group_planes(const VoxelGrid& grid, const RegionGroups& groups, const PlaneSegmentationSettings& s);

}  // namespace bimproj::segmentation
