// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 9 (DESIGN.md §4.2): the corner-sliver filter, after the planes are ranked
// largest first and capped at max_planes. Where a surface steps back by less than two distance
// thresholds (a door leaf set a few cm into its frame, a reveal, a pilaster) the 3x3x3 normal
// field blends the faces, and the voxels along the step grow into a plane tilted between them
// that lies on no surface (lab seed 5: 22 deg off the wall, across a door jamb, 210 points,
// 0.57 m^2). Such a plane is explained by its larger neighbours: nearly all of its points lie
// within the distance threshold of a larger, non-parallel plane and beside that plane's own
// support. A real face is not: only its strip within the threshold of the edge it shares is,
// which for a face above min_area is a minority.
#pragma once

#include <cstddef>
#include <vector>

#include "perception/plane_segmentation.hpp"
#include "perception/segmentation/plane_description.hpp"

namespace bimproj::segmentation {

/// Share of a plane's points lying on a larger non-parallel neighbour (within the distance
/// threshold, beside its support) from which the plane is a corner sliver, not a surface.
constexpr double kSliverExplainedShare = 0.8;

/// Indices of `planes` by inlier count, largest first, at most `max_planes`.
std::vector<size_t> rank_largest_first(const std::vector<DetectedPlane>& planes, double max_planes);

/// Moves the planes of `in` named by `rank` (largest first: a plane is only tested against
/// planes already kept) into `out` (appended), except the corner slivers; returns how many
/// were dropped. `points` are the cloud the inliers index.
size_t drop_corner_slivers(const float* points, const std::vector<size_t>& rank, PlaneSet* in,
                           const PlaneSegmentationSettings& s, PlaneSet* out);

}  // namespace bimproj::segmentation
