// SPDX-License-Identifier: Apache-2.0
// A spinning multi-beam LiDAR (Ouster OS1 family) ray-cast against a TriangleBvh.
//
// Sensor frame (as Ouster's "lidar" frame, simplified): x forward, y left, z up, origin at the
// optical centre. Column c of a sweep fires at azimuth -2*pi*c/columns (the head spins clockwise
// seen from above, like an OS1) and at time c / (columns * rate_hz) after the sweep start; all
// beams of a column fire together. Points are reported in the sensor frame *at their own firing
// time*: motion during the sweep is in the data, undone only with the per-point time offsets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "sim/bvh.hpp"

namespace bimproj::sim {

struct LidarProfile {
  std::string name = "os1-32";
  std::vector<double> elevation_rad;  ///< beam elevations, beam 0 = lowest [rad]
  int columns = 1024;                 ///< firings per revolution
  double rate_hz = 10.0;              ///< revolutions per second [Hz]
  double range_min = 0.3;             ///< closer returns are not reported [m]
  double range_max = 120.0;           ///< farther surfaces give no return [m]
  double range_noise_sigma = 0.015;   ///< Gaussian range noise, 1 sigma [m]
  double dropout = 0.0;               ///< probability that a valid return is lost [0, 1]
};

/// The built-in OS1 table (mirrored in config/lidar/*.yaml): "os1-32", "os1-64", "os1-128";
/// 45 degrees vertical FOV with uniformly spaced beams, 1024 x 10 Hz mode.
Error lidar_builtin_profile(const std::string& name, LidarProfile* out);

/// Checks a profile (beams sorted and within +-90 deg, columns/rate valid, ranges and noise sane).
Error lidar_validate(const LidarProfile& p);

struct LidarScan {
  std::vector<float> points;            ///< xyz, sensor frame at firing time [m]
  std::vector<int16_t> ring;            ///< beam index
  std::vector<int32_t> time_offset_us;  ///< firing time minus sweep start [us]
  std::vector<float> range;             ///< measured range (with noise) [m]
  std::vector<float> intensity;         ///< |cos(incidence)| * 100, a reflectivity stand-in
  std::vector<uint32_t> element;        ///< truth: element index hit (kNoElement if none)
  size_t size() const { return ring.size(); }
};

/// One sweep. The sensor moves from T_world_lidar_start (sweep start) to T_world_lidar_end
/// (one period later) at constant velocity (linear translation, slerp rotation). Deterministic
/// for a seed. Returns only valid returns (in range, not dropped), in column-major firing order.
Error lidar_scan(const TriangleBvh& bvh, const LidarProfile& p, const Eigen::Isometry3d& T_world_lidar_start,
                 const Eigen::Isometry3d& T_world_lidar_end, uint64_t seed, LidarScan* out);

/// Unit ray directions of one sweep in the sensor frame, column-major (column * beams + beam).
void lidar_directions(const LidarProfile& p, std::vector<Eigen::Vector3d>* dirs);

/// Pose interpolation used during a sweep: s = 0 -> A, s = 1 -> B.
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double s);

}  // namespace bimproj::sim
