// SPDX-License-Identifier: Apache-2.0
// Range checks of decoded messages (after wire_check.hpp made decoding safe).
// Each returns false with a one-line reason and leaves its outputs untouched.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace bimproj {
class lidar_scan_t;
class odometry_t;
class site_map_t;
class plan_t;
}  // namespace bimproj

namespace bimprojd {

/// Ids that end up in files and logs (site_id, plan_id, goal ids): 1..128 characters of
/// [A-Za-z0-9._:+=/-].
bool valid_id(const std::string& s);

/// Finite numbers, frames "map" -> "base", quaternion norm within 1% of 1 (renormalised).
bool odometry_pose(const bimproj::odometry_t& m, double T_map_base[16], std::string* why);

/// Keeps the finite points (and their time offsets); refuses a scan with none left or
/// with negative time offsets. `dropped` = points removed.
bool finite_scan_points(const bimproj::lidar_scan_t& m, std::vector<float>* points_lidar,
                        std::vector<int32_t>* time_offset_us, size_t* dropped, std::string* why);

/// Builds a libcore site map (which checks planarity, rings, mesh indices) from the
/// message. On success *out is a new handle (free with bimproj_site_map_free).
bool build_site_map(const bimproj::site_map_t& m, bimproj_site_map** out, std::string* why);

/// Finite goals with unique valid ids, items with consistent outlines.
bool validate_plan(const bimproj::plan_t& m, std::string* why);

}  // namespace bimprojd
