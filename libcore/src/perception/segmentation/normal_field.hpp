// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 2 (DESIGN.md §4): the normal field. Each voxel's normal and surface
// variation from a PCA over its 3x3x3 neighbourhood: one voxel alone holds too few points to
// beat 2 cm noise, 27 do.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "perception/segmentation/voxel_grid.hpp"

namespace bimproj::segmentation {

struct NormalField {
  /// Per voxel. A neighbourhood of fewer than 6 points keeps +z and curvature 1 (never a seed,
  /// never grown into).
  std::vector<Eigen::Vector3d> normal;
  std::vector<double> curvature;  ///< surface variation l0 / (l0 + l1 + l2), 0 = flat
};

NormalField estimate_normal_field(const VoxelGrid& grid);

}  // namespace bimproj::segmentation
