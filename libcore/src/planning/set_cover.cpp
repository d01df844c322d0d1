// SPDX-License-Identifier: Apache-2.0
#include "planning/set_cover.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace bimproj::planning {

namespace {

struct Cand {
  size_t n = 0;
  double score = std::numeric_limits<double>::infinity();
  size_t si = 0;
  int j = 0;
  std::vector<uint32_t> set;
};

// The largest set of remaining targets one pose of sample si serves (the most central pose of
// it), or n = 0; poses that cannot beat `best_n` are not checked.
Cand best_at_sample(StandSearch& search, const SingleViews& single, const std::vector<char>& remaining, size_t si,
                    size_t best_n) {
  const size_t nt = search.targets.size();
  const ViewCosts& cost = search.costs;
  struct Y {
    int j;
    size_t n;
    double central;
  };
  std::vector<Y> ys;
  for (int j = 0; j < search.poses.npose; ++j) {
    size_t n = 0;
    double central = 0;
    for (size_t ti = 0; ti < nt; ++ti)
      if (remaining[ti] && single.ok(si, ti) && cost.at(si, ti, j) <= 1.0) {
        ++n;
        central = std::max(central, cost.at(si, ti, j));
      }
    if (n) ys.push_back({j, n, central});
  }
  std::stable_sort(ys.begin(), ys.end(),
                   [](const Y& a, const Y& b) { return a.n != b.n ? a.n > b.n : a.central < b.central; });
  Cand local;
  for (const Y& y : ys) {
    if (y.n <= local.n || y.n < best_n) break;
    if (search.collisions.colliding(si, y.j)) continue;
    std::vector<uint32_t> set;
    double dsum = 0, isum = 0;
    for (size_t ti = 0; ti < nt; ++ti) {
      if (!(remaining[ti] && single.ok(si, ti) && cost.at(si, ti, y.j) <= 1.0)) continue;
      double d, a;
      if (search.check(si, ti, y.j, &d, &a) != kReasonOk) continue;
      dsum += d;
      isum += a;
      set.push_back(uint32_t(ti));
    }
    if (set.size() <= local.n) continue;
    const double score =
        0.5 * dsum / (set.size() * search.sight.max_distance) + 0.5 * isum / (set.size() * search.sight.max_incidence);
    local = {set.size(), score, si, y.j, set};  // most central yaw of the largest set here
  }
  return local;
}

}  // namespace

CoverResult set_cover(StandSearch& search, const SingleViews& single) {
  const size_t ns = search.poses.samples.size(), nt = search.targets.size();
  std::vector<char> remaining(nt, 0);
  for (size_t ti = 0; ti < nt; ++ti)
    for (size_t si = 0; si < ns; ++si)
      if (single.ok(si, ti)) {
        remaining[ti] = 1;
        break;
      }
  CoverResult out;
  out.sample_yaw.assign(ns, std::numeric_limits<double>::quiet_NaN());
  bool first_round = true;
  while (std::count(remaining.begin(), remaining.end(), 1) > 0) {
    Cand best;
    for (size_t si = 0; si < ns; ++si) {
      Cand local = best_at_sample(search, single, remaining, si, best.n);
      if (local.n == 0) continue;
      if (first_round) out.sample_yaw[si] = search.poses.yaw_of(local.j);
      if (local.n > best.n || (local.n == best.n && local.score < best.score)) best = std::move(local);
    }
    first_round = false;
    if (best.n == 0) break;  // cannot happen while singles are OK; guards the loop
    for (uint32_t ti : best.set) remaining[ti] = 0;
    out.covers.push_back({best.si, best.j, best.score, std::move(best.set)});
  }
  return out;
}

}  // namespace bimproj::planning
