// SPDX-License-Identifier: Apache-2.0
#include "explore.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pose_math.hpp"

namespace bimprojd {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

int Explorer::body_half_bins(const ExploreLimits& lim) {
  return std::max(1, static_cast<int>(std::ceil(std::atan2(lim.clearance_m, lim.step_m) / (2 * kPi / kBins))));
}

void Explorer::reset() {
  const bool stopped = stopped_;
  *this = Explorer(lim_);
  stopped_ = stopped;  // a stop holds until an operator rearms it, whatever the map does
}

void Explorer::set_scan(const float* pts, size_t n, const double T_map_lidar[16], const double T_map_base[16]) {
  // Free space is what the sweep saw: floor returns out to some distance with no return at body
  // height nearer. Per bin: the farthest floor return, cut at the nearest body-height return.
  std::array<double, kBins> obstacle, floor_seen;
  obstacle.fill(std::numeric_limits<double>::infinity());
  floor_seen.fill(0);
  const double bx = T_map_base[3], by = T_map_base[7], bz = T_map_base[11];
  for (size_t i = 0; i < n; ++i) {
    const double p[3] = {pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]};
    double q[3];
    for (int r = 0; r < 3; ++r)
      q[r] = T_map_lidar[4 * r] * p[0] + T_map_lidar[4 * r + 1] * p[1] + T_map_lidar[4 * r + 2] * p[2] +
             T_map_lidar[4 * r + 3];
    // The base stands on the floor: returns within 10 cm of its height are floor, 0.15-1.5 m
    // above it block the body; a ceiling or overhang above the body does not.
    const double h = q[2] - bz;
    const bool floor = std::fabs(h) <= 0.1, body = h >= 0.15 && h <= 1.5;
    if (!floor && !body) continue;
    const double dx = q[0] - bx, dy = q[1] - by, d = std::hypot(dx, dy);
    if (d < 0.05) continue;
    const int b = std::clamp(static_cast<int>((std::atan2(dy, dx) + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
    if (body) obstacle[b] = std::min(obstacle[b], d);
    else floor_seen[b] = std::max(floor_seen[b], d);
  }
  for (int b = 0; b < kBins; ++b) range_[b] = std::min(floor_seen[b], obstacle[b]);
  have_scan_ = true;
  scan_x_ = bx, scan_y_ = by;
}

bool Explorer::step(int64_t now_us, const double T[16], bool stationary, Goal* out, std::string* note) {
  if (stopped_ || done_ || !lim_.enable) return false;
  const double x = T[3], y = T[7], yaw = yaw_of(T);
  if (!started_) {
    started_ = true;
    start_x_ = x, start_y_ = y;
  }
  if (active_) {
    const bool arrived = std::hypot(x - goal_.x, y - goal_.y) <= lim_.arrive_m &&
                         std::fabs(wrap(yaw - goal_.yaw)) <= lim_.arrive_rad && stationary;
    const bool late = static_cast<double>(now_us - goal_since_us_) > lim_.goal_timeout_s * 1e6;
    if (!arrived && !late) return false;
    active_ = false;
    visited_.push_back({x, y});
    if (late && !arrived && note)
      *note = goal_.id + " not reached in " + std::to_string(int(lim_.goal_timeout_s)) + " s";
  }
  Goal g;
  char id[32];
  if (turned_ + 1e-9 < lim_.max_turn_rad) {
    // Turn in place first: it costs no free space, and a sensor with a narrow view sees round.
    const double step = std::min(lim_.turn_step_rad, lim_.max_turn_rad - turned_);
    turned_ += step;
    g.turn = true;
    g.x = x, g.y = y, g.yaw = wrap(yaw + step);
    ++turns_;
  } else if (moves_ < lim_.max_moves) {
    // A short move into seen free space: the bin and its neighbours (the body's width) must
    // be clear to step + clearance, the end within max_radius of the start; of those, the one
    // whose end is farthest from where the robot has been (new ground to see).
    if (!have_scan_ || std::hypot(x - scan_x_, y - scan_y_) > 0.3) return false;  // wait for a sweep from here
    const double need = lim_.step_m + lim_.clearance_m;
    const int half = body_half_bins(lim_);
    double best = -1;
    for (int b = 0; b < kBins; ++b) {
      bool clear = true;
      double open = 0;  // seen free space around the heading: the way into the room, not along a wall
      for (int k = -2 * half; k <= 2 * half; ++k) {
        const double r = range_[(b + k + kBins) % kBins];
        if (std::abs(k) <= half) clear = clear && r >= need;
        open += std::min(r, 5.0);
      }
      if (!clear) continue;
      const double a = bin_azimuth(b);
      const double tx = x + lim_.step_m * std::cos(a), ty = y + lim_.step_m * std::sin(a);
      if (std::hypot(tx - start_x_, ty - start_y_) > lim_.max_radius_m) continue;
      double fresh = std::hypot(tx - start_x_, ty - start_y_);
      for (const auto& v : visited_) fresh = std::min(fresh, std::hypot(tx - v[0], ty - v[1]));
      // New ground first (to a quarter metre), then the most open heading.
      const double score = std::round(fresh / 0.25) * 1000.0 + open;
      if (score > best) {
        best = score;
        g.x = tx, g.y = ty, g.yaw = a;
      }
    }
    if (best < 0) {
      done_ = true;
      if (note) *note = "no free space of " + std::to_string(need).substr(0, 4) + " m seen within explore.max_radius_m";
      return false;
    }
    ++moves_;
  } else {
    done_ = true;
    if (note)
      *note = "explore limits reached (" + std::to_string(turns_) + " turns, " + std::to_string(moves_) + " moves)";
    return false;
  }
  std::snprintf(id, sizeof id, "explore-%d", next_id_++);
  g.id = id;
  goal_ = g;
  active_ = true;
  goal_since_us_ = now_us;
  *out = g;
  return true;
}

}  // namespace bimprojd
