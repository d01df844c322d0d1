// SPDX-License-Identifier: Apache-2.0
#include "coverage.hpp"

#include <cmath>
#include <cstdio>

namespace bimprojd {

namespace {
constexpr double kDeg = 180.0 / 3.14159265358979323846;
}

bimproj::coverage_t coverage_to_wire(const Coverage& c, const Config& cfg, int64_t utime) {
  bimproj::coverage_t w{};
  // The wanted side is the config's, known before any check, so STATUS names the rule from the start.
  w.walls_wanted = static_cast<int32_t>(cfg.align_auto_min_walls);
  w.min_wall_area_m2 = cfg.align_auto_min_wall_area_m2;
  w.max_angle_wanted_deg = kCoverageMinPairAngle * kDeg;
  w.wall_fill_wanted = cfg.align_min_wall_fill;
  if (utime <= 0) {
    w.missing = "not checked yet";
    return w;
  }
  w.utime = utime;
  w.ready = c.ready ? 1 : 0;
  w.missing = c.why.substr(0, 300);
  w.walls = c.walls;
  w.wall_area_m2 = c.wall_area;
  w.max_angle_deg = c.max_angle * kDeg;
  w.floor = c.floor ? 1 : 0;
  w.wall_fill = c.wall_fill;
  w.map_points = c.map_points;
  return w;
}

std::string coverage_summary(const Coverage& c, const Config& cfg) {
  char fill[48];
  if (cfg.align_min_wall_fill > 0)
    std::snprintf(fill, sizeof fill, "%.0f%%/%.0f%%", 100 * c.wall_fill, 100 * cfg.align_min_wall_fill);
  else std::snprintf(fill, sizeof fill, "%.0f%%/off", 100 * c.wall_fill);
  char b[256];
  std::snprintf(b, sizeof b, "walls %d/%lld (>= %.1f m^2 each, %.1f m^2), widest pair %.0f/%.0f deg, floor %s, fill %s",
                c.walls, (long long)cfg.align_auto_min_walls, cfg.align_auto_min_wall_area_m2, c.wall_area,
                c.max_angle * kDeg, kCoverageMinPairAngle * kDeg, c.floor ? "yes" : "no", fill);
  return c.why.empty() ? std::string(b) : std::string(b) + ": " + c.why;
}

}  // namespace bimprojd
