// SPDX-License-Identifier: Apache-2.0
// The robot's odometry as the daemon holds it: the newest accepted T_map_base with its message
// and receive times, the body's speeds, and the last seconds of poses for deskewing the static
// scan. Messages arrive decoded and checked (validate.hpp); this is where they are applied.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

#include <bimproj/odometry_t.hpp>

namespace bimprojd {

class OdometryTrack {
 public:
  using Sample = std::pair<int64_t, std::array<double, 16>>;  // utime [us], T_map_base

  /// Odometry kept for deskewing static-scan sweeps [us]: longer than reloc.sweeps sweeps take.
  static constexpr int64_t kDefaultHistoryUs = 3'000'000;

  explicit OdometryTrack(int64_t history_us = kDefaultHistoryUs);

  /// Applies a checked message whose pose is T (odometry_pose) received at rx_mono_us
  /// (CLOCK_MONOTONIC). A utime not after the newest one is refused (false, *why) and
  /// nothing changes: a replayed or reordered message must not move the pose back.
  bool take(const bimproj::odometry_t& m, const double T[16], int64_t rx_mono_us, std::string* why);

  bool have() const { return have_; }
  int64_t utime() const { return utime_; }            ///< message time of the newest pose [us]
  int64_t rx_mono_us() const { return rx_mono_us_; }  ///< when it arrived [us, monotonic]
  const double* T_map_base() const { return T_map_base_; }
  double linear_speed() const { return v_lin_; }   ///< |linear_velocity| of the newest message [m/s]
  double angular_speed() const { return v_ang_; }  ///< |angular_velocity| [rad/s]
  /// Both speeds within the bounds: the body stands (arrival, static scan).
  bool stationary(double max_linear_mps, double max_angular_rps) const {
    return v_lin_ <= max_linear_mps && v_ang_ <= max_angular_rps;
  }
  /// The poses of the last history_us, oldest first (at least the newest two).
  const std::deque<Sample>& history() const { return hist_; }

 private:
  int64_t history_us_;
  bool have_ = false;
  int64_t utime_ = 0, rx_mono_us_ = 0;
  double T_map_base_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double v_lin_ = 0, v_ang_ = 0;
  std::deque<Sample> hist_;
};

}  // namespace bimprojd
