// SPDX-License-Identifier: Apache-2.0
// Exploration while MAPPING with too little coverage (issue 12 item 2, DESIGN.md §4.3): turn
// in place first, then short moves into free space the LiDAR saw, bounded by explore.* limits,
// stopping once the coverage rule holds (an attempt is possible) or on COMMAND stop. The daemon
// sends each goal as NAV_GOAL like any other motion; the state stays MAPPING, so the projector
// gate stays dark throughout. This unit only decides where to go (no I/O, no clock of its own).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bimprojd {

struct ExploreLimits {
  bool enable = false;   ///< explore.enable: moving unasked is a deployment decision
  double wait_s = 10.0;  ///< coverage lacking this long in MAPPING before the first goal [s]
  double turn_step_rad = 3.14159265358979323846 / 2;  ///< each turn in place [rad] (explore.turn_step_deg 90)
  double max_turn_rad = 2 * 3.14159265358979323846;   ///< total turning before moves [rad] (explore.max_turn_deg 360)
  double step_m = 1.0;                                ///< each move [m]
  double max_radius_m = 3.0;                          ///< no goal farther than this from where exploring began [m]
  int64_t max_moves = 6;                              ///< moves before giving up
  double clearance_m = 0.5;                           ///< free space needed beyond a move's end and to its sides [m]
  double goal_timeout_s = 30.0;                       ///< a goal not reached in this long is given up [s]
  double arrive_m = 0.15, arrive_rad = 0.15;          ///< a goal is reached within these, standing still
};

class Explorer {
 public:
  static constexpr int kBins = 72;  ///< azimuth bins of the free-space view (5 deg)
  /// Centre azimuth of bin b, map frame [rad]: bin 0 starts at -pi.
  static double bin_azimuth(int b) { return -3.14159265358979323846 + (b + 0.5) * 2 * 3.14159265358979323846 / kBins; }
  /// The body's half width in bins either side of a heading, for a move of lim.step_m (at least 1).
  static int body_half_bins(const ExploreLimits& lim);

  struct Goal {
    std::string id;                ///< "explore-1", ...
    double x = 0, y = 0, yaw = 0;  ///< map frame [m, rad]
    bool turn = false;             ///< a turn in place (else a move)
  };

  explicit Explorer(const ExploreLimits& limits) : lim_(limits) {}

  /// Forget everything: a new local map, an accepted alignment, a reset.
  void reset();
  /// COMMAND stop: no more goals until rearm() (an `align` or `reset` command).
  void stop() {
    stopped_ = true;
    active_ = false;
  }
  void rearm() { stopped_ = false; }
  bool stopped() const { return stopped_; }
  /// A goal is out (the daemon cancels it when exploring ends).
  bool active() const { return active_; }
  const Goal& goal() const { return goal_; }
  bool done() const { return done_; }
  int turns() const { return turns_; }
  int moves() const { return moves_; }

  /// The free space of the newest sweep: points in the lidar frame, `T_map_lidar` and the
  /// robot's `T_map_base` at its time (the base on the floor). Per azimuth, free out to the
  /// farthest floor return, cut at the nearest return at body height (0.15-1.5 m above the
  /// floor); an azimuth where no floor was seen is unknown, never free.
  void set_scan(const float* pts_lidar, size_t n, const double T_map_lidar[16], const double T_map_base[16]);
  /// Seen free distance per azimuth bin [m] (0 = unknown), around the robot at the newest sweep.
  const std::array<double, kBins>& free_range() const { return range_; }
  /// Where the newest sweep's free space was seen from (map [m]); false before any sweep.
  bool scan_at(double* x, double* y) const {
    *x = scan_x_, *y = scan_y_;
    return have_scan_;
  }

  /// One decision at message time `now_us` with the robot at `T_map_base`: true and `*out` when
  /// a new goal is due; `*note` (may be null) says why exploring ended when it ends.
  bool step(int64_t now_us, const double T_map_base[16], bool stationary, Goal* out, std::string* note);

 private:
  ExploreLimits lim_;
  bool started_ = false, active_ = false, stopped_ = false, done_ = false;
  double start_x_ = 0, start_y_ = 0;
  int turns_ = 0, moves_ = 0, next_id_ = 1;
  double turned_ = 0;
  int64_t goal_since_us_ = 0;
  Goal goal_;
  std::array<double, kBins> range_{};
  bool have_scan_ = false;
  double scan_x_ = 0, scan_y_ = 0;
  std::vector<std::array<double, 2>> visited_;
};

}  // namespace bimprojd
