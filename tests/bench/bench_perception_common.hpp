// SPDX-License-Identifier: Apache-2.0
// Synthetic building for the perception benchmarks: a grid of rooms (each with a door),
// 6 surfaces per room, walls 0.2 m thick, fixed seeds.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

#include "../unit/perception_synth.hpp"

namespace benchsynth {

inline void building(bimproj::SiteMap* site, int nx, int ny) {
  // Irregular room sizes, so no block of rooms repeats elsewhere (a regular grid of equal
  // rooms is genuinely ambiguous for any plane-based alignment).
  auto len = [](int i) { return 5.0 + 0.13 * ((7 * i * i + 3 * i) % 11); };
  auto wid = [](int j) { return 4.2 + 0.17 * ((5 * j * j + 2 * j) % 7); };
  double x = 2000.0;
  for (int i = 0; i < nx; ++i) {
    double y = 3000.0;
    for (int j = 0; j < ny; ++j) {
      synth::RoomSpec r;
      r.origin = {x, y};
      r.yaw = 0.0;
      r.length = len(i);
      r.width = wid(j);
      r.height = 2.8;
      r.prefix = "r" + std::to_string(i) + "_" + std::to_string(j);
      r.holes = {{0, {0.6 + 0.35 * ((i + 2 * j) % 9), 0.9, 0.0, 2.1}}};
      if ((i + j) % 2 == 0) r.holes.push_back({1, {0.8 + 0.3 * (j % 5), 1.2, 0.9, 1.1}});
      synth::add_room(site, r);
      y += wid(j) + 0.2;
    }
    x += len(i) + 0.2;
  }
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace benchsynth
