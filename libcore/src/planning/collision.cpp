// SPDX-License-Identifier: Apache-2.0
#include "planning/collision.hpp"

#include <algorithm>
#include <utility>

namespace bimproj::planning {

StandCollisions::StandCollisions(const Scene& scene, const StandPoses& poses, BodyShapes body, double clearance,
                                 double height)
    : scene_(scene),
      poses_(poses),
      body_(std::move(body)),
      zmid_(poses.floor + 0.5 * (clearance + height)),
      collide_(poses.samples.size() * poses.nyaw, int8_t(-1)),
      all_collide_(poses.samples.size(), int8_t(-1)) {}

// The body band is checked level, whatever the pose's pitch: pitched 20° its ends move about
// 0.35 m · sin 20° ≈ 0.12 m up or down, which this check does not see (an obstacle just above or
// below the band at the body's ends). Pitch changes neither the footprint's reach nor its yaw.
bool StandCollisions::colliding(size_t si, int j) {
  const int yi = poses_.yaw_index(j);
  int8_t& c = collide_[si * poses_.nyaw + yi];
  if (c >= 0) return c == 1;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = Eigen::AngleAxisd(yi * poses_.yaw_step, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tf.translation() = Eigen::Vector3d(poses_.samples[si].x(), poses_.samples[si].y(), poses_.floor);
  body_.prism->setTransform(tf);
  c = scene_.collides(body_.prism.get(), kRoleObstacle) ? 1 : 0;
  return c == 1;
}

bool StandCollisions::all_yaws_collide(size_t si) {
  int8_t& a = all_collide_[si];
  if (a >= 0) return a == 1;
  const int nyaw = poses_.nyaw;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = Eigen::Vector3d(poses_.samples[si].x(), poses_.samples[si].y(), zmid_);
  // Quick answers first: the disc inside the footprint hits at every yaw; the disc around
  // it misses at every yaw.
  if (body_.inner) {
    body_.inner->setTransform(tf);
    if (scene_.collides(body_.inner.get(), kRoleObstacle)) {
      std::fill(collide_.begin() + si * nyaw, collide_.begin() + (si + 1) * nyaw, int8_t(1));
      return (a = 1) == 1;
    }
  }
  body_.outer->setTransform(tf);
  if (!scene_.collides(body_.outer.get(), kRoleObstacle)) {
    std::fill(collide_.begin() + si * nyaw, collide_.begin() + (si + 1) * nyaw, int8_t(0));
    return (a = 0) == 1;
  }
  a = 1;
  for (int yi = 0; yi < nyaw; ++yi)
    if (!colliding(si, yi * poses_.npitch)) {
      a = 0;
      break;
    }
  return a == 1;
}

}  // namespace bimproj::planning
