// SPDX-License-Identifier: Apache-2.0
#include "zone.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

namespace bimprojd {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kDiscSegments = 16;  // the radius as a circumscribed 16-gon: it never shrinks a hint

bool parse_num(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return errno == 0 && end && *end == '\0' && std::isfinite(*v);
}

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  size_t b = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == c) {
      out.push_back(s.substr(b, i - b));
      b = i + 1;
    }
  return out;
}

}  // namespace

std::vector<double> grown_convex_hull(const std::vector<double>& xy, double margin) {
  std::vector<std::pair<double, double>> p;
  const double r = margin > 0 ? margin / std::cos(kPi / kDiscSegments) : 0;
  for (size_t i = 0; i + 1 < xy.size(); i += 2) {
    if (r <= 0) {
      p.emplace_back(xy[i], xy[i + 1]);
      continue;
    }
    for (int k = 0; k < kDiscSegments; ++k)
      p.emplace_back(xy[i] + r * std::cos(2 * kPi * k / kDiscSegments),
                     xy[i + 1] + r * std::sin(2 * kPi * k / kDiscSegments));
  }
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) {
    std::vector<double> out;
    for (const auto& [x, y] : p) out.insert(out.end(), {x, y});
    return out;
  }
  auto cross = [](const std::pair<double, double>& o, const std::pair<double, double>& a,
                  const std::pair<double, double>& b) {
    return (a.first - o.first) * (b.second - o.second) - (a.second - o.second) * (b.first - o.first);
  };
  // Andrew's monotone chain.
  std::vector<std::pair<double, double>> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  std::vector<double> out;
  for (const auto& [x, y] : h) out.insert(out.end(), {x, y});
  return out;
}

bool parse_align_hint(const std::vector<std::string>& args, AlignHint* out, std::string* why) {
  AlignHint h;
  bool radius_given = false;
  for (const std::string& a : args) {
    const size_t eq = a.find('=');
    const std::string key = a.substr(0, eq), val = eq == std::string::npos ? "" : a.substr(eq + 1);
    if (eq == std::string::npos || key.empty()) {
      *why = "align argument '" + a.substr(0, 64) + "' is not key=value";
      return false;
    }
    if (key == "near") {
      if (val.empty()) {
        *why = "align near= is empty: give a space (guid or name) or x,y[,yaw_deg]";
        return false;
      }
      h.set = true;
      h.near = val.substr(0, 256);
      const std::vector<std::string> f = split(val, ',');
      double v[3];
      bool numeric = (f.size() == 2 || f.size() == 3);
      for (size_t i = 0; numeric && i < f.size(); ++i) numeric = parse_num(f[i], &v[i]);
      if (numeric) {
        h.at_point = true;
        h.x = v[0], h.y = v[1];
        if (f.size() == 3) {
          h.has_yaw = true;
          h.yaw = v[2] * kPi / 180.0;
        }
      } else {
        if (val.find(',') != std::string::npos) {
          *why = "align near=" + val.substr(0, 64) + ": expected x,y[,yaw_deg] in metres / degrees, or a space";
          return false;
        }
        h.region = val;
      }
    } else if (key == "radius") {
      double r = 0;
      if (!parse_num(val, &r) || r < 0 || r > 1000) {
        *why = "align radius=" + val.substr(0, 32) + ": expected a length in [0, 1000] m";
        return false;
      }
      h.radius = r;
      radius_given = true;
    } else {
      *why = "align argument '" + key.substr(0, 32) + "' is unknown (near=, radius=)";
      return false;
    }
  }
  if (radius_given && !h.set) {
    *why = "align radius= needs near=";
    return false;
  }
  *out = h;
  return true;
}

bool build_align_zone(bool use_plan, const bimproj::plan_t* plan, const AlignHint& hint, double yaw_tolerance,
                      bool have_robot, const double T_map_base[16], AlignZone* out, std::string* why) {
  AlignZone z;
  char b[160];
  if (use_plan && plan && plan->num_zone > 0) {
    for (const auto& r : plan->zone) {
      AlignZone::Region g;
      g.floor_z = r.floor_z;
      for (const auto& v : r.xy) g.xy.insert(g.xy.end(), {v[0], v[1]});
      z.work.push_back(std::move(g));
    }
    std::snprintf(b, sizeof b, "plan zone (%d region%s, margin %.1f m)", plan->num_zone, plan->num_zone == 1 ? "" : "s",
                  plan->zone_margin);
    z.text = b;
  }
  if (hint.set) {
    AlignZone::Region g;
    if (hint.at_point) {
      g.any_floor = true;
      g.xy = grown_convex_hull({hint.x, hint.y}, std::max(hint.radius, 0.05));
    } else {
      const bimproj::zone_region_t* found = nullptr;
      if (plan)
        for (const auto& r : plan->zone)
          if (r.guid == hint.region || r.name == hint.region) {
            if (found && found->guid != r.guid) {
              *why = "align near=" + hint.region.substr(0, 64) + " names more than one space of the plan; use its guid";
              return false;
            }
            found = &r;
          }
      if (!found) {
        *why = "align near=" + hint.region.substr(0, 64) +
               ": no space or storey of that guid or name in the plan's work zone" +
               (plan ? "" : " (no plan received)");
        return false;
      }
      g.floor_z = found->floor_z;
      std::vector<double> xy;
      for (const auto& v : found->xy) xy.insert(xy.end(), {v[0], v[1]});
      g.xy = grown_convex_hull(xy, hint.radius);
    }
    z.hint.push_back(std::move(g));
    if (hint.has_yaw) {
      z.has_yaw = true;
      z.yaw = hint.yaw;
      z.yaw_tolerance = yaw_tolerance;
    }
    std::snprintf(b, sizeof b, "hint near %s radius %.1f m", hint.near.substr(0, 64).c_str(), hint.radius);
    z.text += (z.text.empty() ? "" : " + ") + std::string(b);
  }
  if (z.active()) {
    if (!have_robot) {
      *why = "the work zone needs the robot's position: no odometry yet";
      return false;
    }
    z.has_robot = true;
    z.robot_map[0] = T_map_base[3], z.robot_map[1] = T_map_base[7], z.robot_map[2] = T_map_base[11];
    z.robot_yaw_map = std::atan2(T_map_base[4], T_map_base[0]);
  }
  *out = std::move(z);
  return true;
}

}  // namespace bimprojd
