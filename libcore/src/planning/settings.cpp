// SPDX-License-Identifier: Apache-2.0
#include "planning/settings.hpp"

#include <algorithm>
#include <functional>

namespace bimproj::planning {

namespace {

struct Entry {
  const char* name;
  double lo, hi;   // allowed closed range
  bool allow_nan;  // NaN means "automatic / unset"
  std::function<double&(PlanningSettings&)> ref;
  const char* unit;
  const char* doc;
  bool integer = false;  // a count: a whole number (los_points = 16.5 is refused)
};

const std::vector<Entry>& table() {
  static const std::vector<Entry> t = {
      {"contact_tolerance", 0.0, 1.0, false, [](PlanningSettings& s) -> double& { return s.contact.contact_tolerance; },
       "m", "object-to-base gap still counted as contact"},
      {"coplanar_angle", 0.0, 0.5, false, [](PlanningSettings& s) -> double& { return s.contact.coplanar_angle; },
       "rad", "triangles within this normal angle form one face"},
      {"coplanar_distance", 0.0, 1.0, false, [](PlanningSettings& s) -> double& { return s.contact.coplanar_distance; },
       "m", "... and within this plane offset"},
      {"min_contact_area", 0.0, 1e6, false, [](PlanningSettings& s) -> double& { return s.contact.min_contact_area; },
       "m^2", "least overlap of object projection and face for a base"},
      {"mark_offset", 0.0, 10.0, false, [](PlanningSettings& s) -> double& { return s.contact.mark_offset; }, "m",
       "gap between outline and label / id anchors"},
      {"region_margin", 0.0, 100.0, false, [](PlanningSettings& s) -> double& { return s.goals.region_margin; }, "m",
       "footprint bounding boxes grow by this (feasible region)"},
      {"grid_resolution", 0.01, 100.0, false, [](PlanningSettings& s) -> double& { return s.goals.grid_resolution; },
       "m", "sample spacing on the floor (paper: 0.5 m)"},
      {"yaw_step", 0.1 * kDeg, 90.0 * kDeg, false, [](PlanningSettings& s) -> double& { return s.goals.yaw_step; },
       "rad", "yaw candidates every this"},
      {"max_samples", 1.0, 1e7, false, [](PlanningSettings& s) -> double& { return s.goals.max_samples; }, "",
       "refuse grids larger than this", true},
      {"floor_z", -1e9, 1e9, true, [](PlanningSettings& s) -> double& { return s.goals.floor_z; }, "m",
       "floor height, bim; NaN = found under the targets"},
      {"robot_clearance", 0.0, 10.0, false, [](PlanningSettings& s) -> double& { return s.goals.robot_clearance; }, "m",
       "robot body starts this far above the floor"},
      {"robot_height", 0.01, 10.0, false, [](PlanningSettings& s) -> double& { return s.goals.robot_height; }, "m",
       "top of the robot body above the floor"},
      {"max_distance", 0.01, 1e3, false, [](PlanningSettings& s) -> double& { return s.goals.max_distance; }, "m",
       "farthest allowed projector-to-target distance"},
      {"max_incidence", 0.01, 90.0 * kDeg, false, [](PlanningSettings& s) -> double& { return s.goals.max_incidence; },
       "rad", "largest angle between surface normal and view ray"},
      {"max_incidence_floor", 0.01, 90.0 * kDeg, true,
       [](PlanningSettings& s) -> double& { return s.goals.max_incidence_floor; }, "rad",
       "the same for bases facing up; NaN = max_incidence"},
      {"pitch_min", -60.0 * kDeg, 60.0 * kDeg, false, [](PlanningSettings& s) -> double& { return s.goals.pitch_min; },
       "rad", "lowest body pitch of the stand pose (positive = nose down)"},
      {"pitch_max", -60.0 * kDeg, 60.0 * kDeg, false, [](PlanningSettings& s) -> double& { return s.goals.pitch_max; },
       "rad", "highest body pitch of the stand pose"},
      {"pitch_step", 0.1 * kDeg, 60.0 * kDeg, false, [](PlanningSettings& s) -> double& { return s.goals.pitch_step; },
       "rad", "largest step between body pitch candidates"},
      {"los_end_margin", 0.0, 1.0, false, [](PlanningSettings& s) -> double& { return s.goals.los_end_margin; }, "m",
       "line of sight stops this short of the surface"},
      {"los_points", 1.0, 1e4, false, [](PlanningSettings& s) -> double& { return s.goals.los_points; }, "",
       "outline points tested for line of sight per base", true},
      {"stop_position_tolerance", 0.0, 1.0, false,
       [](PlanningSettings& s) -> double& { return s.goals.stop_position_tolerance; }, "m",
       "arrival error in position an outline must stay in view over"},
      {"stop_yaw_tolerance", 0.0, 10.0 * kDeg, false,
       [](PlanningSettings& s) -> double& { return s.goals.stop_yaw_tolerance; }, "rad",
       "arrival error in heading and pitch an outline must stay in view over"},
      {"start_x", -1e9, 1e9, true, [](PlanningSettings& s) -> double& { return s.goals.start_x; }, "m",
       "robot start x, bim; NaN = no start (set-cover order)"},
      {"start_y", -1e9, 1e9, true, [](PlanningSettings& s) -> double& { return s.goals.start_y; }, "m",
       "robot start y, bim; NaN = no start"},
  };
  return t;
}

const Entry* find(const std::string& name) {
  for (const auto& e : table())
    if (name == e.name) return &e;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& setting_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& e : table()) n.emplace_back(e.name);
    return n;
  }();
  return names;
}

const std::vector<SettingInfo>& describe_settings() {
  static const std::vector<SettingInfo> d = [] {
    PlanningSettings defaults;
    std::vector<SettingInfo> out;
    for (const auto& e : table())
      out.push_back({e.name, e.integer ? 1 : e.allow_nan ? 2 : 0, e.ref(defaults), e.lo, e.hi, e.unit, e.doc});
    return out;
  }();
  return d;
}

Error set_setting(PlanningSettings* s, const std::string& name, double value) {
  const Entry* e = find(name);
  if (!e) return make_error(BIMPROJ_E_NOT_FOUND, "unknown planning setting '" + name + "'");
  if (std::isnan(value)) {
    if (!e->allow_nan) return make_error(BIMPROJ_E_NOT_FINITE, "setting '" + name + "' must be a finite number");
  } else if (!std::isfinite(value)) {
    return make_error(BIMPROJ_E_NOT_FINITE, "setting '" + name + "' must not be infinite");
  } else if (value < e->lo || value > e->hi) {
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "setting '" + name + "' = " + std::to_string(value) + " outside [" +
                                                  std::to_string(e->lo) + ", " + std::to_string(e->hi) + "]");
  } else if (e->integer && value != std::floor(value)) {
    return make_error(BIMPROJ_E_OUT_OF_RANGE,
                      "setting '" + name + "' = " + std::to_string(value) + " must be a whole number");
  }
  PlanningSettings next = *s;
  e->ref(next) = value;
  if (!(next.goals.robot_clearance < next.goals.robot_height))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "robot_clearance must be below robot_height");
  *s = std::move(next);
  return Error::ok();
}

Error get_setting(const PlanningSettings& s, const std::string& name, double* value) {
  const Entry* e = find(name);
  if (!e) return make_error(BIMPROJ_E_NOT_FOUND, "unknown planning setting '" + name + "'");
  *value = e->ref(const_cast<PlanningSettings&>(s));
  return Error::ok();
}

Error set_footprint(GoalSettings* s, const std::vector<Eigen::Vector2d>& xy) {
  if (xy.size() < 3) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "footprint needs at least 3 points");
  for (const auto& p : xy)
    if (!p.allFinite()) return make_error(BIMPROJ_E_NOT_FINITE, "footprint point is NaN or infinite");
  double area = 0.0;
  for (size_t i = 0; i < xy.size(); ++i) {
    const auto& a = xy[i];
    const auto& b = xy[(i + 1) % xy.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  area *= 0.5;
  if (std::abs(area) < 1e-6) return make_error(BIMPROJ_E_GEOMETRY, "footprint has zero area");
  std::vector<Eigen::Vector2d> ccw = xy;
  if (area < 0) std::reverse(ccw.begin(), ccw.end());
  for (size_t i = 0; i < ccw.size(); ++i) {
    const Eigen::Vector2d a = ccw[i], b = ccw[(i + 1) % ccw.size()], c = ccw[(i + 2) % ccw.size()];
    const double cr = (b - a).x() * (c - b).y() - (b - a).y() * (c - b).x();
    if (cr < -1e-12) return make_error(BIMPROJ_E_GEOMETRY, "footprint must be convex");
  }
  s->footprint = std::move(ccw);
  return Error::ok();
}

Error set_fov(GoalSettings* s, double hfov, double vfov) {
  if (!std::isfinite(hfov) || !std::isfinite(vfov))
    return make_error(BIMPROJ_E_NOT_FINITE, "field of view is NaN or infinite");
  const double lo = 1.0 * kDeg, hi = 170.0 * kDeg;
  if (hfov < lo || hfov > hi || vfov < lo || vfov > hi)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "field of view angles must be within [1°, 170°]");
  s->tan_x_max = std::tan(0.5 * hfov);
  s->tan_x_min = -s->tan_x_max;
  s->tan_y_max = std::tan(0.5 * vfov);
  s->tan_y_min = -s->tan_y_max;
  return Error::ok();
}

Error set_intrinsics(GoalSettings* s, double fx, double fy, double cx, double cy, double width, double height) {
  for (double v : {fx, fy, cx, cy, width, height})
    if (!std::isfinite(v)) return make_error(BIMPROJ_E_NOT_FINITE, "intrinsics are NaN or infinite");
  if (fx <= 0 || fy <= 0 || width < 1 || height < 1)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "focal lengths must be > 0 and the image at least 1 x 1 px");
  if (cx <= 0 || cx >= width || cy <= 0 || cy >= height)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "principal point must lie inside the image");
  s->tan_x_min = -cx / fx;
  s->tan_x_max = (width - cx) / fx;
  s->tan_y_min = -cy / fy;
  s->tan_y_max = (height - cy) / fy;
  return Error::ok();
}

}  // namespace bimproj::planning
