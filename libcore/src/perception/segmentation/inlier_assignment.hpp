// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 6 (DESIGN.md §4): inliers at full resolution. The planes were found on
// voxels; each point now goes to the nearest plane among the groups of its own and its
// neighbouring voxels, within distance_threshold, so a point in a voxel straddling two
// surfaces goes to the surface it lies on.
#pragma once

#include <cstdint>
#include <vector>

#include "perception/segmentation/plane_fit.hpp"
#include "perception/segmentation/region_growing.hpp"
#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj::segmentation {

/// Point indices per group (indexed like RegionGroups::cells), in voxel order.
std::vector<std::vector<uint32_t>> assign_inliers(const float* points, const VoxelGrid& grid,
                                                  const RegionGroups& groups, const GroupPlanes& planes,
                                                  double distance_threshold);

}  // namespace bimproj::segmentation
