// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 11 (DESIGN.md §4.2): a wall solid, door or window by the voids of its
// inliers. The inliers are rasterised in the wall's (u, v) plane; a 4-connected void that does
// not reach the wall's sides or top (its outline, not an opening) and fills at least half its
// box is a door when it starts at the floor, a window when above the sill height, each within
// the settings' size limits.
#pragma once

#include <cstdint>
#include <vector>

#include "perception/plane_segmentation.hpp"

namespace bimproj {

/// Void detection on one vertical plane's inliers: sets plane->openings and opening_mask.
/// `floor_z` is the floor height [m] (NaN: the plane's own lowest inlier).
void classify_openings(const float* points, const std::vector<uint32_t>& inliers, double floor_z,
                       const PlaneSegmentationSettings& s, DetectedPlane* plane);

}  // namespace bimproj
