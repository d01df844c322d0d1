// SPDX-License-Identifier: Apache-2.0
#include "planning/stands.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace bimproj::planning {

Error stand_samples(const Scene& scene, const std::vector<ObjectBases>& objects, const std::vector<Target>& targets,
                    double margin, double resolution, double max_samples, Stands* out) {
  std::vector<std::vector<Eigen::Vector2d>> boxes;
  for (const auto& t : targets) {
    const Eigen::AlignedBox3d& b = scene.element(objects[t.object].element).box;
    const Eigen::Vector2d lo(b.min().x() - margin, b.min().y() - margin),
        hi(b.max().x() + margin, b.max().y() + margin);
    boxes.push_back({lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}});
  }
  Stands st;
  st.region = union_polygons(boxes);
  Eigen::AlignedBox2d rb;
  for (const auto& p : st.region.points) rb.extend(p);
  const double nx = std::ceil(rb.sizes().x() / resolution), ny = std::ceil(rb.sizes().y() / resolution);
  if (nx * ny > max_samples)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "goal grid would have " + std::to_string(nx * ny) +
                                                  " samples, above max_samples " + std::to_string(max_samples) +
                                                  ": raise grid_resolution");
  for (int iy = 0; iy < int(ny); ++iy)
    for (int ix = 0; ix < int(nx); ++ix) {
      const Eigen::Vector2d p(rb.min().x() + (ix + 0.5) * resolution, rb.min().y() + (iy + 0.5) * resolution);
      // over the floor the robot may stand on (the stand area is bim-frame; empty: anywhere)
      if (st.region.contains(p) && scene.stand_area().contains(p + scene.origin().head<2>())) st.samples.push_back(p);
    }
  *out = std::move(st);
  return Error::ok();
}

std::vector<double> pitch_candidates(double lo, double hi, double step) {
  const double span = hi - lo;
  const int steps = span > 0 ? std::max(1, int(std::ceil(span / step - 1e-9))) : 0;
  std::vector<double> out;
  for (int k = 0; k <= steps; ++k) out.push_back(steps ? lo + span * k / steps : lo);
  std::stable_sort(out.begin(), out.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
  return out;
}

}  // namespace bimproj::planning
