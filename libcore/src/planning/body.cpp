// SPDX-License-Identifier: Apache-2.0
#include "planning/body.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>

namespace bimproj::planning {

namespace {

// The robot body as a convex prism, for the narrow phase against obstacle meshes.
std::shared_ptr<fcl::Convexd> make_prism(const std::vector<Eigen::Vector2d>& fp, double z0, double z1) {
  auto verts = std::make_shared<std::vector<fcl::Vector3d>>();
  const int n = int(fp.size());
  for (const auto& p : fp) verts->emplace_back(p.x(), p.y(), z0);
  for (const auto& p : fp) verts->emplace_back(p.x(), p.y(), z1);
  auto faces = std::make_shared<std::vector<int>>();
  faces->push_back(n);
  for (int i = n - 1; i >= 0; --i) faces->push_back(i);  // bottom, outward = down
  faces->push_back(n);
  for (int i = 0; i < n; ++i) faces->push_back(n + i);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    faces->insert(faces->end(), {4, i, j, n + j, n + i});
  }
  return std::make_shared<fcl::Convexd>(verts, n + 2, faces);
}

}  // namespace

BodyShapes make_body_shapes(const std::vector<Eigen::Vector2d>& footprint, double clearance, double height) {
  BodyShapes b;
  b.prism =
      std::make_unique<fcl::CollisionObjectd>(make_prism(footprint, clearance, height), fcl::Transform3d::Identity());
  double r_out = 0, r_in = std::numeric_limits<double>::infinity();
  bool origin_inside = true;
  for (size_t i = 0; i < footprint.size(); ++i) {
    const Eigen::Vector2d a = footprint[i], c = footprint[(i + 1) % footprint.size()];
    r_out = std::max(r_out, a.norm());
    const Eigen::Vector2d e = c - a;
    const double cr = e.x() * (-a.y()) - e.y() * (-a.x());  // > 0: origin left of a CCW edge
    if (cr <= 0) origin_inside = false;
    r_in = std::min(r_in, std::abs(cr) / e.norm());
  }
  const double h = height - clearance;
  b.outer = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Cylinderd>(r_out, h));
  if (origin_inside && r_in > 1e-3)
    b.inner = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Cylinderd>(r_in * 0.999, h));
  b.r_in = r_in;
  b.r_out = r_out;
  return b;
}

}  // namespace bimproj::planning
