// SPDX-License-Identifier: Apache-2.0
#include "odometry_track.hpp"

#include <algorithm>
#include <cmath>

namespace bimprojd {

OdometryTrack::OdometryTrack(int64_t history_us) : history_us_(history_us) {}

bool OdometryTrack::take(const bimproj::odometry_t& m, const double T[16], int64_t rx_mono_us, std::string* why) {
  if (have_ && m.utime <= utime_) {
    *why = "utime not increasing";
    return false;
  }
  have_ = true;
  utime_ = m.utime;
  rx_mono_us_ = rx_mono_us;
  std::copy(T, T + 16, T_map_base_);
  // A legged body sways while it stands: the static scan's points are deskewed with these.
  hist_.emplace_back();
  hist_.back().first = m.utime;
  std::copy(T, T + 16, hist_.back().second.begin());
  while (hist_.size() > 2 && hist_.front().first < m.utime - history_us_) hist_.pop_front();
  const auto norm = [](const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
  v_lin_ = norm(m.linear_velocity);
  v_ang_ = norm(m.angular_velocity);
  return true;
}

}  // namespace bimprojd
