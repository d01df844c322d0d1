// SPDX-License-Identifier: Apache-2.0
// The local map (partial SLAM, DESIGN.md §4.1, paper §3.2.1): LiDAR sweeps placed in the
// map frame with odometry, deskewed, voxel-filtered, bounded in memory, optionally
// refined scan-to-map with point-to-plane ICP.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"
#include "perception/settings_table.hpp"
#include "perception/voxel_hash.hpp"

namespace bimproj {

/// Settings of the local map; names in settings() are the C API names.
struct LocalMapSettings {
  double voxel_size = 0.05;               ///< voxel edge [m]; one averaged point per voxel
  double max_points = 2000000;            ///< memory cap [voxels]; oldest (then furthest) dropped beyond it
  double keep_radius = 30.0;              ///< voxels farther than this from the robot are dropped [m]; 0 = keep all
  double min_range = 0.3;                 ///< closer returns are the robot itself [m]
  double max_range = 80.0;                ///< farther returns are dropped [m]
  double max_linear_speed = 3.0;          ///< odometry faster than this between two poses is a jump [m/s]
  double max_angular_speed = 3.0;         ///< likewise for rotation [rad/s]
  double max_pose_gap = 0.5;              ///< poses farther apart in time are not interpolated [s]
  double max_extrapolation = 0.02;        ///< scan time may exceed the newest pose by this much [s]
  double max_time_offset = 1.0;           ///< |per-point time offset| limit [s]
  double max_voxel_samples = 20;          ///< a voxel's mean stops updating after this many points
  double icp_enable = 0;                  ///< 1 = refine each scan scan-to-map (point-to-plane ICP)
  double icp_max_iterations = 15;         ///< ICP iterations per scan
  double icp_max_correspondence = 0.3;    ///< ICP correspondence gate [m]
  double icp_min_map_points = 2000;       ///< ICP runs only once the map has this many voxels
  double icp_max_correction = 0.5;        ///< a per-scan correction larger than this is refused [m]
  double icp_max_correction_angle = 0.1;  ///< likewise for rotation [rad]

  std::vector<SettingEntry> table();
};

struct LocalMapStats {
  uint64_t scans_added = 0;
  uint64_t scans_rejected = 0;         ///< empty, all-invalid, or without odometry
  uint64_t points_in = 0;              ///< points offered in accepted and rejected scans
  uint64_t points_non_finite = 0;      ///< NaN/Inf points (or times) dropped
  uint64_t points_out_of_range = 0;    ///< closer than min_range or farther than max_range
  uint64_t points_dropped_cap = 0;     ///< voxels removed by the memory cap
  uint64_t points_dropped_radius = 0;  ///< voxels removed for being outside keep_radius
  uint64_t odometry_accepted = 0;
  uint64_t odometry_rejected = 0;  ///< jumps, time going backwards, non-rigid poses
  uint64_t icp_applied = 0;
  uint64_t icp_refused = 0;
  double last_icp_rmse = 0.0;  ///< [m]
};

struct StampedPose {
  int64_t utime;
  Eigen::Isometry3d T_map_base;
};

class LocalMap {
 public:
  LocalMapSettings settings;

  void set_T_base_lidar(const Eigen::Isometry3d& T) { T_base_lidar_ = T; }
  const Eigen::Isometry3d& T_base_lidar() const { return T_base_lidar_; }

  /// Adds an odometry pose. A pose implying speed above the limits, or not newer than the
  /// previous one, is rejected (BIMPROJ_E_OUT_OF_RANGE) and does not enter the buffer.
  Error add_odometry(int64_t utime, const Eigen::Isometry3d& T_map_base);

  /// Adds one sweep. `points_lidar` is 3n floats; `time_offsets` (n floats [s] relative to
  /// `utime`, or null) enables deskewing. Fails without changing the map when the scan is
  /// empty, has no valid point, or no odometry covers its time.
  Error add_scan(int64_t utime, const float* points_lidar, size_t n, const float* time_offsets);

  void clear();
  void count_rejected_odometry() { ++stats_.odometry_rejected; }

  size_t size() const { return pos_.size() / 3; }
  const std::vector<float>& points() const { return pos_; }      ///< xyz map [m]
  const std::vector<float>& view_dirs() const { return view_; }  ///< summed unit vectors point->sensor
  const LocalMapStats& stats() const { return stats_; }
  /// Correction the ICP applied on top of odometry: T_map_base = correction * T_odom_base.
  const Eigen::Isometry3d& correction() const { return T_corr_; }
  bool has_pose() const { return !poses_.empty(); }
  /// Latest robot pose in the map frame (corrected); valid when has_pose().
  Eigen::Isometry3d latest_T_map_base() const { return T_corr_ * poses_.back().T_map_base; }

 private:
  bool pose_at(int64_t utime, Eigen::Isometry3d* T) const;
  void insert_point(const Eigen::Vector3f& p, const Eigen::Vector3f& sensor);
  void prune(const Eigen::Vector3d& robot);
  bool icp_refine(const std::vector<Eigen::Vector3f>& pts, const std::vector<Eigen::Vector3f>& sensors,
                  Eigen::Isometry3d* delta);
  void rebuild_hash();

  Eigen::Isometry3d T_base_lidar_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_corr_ = Eigen::Isometry3d::Identity();
  std::deque<StampedPose> poses_;
  VoxelHash hash_;
  std::vector<float> pos_, view_;
  std::vector<uint32_t> count_;
  std::vector<uint64_t> last_seen_;
  std::vector<uint64_t> keys_;
  uint64_t scan_index_ = 0;
  LocalMapStats stats_;
};

}  // namespace bimproj
