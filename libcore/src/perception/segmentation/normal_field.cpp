// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/normal_field.hpp"

namespace bimproj::segmentation {

NormalField estimate_normal_field(const VoxelGrid& g) {
  const size_t nc = g.cells.size();
  NormalField f;
  f.normal.assign(nc, Eigen::Vector3d::UnitZ());
  f.curvature.assign(nc, 1.0);
  for (size_t ci = 0; ci < nc; ++ci) {
    Moments m;
    for (uint32_t k = g.nb_begin[ci]; k < g.nb_begin[ci + 1]; ++k) m.add(g.cells[g.nb_cells[k]].own);
    if (m.n < 6) continue;
    Eigen::Vector3d mean;
    f.curvature[ci] = m.fit(&f.normal[ci], &mean);
  }
  return f;
}

}  // namespace bimproj::segmentation
