// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/surface_labels.hpp"

#include <algorithm>
#include <limits>

namespace bimproj::segmentation {

double label_surfaces(std::vector<DetectedPlane>* planes, double floor_band) {
  double floor_z = std::numeric_limits<double>::infinity(), ceil_z = -std::numeric_limits<double>::infinity();
  for (const auto& p : *planes)
    if (p.orientation == kPlaneHorizontal) {
      if (p.normal.z() > 0) floor_z = std::min(floor_z, p.centroid.z());
      else ceil_z = std::max(ceil_z, p.centroid.z());
    }
  for (auto& p : *planes) {
    if (p.orientation == kPlaneVertical) p.label = BIMPROJ_LABEL_WALL;
    else if (p.orientation == kPlaneHorizontal && p.normal.z() > 0 && p.centroid.z() <= floor_z + floor_band)
      p.label = BIMPROJ_LABEL_FLOOR;
    else if (p.orientation == kPlaneHorizontal && p.normal.z() < 0 && p.centroid.z() >= ceil_z - floor_band)
      p.label = BIMPROJ_LABEL_CEILING;
  }
  return floor_z;
}

}  // namespace bimproj::segmentation
