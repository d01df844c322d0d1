// SPDX-License-Identifier: Apache-2.0
// Where the robot can stand: the floor it walks on, as xy triangles (bim frame).
//
// The goal search samples the feasible region (each object's box grown by region_margin); in a
// real building that box reaches through the outer wall, and an object on it (a window, a
// facade fixture) is in view from outside, where there is no floor the robot can reach from
// inside. The planning host gives each floor's walkable faces (slab tops, floor coverings,
// space bottoms at that height) and only samples over them are stands. No area set: every
// sample is a stand (the generated rooms, a scene built by hand).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj::planning {

class StandArea {
 public:
  /// Replaces the area by `num_triangles` triangles, 6 doubles each (x0 y0 x1 y1 x2 y2, bim
  /// frame [m]); 0 clears it. Errors (nothing changes): NULL with a count INVALID_ARGUMENT,
  /// NaN/Inf NOT_FINITE, coordinates beyond 1e7 m OUT_OF_RANGE, only zero-area triangles GEOMETRY.
  Error set(const double* xy, size_t num_triangles);

  bool empty() const { return tris_.empty(); }
  size_t size() const { return tris_.size(); }
  /// Is bim-frame point p over a triangle (edges included)? True when the area is empty.
  bool contains(const Eigen::Vector2d& p) const;

 private:
  struct Tri {
    Eigen::Vector2d a, b, c;
  };
  // Uniform grid over the area's bounds: each cell lists the triangles whose box meets it, so a
  // query tests a handful of triangles, not all of a storey's.
  std::vector<Tri> tris_;
  Eigen::Vector2d lo_ = Eigen::Vector2d::Zero();
  double cell_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_begin_, cell_tris_;
};

}  // namespace bimproj::planning
