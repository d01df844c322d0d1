// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 1 (DESIGN.md §4): the voxel grid. Finite points are binned into voxels
// of `voxel_size` about the first finite point (origin-relative coordinates keep the sums of
// squares well conditioned far from the map origin), each voxel's moments summed, its points
// made contiguous, and its occupied 3x3x3 neighbourhood listed once, because the normal field,
// region growing and inlier assignment all walk it and the hash probes are cache misses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "perception/segmentation/moments.hpp"

namespace bimproj::segmentation {

struct VoxelCell {
  int32_t x, y, z;                ///< integer voxel coordinates
  Moments own;                    ///< of the voxel's points (origin-relative)
  uint32_t begin = 0, count = 0;  ///< the voxel's points: VoxelGrid::order[begin, begin + count)
};

struct VoxelGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< the first finite point, map [m]
  size_t non_finite = 0;                             ///< points skipped (NaN / Inf)
  std::vector<VoxelCell> cells;                      ///< in order of first point
  std::vector<uint32_t> order;                       ///< finite point indices grouped by voxel
  /// Occupied 3x3x3 neighbourhood of voxel c (itself included): nb_cells[nb_begin[c], nb_begin[c + 1]).
  std::vector<uint32_t> nb_begin, nb_cells;

  /// Mean of all finite points, origin-relative.
  Eigen::Vector3d centroid() const;
};

/// Builds the grid of the `n` points (xyz floats). Errors: NOT_FINITE when no point is finite,
/// OUT_OF_RANGE when the cloud spans more voxels than the voxel key holds.
Error build_voxel_grid(const float* points, size_t n, double voxel_size, VoxelGrid* grid);

}  // namespace bimproj::segmentation
