// SPDX-License-Identifier: Apache-2.0
// Goal search, collision stage: the robot body as the collision check tests it against the
// scene's obstacles. The footprint prism between the clearance and the body height is the
// narrow phase; two discs about the base origin over the same band answer most stands at once
// (the disc inside the footprint hits at every yaw when it hits, the disc around it misses at
// every yaw when it misses). The band is checked level, whatever the pose's body pitch.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <fcl/narrowphase/collision_object.h>

namespace bimproj::planning {

struct BodyShapes {
  std::unique_ptr<fcl::CollisionObjectd> prism;  ///< base frame: the footprint, z in [clearance, height]
  /// Cylinders of the band's height centred on the base origin (place them at the band's middle):
  /// inside the footprint (null when the origin is not inside it, or it is within 1 mm of an
  /// edge) and around it.
  std::unique_ptr<fcl::CollisionObjectd> inner, outer;
  double r_in = 0, r_out = 0;  ///< distance from the origin to the nearest edge line / farthest corner [m]
};

/// The shapes for a counter-clockwise `footprint` (base frame xy [m]) and the band
/// [clearance, height] above the floor.
BodyShapes make_body_shapes(const std::vector<Eigen::Vector2d>& footprint, double clearance, double height);

}  // namespace bimproj::planning
