// SPDX-License-Identifier: Apache-2.0
#include "planning/visibility.hpp"

#include <algorithm>
#include <numeric>

namespace bimproj::planning {

namespace {

// Target ti at every sample: the most central in-view pose that is collision-free decides.
void check_target(StandSearch& search, size_t ti, SingleViews* out, std::vector<int>* yaw_order) {
  const size_t ns = search.poses.samples.size(), nt = out->nt;
  const ViewCosts& cost = search.costs;
  for (size_t si = 0; si < ns; ++si) {
    if (out->blocked[si]) {
      out->reason[si * nt + ti] = kReasonColliding;
      continue;
    }
    std::iota(yaw_order->begin(), yaw_order->end(), 0);
    // stable: equal costs keep the pose order, whose pitch runs nearest-to-level first.
    std::stable_sort(yaw_order->begin(), yaw_order->end(),
                     [&](int a, int b) { return cost.at(si, ti, a) < cost.at(si, ti, b); });
    int32_t r = kReasonOutOfView;
    for (int j : *yaw_order) {
      if (cost.at(si, ti, j) > 1.0) break;
      if (search.collisions.colliding(si, j)) {
        r = kReasonColliding;
        continue;
      }
      double d, a;
      r = search.check(si, ti, j, &d, &a);
      break;
    }
    out->reason[si * nt + ti] = r;
  }
}

}  // namespace

SingleViews check_targets_alone(StandSearch& search, const FieldOfView& fov) {
  const size_t ns = search.poses.samples.size(), nt = search.targets.size();
  SingleViews v;
  v.nt = nt;
  v.reason.assign(ns * nt, kReasonOutOfView);
  v.blocked.assign(ns, 0);
  v.at_edge.assign(nt, 0);
  for (size_t si = 0; si < ns; ++si) v.blocked[si] = search.collisions.all_yaws_collide(si);  // disc tests first
  std::vector<int> yaw_order(search.poses.npose);
  for (size_t ti = 0; ti < nt; ++ti) {
    search.costs.fill(ti, search.targets[ti], search.poses, fov, 1.0);
    check_target(search, ti, &v, &yaw_order);
    bool ok = false;
    for (size_t si = 0; si < ns && !ok; ++si) ok = v.ok(si, ti);
    if (!ok && (fov.stop_yaw_tolerance > 0 || fov.stop_position_tolerance > 0)) {
      search.costs.fill(ti, search.targets[ti], search.poses, fov, 0.0);
      check_target(search, ti, &v, &yaw_order);
      v.at_edge[ti] = 1;
    }
  }
  return v;
}

}  // namespace bimproj::planning
