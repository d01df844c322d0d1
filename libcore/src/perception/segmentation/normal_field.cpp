// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/normal_field.hpp"

namespace bimproj::segmentation {

namespace {

// Fewest points in a voxel's neighbourhood for its normal (a plane fit needs 3; a few more keep
// stray returns from making one up). Below it the voxel keeps curvature 1, above any allowed
// max_curvature (<= 0.34): never a seed, never grown into.
constexpr double kMinNormalPoints = 6;

}  // namespace

NormalField estimate_normal_field(const VoxelGrid& g) {
  const size_t nc = g.cells.size();
  NormalField f;
  f.normal.assign(nc, Eigen::Vector3d::UnitZ());
  f.curvature.assign(nc, 1.0);
  for (size_t ci = 0; ci < nc; ++ci) {
    Moments m;
    for (uint32_t k = g.nb_begin[ci]; k < g.nb_begin[ci + 1]; ++k) m.add(g.cells[g.nb_cells[k]].own);
    if (m.n < kMinNormalPoints) continue;
    Eigen::Vector3d mean;
    f.curvature[ci] = m.fit(&f.normal[ci], &mean);
  }
  return f;
}

}  // namespace bimproj::segmentation
