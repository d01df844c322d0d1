// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/plane_fit.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace bimproj::segmentation {

namespace {

// Three RANSAC samples whose cross product is shorter than this are collinear (or repeated) [m^2].
constexpr double kMinSampleCross = 1e-9;

}  // namespace

PlaneFit lsq_fit(const float* pts, const Eigen::Vector3d& o, const std::vector<uint32_t>& idx, double* rms) {
  Moments m;
  for (uint32_t i : idx) m.add(Eigen::Vector3d(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]) - o);
  PlaneFit f;
  Eigen::Vector3d ev;
  m.fit(&f.n, &f.c, &ev);
  f.d = f.n.dot(f.c);
  // The smallest eigenvalue of the covariance is the mean squared distance to the LSQ plane.
  if (rms) *rms = std::sqrt(std::max(0.0, ev(0)));
  return f;
}

GroupPlanes fit_group_planes(const VoxelGrid& grid, const RegionGroups& groups, const PlaneSegmentationSettings& s) {
  const auto& cells = grid.cells;
  std::mt19937 rng(static_cast<uint32_t>(s.seed));
  GroupPlanes out;
  out.plane.resize(groups.cells.size());
  for (size_t r = 0; r < groups.cells.size(); ++r) {
    const auto& g = groups.cells[r];
    if (g.empty()) continue;
    double best = -1;
    PlaneFit bestf;
    std::uniform_int_distribution<size_t> pick(0, g.size() - 1);
    const int iters = g.size() < 3 ? 0 : static_cast<int>(s.ransac_iterations);
    for (int it = 0; it < iters; ++it) {
      const Eigen::Vector3d a = cells[g[pick(rng)]].own.mean(), b = cells[g[pick(rng)]].own.mean(),
                            c = cells[g[pick(rng)]].own.mean();
      Eigen::Vector3d nn = (b - a).cross(c - a);
      if (nn.norm() < kMinSampleCross) continue;
      nn.normalize();
      const double d = nn.dot(a);
      double score = 0;
      for (uint32_t k : g)
        if (std::abs(nn.dot(cells[k].own.mean()) - d) <= s.distance_threshold) score += cells[k].own.n;
      if (score > best) best = score, bestf = {nn, a, d};
    }
    // No hypothesis (fewer than 3 voxels, or all degenerate): the least-squares fit of all.
    Moments acc;
    for (uint32_t k : g)
      if (best < 0 || std::abs(bestf.n.dot(cells[k].own.mean()) - bestf.d) <= s.distance_threshold)
        acc.add(cells[k].own);
    PlaneFit f;
    acc.fit(&f.n, &f.c);
    f.d = f.n.dot(f.c);
    out.plane[r] = f;
    out.ids.push_back(static_cast<int>(r));
  }
  return out;
}

}  // namespace bimproj::segmentation
