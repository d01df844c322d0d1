// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/sliver_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

namespace bimproj::segmentation {

std::vector<size_t> rank_largest_first(const std::vector<DetectedPlane>& planes, double max_planes) {
  std::vector<size_t> rank(planes.size());
  std::iota(rank.begin(), rank.end(), 0);
  std::sort(rank.begin(), rank.end(),
            [&](size_t a, size_t b) { return planes[a].num_inliers > planes[b].num_inliers; });
  if (rank.size() > max_planes) rank.resize(static_cast<size_t>(max_planes));
  return rank;
}

size_t drop_corner_slivers(const float* points, const std::vector<size_t>& rank, PlaneSet* in,
                           const PlaneSegmentationSettings& s, PlaneSet* kept) {
  const double cos_parallel = std::cos(s.normal_angle);
  const double near2 = s.cluster_tolerance * s.cluster_tolerance;
  std::vector<DetectedPlane>& out = kept->planes;
  size_t dropped = 0;
  for (size_t k : rank) {
    const DetectedPlane& cp = in->planes[k];
    const auto& pts = in->inliers[k];
    // Neighbours: kept planes not parallel to this one whose hull boxes come within cluster_tolerance.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& h : cp.hull) lo = lo.cwiseMin(h), hi = hi.cwiseMax(h);
    std::vector<const DetectedPlane*> nbs;
    for (const DetectedPlane& q : out) {
      if (std::abs(q.normal.dot(cp.normal)) >= cos_parallel) continue;
      Eigen::Vector3d qlo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), qhi = -qlo;
      for (const auto& h : q.hull) qlo = qlo.cwiseMin(h), qhi = qhi.cwiseMax(h);
      if (((qlo.array() - s.cluster_tolerance) > hi.array()).any() ||
          ((qhi.array() + s.cluster_tolerance) < lo.array()).any())
        continue;
      nbs.push_back(&q);
    }
    size_t explained = 0;
    if (!nbs.empty()) {
      // Stops once too many points are unexplained: a real face is decided after a fraction of its points.
      const double max_unexplained = (1.0 - kSliverExplainedShare) * double(pts.size());
      size_t unexplained = 0;
      for (uint32_t i : pts) {
        if (double(unexplained) > max_unexplained) break;
        const Eigen::Vector3d p(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
        bool ok = false;
        for (const DetectedPlane* q : nbs) {
          if (std::abs(q->normal.dot(p) - q->offset) > s.distance_threshold) continue;
          for (const auto& c : q->support)
            if ((c - p).squaredNorm() <= near2) {
              ok = true;
              break;
            }
          if (ok) break;
        }
        explained += ok;
        unexplained += !ok;
      }
    }
    if (!nbs.empty() && double(explained) >= kSliverExplainedShare * double(pts.size())) {
      ++dropped;
      continue;
    }
    out.push_back(std::move(in->planes[k]));
    kept->inliers.push_back(std::move(in->inliers[k]));
  }
  return dropped;
}

}  // namespace bimproj::segmentation
