// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 8 (DESIGN.md §4): a cluster of inliers made a DetectedPlane: its normal
// turned towards the sensor (else the cloud's centre), its in-plane axes, its orientation class
// by gravity (the map is z-up), and where it was seen: convex hull, area and support cells.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "perception/plane_segmentation.hpp"
#include "perception/segmentation/moments.hpp"

namespace bimproj::segmentation {

/// Planes with their inlier indices, index for index.
struct PlaneSet {
  std::vector<DetectedPlane> planes;
  std::vector<std::vector<uint32_t>> inliers;
};

/// In-plane basis of normal `n`. Vertical planes (normal within `vertical_tol` of horizontal):
/// u horizontal, v up, so an opening's box reads as width x height; others: u along x.
void in_plane_axes(const Eigen::Vector3d& n, double vertical_tol, Eigen::Vector3d* u, Eigen::Vector3d* v);

/// Fills `dp` from the cluster `part` of `points`, fitted by `fit` (relative to `origin`) with
/// RMS `rms`. `view_dirs` (may be null) are point->sensor directions, `cloud_centre` is
/// origin-relative. False (dp incomplete) when the hull is smaller than s.min_area.
bool describe_plane(const float* points, const float* view_dirs, const Eigen::Vector3d& origin,
                    const Eigen::Vector3d& cloud_centre, const std::vector<uint32_t>& part, const PlaneFit& fit,
                    double rms, const PlaneSegmentationSettings& s, DetectedPlane* dp);

}  // namespace bimproj::segmentation
