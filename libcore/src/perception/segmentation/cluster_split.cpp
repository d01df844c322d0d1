// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/cluster_split.hpp"

#include <utility>

#include "perception/segmentation/plane_fit.hpp"
#include "perception/voxel_hash.hpp"

namespace bimproj::segmentation {

std::vector<std::vector<uint32_t>> split_clusters(const float* points, const Eigen::Vector3d& o,
                                                  const std::vector<uint32_t>& idx, const PlaneFit& f,
                                                  const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                                  double tolerance) {
  const double cinv = 1.0 / tolerance;
  VoxelHash g2;
  g2.reserve(idx.size() / 4 + 16);
  std::vector<std::pair<int32_t, int32_t>> gcell;
  std::vector<uint32_t> pcell(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    const uint32_t i = idx[k];
    const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o - f.c;
    const int64_t a = voxel_coord(u.dot(p), cinv), b = voxel_coord(v.dot(p), cinv);
    const uint32_t gc = g2.insert(voxel_key(a, b, 0), static_cast<uint32_t>(gcell.size()));
    if (gc == gcell.size()) gcell.emplace_back(int32_t(a), int32_t(b));
    pcell[k] = gc;
  }
  std::vector<int> lab(gcell.size(), -1);
  int nclusters = 0;
  std::vector<uint32_t> queue;
  for (size_t s0 = 0; s0 < gcell.size(); ++s0) {
    if (lab[s0] >= 0) continue;
    queue.assign(1, static_cast<uint32_t>(s0));
    lab[s0] = nclusters;
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const auto [a, b] = gcell[queue[qi]];
      for (int db = -1; db <= 1; ++db)
        for (int da = -1; da <= 1; ++da) {
          const uint32_t nb = g2.find(voxel_key(a + da, b + db, 0));
          if (nb != VoxelHash::kNone && lab[nb] < 0) {
            lab[nb] = nclusters;
            queue.push_back(nb);
          }
        }
    }
    ++nclusters;
  }
  std::vector<std::vector<uint32_t>> parts(nclusters);
  for (size_t k = 0; k < idx.size(); ++k) parts[lab[pcell[k]]].push_back(idx[k]);
  return parts;
}

PlaneSet refit_and_split(const float* points, const float* view_dirs, const VoxelGrid& grid,
                         const std::vector<int>& ids, const std::vector<std::vector<uint32_t>>& inliers,
                         const PlaneSegmentationSettings& s) {
  const Eigen::Vector3d o = grid.origin;
  const Eigen::Vector3d cloud_c = grid.centroid();
  PlaneSet out;
  for (int r : ids) {
    const auto& idx = inliers[r];
    if (idx.size() < s.min_inliers) continue;
    double region_rms = 0;
    const PlaneFit f = lsq_fit(points, o, idx, &region_rms);
    Eigen::Vector3d u, v;
    in_plane_axes(f.n, s.vertical_tolerance, &u, &v);
    auto parts = split_clusters(points, o, idx, f, u, v, s.cluster_tolerance);
    for (auto& part : parts) {
      if (part.size() < s.min_inliers) continue;
      // One cluster: it is the group, whose fit is already known.
      double rms = region_rms;
      const PlaneFit pf = parts.size() == 1 ? f : lsq_fit(points, o, part, &rms);
      DetectedPlane dp;
      if (!describe_plane(points, view_dirs, o, cloud_c, part, pf, rms, s, &dp)) continue;
      out.planes.push_back(std::move(dp));
      out.inliers.push_back(std::move(part));
    }
  }
  return out;
}

}  // namespace bimproj::segmentation
