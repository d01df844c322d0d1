// SPDX-License-Identifier: Apache-2.0
#include "planning/targets.hpp"

#include <algorithm>
#include <cmath>

namespace bimproj::planning {

std::vector<Target> make_targets(const std::vector<ObjectBases>& objects, double los_points) {
  constexpr double kPi = 3.14159265358979323846;
  std::vector<Target> targets;
  for (uint32_t k = 0; k < objects.size(); ++k) {
    const ObjectBases& ob = objects[k];
    if (ob.bases.empty()) continue;
    Target t;
    t.object = k;
    for (const Base& b : ob.bases) {
      TargetBase tb;
      tb.centroid = b.face.to3(b.outline.centroid());
      tb.normal = b.face.normal;
      tb.floor = tb.normal.z() >= std::cos(10.0 * kPi / 180.0);
      tb.los_points.push_back(tb.centroid);
      const size_t np = b.outline.points.size();
      const size_t want = size_t(los_points);
      const size_t stride = std::max<size_t>(1, (np + want - 1) / std::max<size_t>(want, 1));
      for (size_t i = 0; i < np; ++i) {
        const Eigen::Vector3d p = b.face.to3(b.outline.points[i]);
        t.points.push_back(p);
        if (i % stride == 0) tb.los_points.push_back(p);
      }
      t.bases.push_back(std::move(tb));
    }
    targets.push_back(std::move(t));
  }
  return targets;
}

}  // namespace bimproj::planning
