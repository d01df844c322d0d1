// SPDX-License-Identifier: Apache-2.0
// Goal search, collision stage: does the robot body (body.hpp) hit an obstacle standing at a
// pose (poses.hpp)? Answers are cached per sample and yaw: the set cover asks again and again.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "planning/body.hpp"
#include "planning/poses.hpp"
#include "planning/scene.hpp"

namespace bimproj::planning {

class StandCollisions {
 public:
  /// `clearance`, `height`: the body band above the floor `body` was made for. `scene` and
  /// `poses` must outlive this.
  StandCollisions(const Scene& scene, const StandPoses& poses, BodyShapes body, double clearance, double height);

  /// The footprint prism at sample si, pose j's yaw, hits an obstacle.
  bool colliding(size_t si, int j);
  /// It does at every yaw of sample si (the disc tests first: cheap, decisive for most).
  bool all_yaws_collide(size_t si);

 private:
  const Scene& scene_;
  const StandPoses& poses_;
  BodyShapes body_;
  double zmid_ = 0;                  // scene-local z of the band's middle
  std::vector<int8_t> collide_;      // samples x yaws: -1 unknown, 0 free, 1 colliding
  std::vector<int8_t> all_collide_;  // per sample: -1 unknown
};

}  // namespace bimproj::planning
