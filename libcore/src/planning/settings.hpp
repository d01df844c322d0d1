// SPDX-License-Identifier: Apache-2.0
// Settings of the planning stages (DESIGN.md §3.2–3.4), with their defaults. The C API
// reaches the scalar ones by name (table in settings.cpp), so the ABI can grow.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"
#include "perception/settings_table.hpp"

namespace bimproj::planning {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// Base-object search and layout geometry (paper §3.1.1, eq. 2).
struct ContactSettings {
  double contact_tolerance = 0.003;    ///< object-to-base gap still counted as contact [m]
  double coplanar_angle = 1.0 * kDeg;  ///< triangles within this normal angle form one face [rad]
  double coplanar_distance = 0.002;    ///< ... and within this plane offset [m]
  double min_contact_area = 1e-6;      ///< least overlap of object projection and face for a base [m^2]
  double mark_offset = 0.03;           ///< gap between outline and label / id anchors [m]
};

/// Navigation-goal search (paper §3.1.2).
struct GoalSettings {
  double region_margin = 2.0;    ///< footprint bounding boxes grow by this [m]
  double grid_resolution = 0.5;  ///< sample spacing [m] (paper: 0.5 m)
  double yaw_step = 5.0 * kDeg;  ///< yaw candidates every this [rad]
  double max_samples = 100000;   ///< refuse grids larger than this
  double floor_z =
      std::numeric_limits<double>::quiet_NaN();  ///< floor height, bim [m]; NaN = find it under the targets
  double robot_clearance = 0.05;                 ///< robot body starts this far above the floor [m]
  double robot_height = 0.6;                     ///< top of the robot body above the floor [m]
  double max_distance = 5.0;                     ///< farthest allowed projector-to-target distance [m]
  double max_incidence = 60.0 * kDeg;            ///< largest angle between surface normal and view ray [rad]
  /// The same for bases facing up (within 10° of +z: slab tops, floor coverings) [rad]; NaN =
  /// max_incidence. A projector 0.5 m above the floor it stands on sees any floor line grazing.
  double max_incidence_floor = std::numeric_limits<double>::quiet_NaN();
  /// Body pitch range of the stand pose [rad] (about base y, positive = nose down; a legged
  /// base pitches ~±20° standing) and the largest step between candidates. 0, 0 = level only.
  double pitch_min = 0.0, pitch_max = 0.0;
  double pitch_step = 5.0 * kDeg;
  double los_end_margin = 0.02;  ///< line of sight stops this short of the surface [m]
  double los_points = 16;        ///< outline points tested for line of sight per base
  /// How far from the goal the robot may stop and still count as arrived (the daemon's nav
  /// tolerances): an outline is in view only if it stays inside the projector's frame when the
  /// stand is off by this much in position [m] and in heading and pitch [rad]. 0, 0 = the exact
  /// goal pose only (the paper's test; a real stop then clips objects planned at the border).
  double stop_position_tolerance = 0.10;
  double stop_yaw_tolerance = 0.05;
  double start_x = std::numeric_limits<double>::quiet_NaN();  ///< robot start, bim [m]; NaN = none
  double start_y = std::numeric_limits<double>::quiet_NaN();

  /// Robot footprint, convex, counter-clockwise, base frame xy [m] (Go1-like 0.7 x 0.4).
  std::vector<Eigen::Vector2d> footprint{{0.35, 0.2}, {-0.35, 0.2}, {-0.35, -0.2}, {0.35, -0.2}};
  /// Projector in the base frame; the base frame sits on the floor under the robot centre,
  /// x forward, z up. Default: 0.15 m ahead, 0.55 m up, looking forward pitched up 15°.
  Eigen::Isometry3d T_base_projector = default_T_base_projector();
  /// Pinhole field of view as bounds of x/z and y/z in the projector frame (OpenCV axes).
  double tan_x_min = -std::tan(0.6), tan_x_max = std::tan(0.6);
  double tan_y_min = -std::tan(0.45), tan_y_max = std::tan(0.45);

  static Eigen::Isometry3d default_T_base_projector() {
    const double p = 15.0 * kDeg;
    Eigen::Matrix3d R;
    R.col(0) = Eigen::Vector3d(0, -1, 0);                     // image x = robot right
    R.col(2) = Eigen::Vector3d(std::cos(p), 0, std::sin(p));  // optical axis
    R.col(1) = R.col(2).cross(R.col(0));                      // image y = down
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = Eigen::Vector3d(0.15, 0.0, 0.55);
    return T;
  }
};

struct PlanningSettings {
  ContactSettings contact;
  GoalSettings goals;
};

/// Names of the scalar settings, in a fixed order (for listing).
const std::vector<std::string>& setting_names();
/// Name, type, default, range, unit and doc of every scalar setting (bimproj_settings_describe).
const std::vector<SettingInfo>& describe_settings();
/// Set / get a scalar setting by name. Unknown name: NOT_FOUND; NaN where not allowed:
/// NOT_FINITE; outside its range: OUT_OF_RANGE. A failed set changes nothing.
Error set_setting(PlanningSettings* s, const std::string& name, double value);
Error get_setting(const PlanningSettings& s, const std::string& name, double* value);

/// Footprint must be >= 3 finite points, convex, non-zero area; stored counter-clockwise.
Error set_footprint(GoalSettings* s, const std::vector<Eigen::Vector2d>& xy);
/// Field of view from full horizontal / vertical angles (symmetric) [rad].
Error set_fov(GoalSettings* s, double hfov, double vfov);
/// Field of view from pinhole intrinsics [px]: the image [0,w] x [0,h].
Error set_intrinsics(GoalSettings* s, double fx, double fy, double cx, double cy, double width, double height);

}  // namespace bimproj::planning
