// SPDX-License-Identifier: Apache-2.0
// Goal search, second stage: the candidate stand poses. Positions: the feasible region, as in
// paper §3.1.2 (each target's floor footprint, its element's xy bounding box grown by a margin,
// all united), sampled on a square grid; body pitches over the legged base's range.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "planning/planar.hpp"
#include "planning/scene.hpp"
#include "planning/targets.hpp"

namespace bimproj::planning {

struct Stands {
  Region2 region;                        ///< feasible region, scene-local xy
  std::vector<Eigen::Vector2d> samples;  ///< grid cell centres inside it, row by row (scene-local xy)
};

/// The region around `targets` (objects[t.object].element's box grown by `margin`) and its
/// samples `resolution` apart that lie over the scene's stand area (the floor's walkable faces;
/// every sample when it has none). OUT_OF_RANGE when the grid over the region's bounding box
/// would have more than `max_samples` cells.
Error stand_samples(const Scene& scene, const std::vector<ObjectBases>& objects, const std::vector<Target>& targets,
                    double margin, double resolution, double max_samples, Stands* out);

/// Body pitch candidates over [lo, hi], at most `step` apart, ends included (just `lo` when
/// lo == hi), ordered by |pitch| (stable: of two equally level, the lower first) so that equal
/// costs later keep the body nearest to level.
std::vector<double> pitch_candidates(double lo, double hi, double step);

}  // namespace bimproj::planning
