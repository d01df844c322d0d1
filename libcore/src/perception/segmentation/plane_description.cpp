// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/plane_description.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "perception/voxel_hash.hpp"

namespace bimproj::segmentation {

void in_plane_axes(const Eigen::Vector3d& n, double vertical_tol, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  if (std::abs(n.z()) < std::cos(vertical_tol)) {
    *u = z.cross(n).normalized();
    *v = n.cross(*u);
    if (v->z() < 0) {
      *u = -*u;
      *v = -*v;
    }
  } else {
    const Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
    *u = (ref - ref.dot(n) * n).normalized();
    *v = n.cross(*u);
  }
}

bool describe_plane(const float* points, const float* view_dirs, const Eigen::Vector3d& o,
                    const Eigen::Vector3d& cloud_c, const std::vector<uint32_t>& part, const PlaneFit& pf, double rms,
                    const PlaneSegmentationSettings& s, DetectedPlane* out) {
  DetectedPlane& dp = *out;
  dp.rms = rms;
  dp.normal = pf.n;
  dp.centroid = pf.c + o;
  // Orientation: towards the sensor that saw the points, else towards the cloud's centre.
  double side = 0;
  if (view_dirs) {
    for (uint32_t i : part)
      side += dp.normal.dot(Eigen::Vector3d(view_dirs[3 * i], view_dirs[3 * i + 1], view_dirs[3 * i + 2]));
  } else {
    side = dp.normal.dot(cloud_c - pf.c);
  }
  if (side < 0) dp.normal = -dp.normal;
  dp.offset = dp.normal.dot(dp.centroid);
  dp.num_inliers = part.size();
  in_plane_axes(dp.normal, s.vertical_tolerance, &dp.axis_u, &dp.axis_v);
  const double nz = std::abs(dp.normal.z());
  dp.orientation = nz >= std::cos(s.vertical_tolerance)   ? kPlaneHorizontal
                   : nz <= std::sin(s.vertical_tolerance) ? kPlaneVertical
                                                          : kPlaneOther;
  // Hull from the extreme points of each raster cell (the hull of all points to within a cell).
  const double cinv = 1.0 / s.cluster_tolerance;
  VoxelHash hc;
  std::vector<std::array<Eigen::Vector2d, 4>> ext;
  std::vector<std::pair<Eigen::Vector2d, int>> occ;  // per cell: sum of (u, v), count
  for (uint32_t i : part) {
    const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - dp.centroid;
    const Eigen::Vector2d q(dp.axis_u.dot(p), dp.axis_v.dot(p));
    const uint32_t e =
        hc.insert(voxel_key(voxel_coord(q.x(), cinv), voxel_coord(q.y(), cinv), 0), static_cast<uint32_t>(ext.size()));
    if (e == ext.size()) {
      ext.push_back({q, q, q, q});
      occ.emplace_back(q, 1);
      continue;
    }
    occ[e].first += q;
    ++occ[e].second;
    auto& x = ext[e];
    if (q.x() < x[0].x()) x[0] = q;
    if (q.x() > x[1].x()) x[1] = q;
    if (q.y() < x[2].y()) x[2] = q;
    if (q.y() > x[3].y()) x[3] = q;
  }
  std::vector<Eigen::Vector2d> cand2;
  cand2.reserve(4 * ext.size());
  for (const auto& x : ext) cand2.insert(cand2.end(), x.begin(), x.end());
  const auto hull = convex_hull_2d(std::move(cand2));
  double area = 0;
  for (size_t k = 0; k < hull.size(); ++k) {
    const auto& a = hull[k];
    const auto& b = hull[(k + 1) % hull.size()];
    area += a.x() * b.y() - a.y() * b.x();
  }
  dp.area = 0.5 * std::abs(area);
  if (dp.area < s.min_area) return false;
  for (const auto& q : hull) dp.hull.push_back(dp.centroid + q.x() * dp.axis_u + q.y() * dp.axis_v);
  dp.support_cell = s.cluster_tolerance;
  dp.support.reserve(occ.size());
  for (const auto& [sum, k] : occ) {
    const Eigen::Vector2d q = sum / double(k);
    dp.support.push_back(dp.centroid + q.x() * dp.axis_u + q.y() * dp.axis_v);
  }
  return true;
}

}  // namespace bimproj::segmentation
