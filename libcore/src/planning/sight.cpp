// SPDX-License-Identifier: Apache-2.0
#include "planning/sight.hpp"

#include <algorithm>
#include <cmath>

namespace bimproj::planning {

SightLimits sight_limits(const GoalSettings& s) {
  SightLimits l;
  l.max_distance = s.max_distance;
  l.max_incidence = s.max_incidence;
  l.max_incidence_floor = std::isnan(s.max_incidence_floor) ? s.max_incidence : s.max_incidence_floor;
  l.los_end_margin = s.los_end_margin;
  return l;
}

int32_t check_sight(const Scene& scene, const Target& target, const Eigen::Vector3d& P, const SightLimits& l,
                    double* dist, double* inc) {
  constexpr uint32_t kOccluders = kRoleCandidate | kRoleObstacle;  // everything already built
  double dsum = 0, imax = 0;
  for (const auto& b : target.bases) {
    const Eigen::Vector3d r = P - b.centroid;
    const double d = r.norm();
    if (d > l.max_distance) return kReasonTooFar;
    const double cosang = b.normal.dot(r) / std::max(d, 1e-12);
    if (cosang <= 0.0) return kReasonTooOblique;  // projector behind the surface
    const double ang = std::acos(std::min(1.0, cosang));
    if (ang > (b.floor ? l.max_incidence_floor : l.max_incidence)) return kReasonTooOblique;
    dsum += d;
    imax = std::max(imax, ang);
  }
  for (const auto& b : target.bases)
    for (const auto& q : b.los_points) {
      const Eigen::Vector3d r = P - q;
      const double d = r.norm();
      if (d <= l.los_end_margin) continue;
      if (scene.segment_blocked(P, q + r * (l.los_end_margin / d), kOccluders, nullptr)) return kReasonOccluded;
    }
  *dist = dsum / double(target.bases.size());
  *inc = imax;
  return kReasonOk;
}

}  // namespace bimproj::planning
