// SPDX-License-Identifier: Apache-2.0
// The Localizer on libbimproj's perception C API (DESIGN.md §4.1-4.3): sweeps and odometry
// into a bimproj_local_map, plane segmentation into a bimproj_plane_set, and alignment of
// those planes against the site map received on SITE_MAP with a bimproj_alignment.
//
// Sweeps wait (bounded) until odometry covers their last point, because a LiDAR driver
// publishes a sweep when it ends and the odometry of that interval may still be on the
// way. An odometry jump (faster than map.max_*_speed) restarts the map from the new pose:
// the points before it were placed in a frame the robot has left, and aligning them would
// claim a T_bim_map for neither.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "config.hpp"
#include "localizer.hpp"

namespace bimprojd {

/// Counters of what the localizer did with its inputs (for logs and tests).
struct LocalizerStats {
  int64_t sweeps_added = 0;     ///< placed in the map
  int64_t sweeps_unplaced = 0;  ///< dropped: no odometry covered them, or libcore refused them
  int64_t odometry_jumps = 0;   ///< each restarted the map
  int64_t map_restarts = 0;
  int64_t segmentations = 0;
};

class PerceptionLocalizer final : public Localizer {
 public:
  /// Applies the map.*, planes.*, align.* and robot.T_base_lidar settings of `config`.
  /// Throws std::runtime_error when libcore refuses one (config.cpp keeps them in range).
  explicit PerceptionLocalizer(const Config& config);
  ~PerceptionLocalizer() override;
  PerceptionLocalizer(const PerceptionLocalizer&) = delete;
  PerceptionLocalizer& operator=(const PerceptionLocalizer&) = delete;

  const char* name() const override { return "libbimproj"; }
  void set_site_map(const bimproj_site_map* site_map) override {
    site_ = site_map;
    reloc_site_ = nullptr;  // the re-localisation index is rebuilt on first use
  }
  std::string add_odometry(int64_t utime, const double T_map_base[16]) override;
  std::string add_scan(int64_t utime, const float* points_lidar, size_t n, const int32_t* time_offset_us) override;
  Coverage coverage() override;
  void set_zone(const AlignZone& zone) override;
  AlignmentResult align() override;
  RelocResult relocalize(const StaticScan& scan, const double T_bim_map_prior[16]) override;
  void reset() override;

  const LocalizerStats& stats() const { return stats_; }
  size_t map_points() const;
  size_t pending_sweeps() const { return pending_.size(); }

  static constexpr size_t kMaxPending = 8;              ///< sweeps waiting for odometry
  static constexpr int64_t kMaxPendingAgeUs = 1000000;  ///< ... at most this behind the newest sweep

 private:
  struct Sweep {
    int64_t utime = 0, end_utime = 0;
    std::vector<float> points;
    std::vector<float> time_s;  // empty = all points at utime
  };
  std::string place(Sweep* s);
  std::string flush();
  bool segment(std::string* why);  // refresh planes_ for the current map
  static std::vector<MapPlane> read_planes(const bimproj_plane_set* set);
  void static_scan_planes(const std::vector<float>& pts_base, RelocResult* r);

  Config cfg_;
  bimproj_local_map* map_ = nullptr;
  bimproj_plane_set* planes_ = nullptr;
  bimproj_alignment* aligner_ = nullptr;
  bimproj_relocalizer* reloc_ = nullptr;
  bimproj_plane_set* scan_planes_ = nullptr;  // planes of the static scan, for the Table-1 report
  const bimproj_site_map* site_ = nullptr;
  const bimproj_site_map* reloc_site_ = nullptr;  // site map reloc_'s index was built from
  std::deque<Sweep> pending_;
  bool have_odom_ = false;
  int64_t odom_utime_ = 0;
  uint64_t map_version_ = 0, planes_version_ = ~uint64_t(0);
  double segment_s_ = 0;
  bool zone_ok_ = true;     // the last set_zone reached the aligner whole ...
  std::string zone_error_;  // ... else why not (align() then fails)
  LocalizerStats stats_;
};

}  // namespace bimprojd
