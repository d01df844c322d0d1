// SPDX-License-Identifier: Apache-2.0
// Segmentation stage 10 (DESIGN.md §4): labels by gravity (the map is z-up). Vertical planes
// are walls; the lowest up-facing horizontal plane is the floor and the highest down-facing
// one the ceiling, each with the planes within floor_band of it (a floor seen in two pieces at
// one height); other horizontal planes are furniture, OTHER.
#pragma once

#include <vector>

#include "perception/plane_segmentation.hpp"

namespace bimproj::segmentation {

/// Sets each plane's label; returns the floor height [m], +inf when no plane faces up.
double label_surfaces(std::vector<DetectedPlane>* planes, double floor_band);

}  // namespace bimproj::segmentation
