// SPDX-License-Identifier: Apache-2.0
// Segmentation stages 3 and 4 (DESIGN.md §4): region growing on the normal field, then the
// merge of touching regions that lie on one plane. Growth starts from the flattest voxels and
// takes a neighbour whose normal is within normal_angle of the region's running fit and whose
// centroid is within distance_threshold of it; noise can stop one surface's growth half way,
// so regions found touching are merged when each lies on the other's plane.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "perception/plane_segmentation.hpp"
#include "perception/segmentation/moments.hpp"
#include "perception/segmentation/normal_field.hpp"
#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj::segmentation {

struct Regions {
  std::vector<PlaneFit> plane;               ///< per region: its running fit when growth ended
  std::vector<std::vector<uint32_t>> cells;  ///< per region: its voxels, in growth order
  /// (earlier region, later region) for each voxel of a later region's growth that touched an
  /// earlier one; unsorted, may repeat.
  std::vector<std::pair<int, int>> contacts;
};

/// Regions of at least min_inliers points, in order of their seed's flatness.
Regions grow_regions(const VoxelGrid& grid, const NormalField& normals, const PlaneSegmentationSettings& s);

struct RegionGroups {
  /// Indexed by region: for the group's root region, the voxels of all its regions (in region
  /// order); empty for every other region.
  std::vector<std::vector<uint32_t>> cells;
  std::vector<int> group_of_cell;  ///< per voxel: its group's root region, -1 for none
};

/// Merges touching regions whose normals agree within normal_angle / 2 and whose centroids lie
/// within distance_threshold / 2 of each other's plane.
RegionGroups merge_coplanar_regions(const Regions& regions, size_t num_cells, const PlaneSegmentationSettings& s);

}  // namespace bimproj::segmentation
