// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/inlier_assignment.hpp"

#include <algorithm>
#include <cmath>

namespace bimproj::segmentation {

std::vector<std::vector<uint32_t>> assign_inliers(const float* points, const VoxelGrid& grid,
                                                  const RegionGroups& groups, const GroupPlanes& planes,
                                                  double distance_threshold) {
  const Eigen::Vector3d o = grid.origin;
  std::vector<std::vector<uint32_t>> out(groups.cells.size());
  std::vector<int> cand;
  for (size_t ci = 0; ci < grid.cells.size(); ++ci) {
    const VoxelCell& c = grid.cells[ci];
    cand.clear();
    for (uint32_t k = grid.nb_begin[ci]; k < grid.nb_begin[ci + 1]; ++k) {
      const int r = groups.group_of_cell[grid.nb_cells[k]];
      if (r >= 0 && std::find(cand.begin(), cand.end(), r) == cand.end()) cand.push_back(r);
    }
    if (cand.empty()) continue;
    for (uint32_t k = c.begin; k < c.begin + c.count; ++k) {
      const uint32_t i = grid.order[k];
      const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o;
      int best = -1;
      double bd = distance_threshold;
      for (int r : cand) {
        const double d = std::abs(planes.plane[r].n.dot(p) - planes.plane[r].d);
        if (d <= bd) bd = d, best = r;
      }
      if (best >= 0) out[best].push_back(i);
    }
  }
  return out;
}

}  // namespace bimproj::segmentation
