// SPDX-License-Identifier: Apache-2.0
// The state machine (lcmtypes/status_t.lcm): transitions, motion at and towards a stand, the
// static scan, and taking or dropping T_bim_map.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/run_summary_t.hpp>
#include <algorithm>
#include <cmath>

#include "log.hpp"
#include "pose_math.hpp"

namespace bimprojd {

State Daemon::resting_state() const { return bimprojd::resting_state(aligned_, site_map_ != nullptr); }

void Daemon::set_state(State s, const std::string& why) {
  if (s == state_) return;
  logf(SD_INFO, "state %s -> %s (%s)", state_name(state_), state_name(s), why.c_str());
  // A passed re-localisation belongs to the projecting stand only.
  if (s != State::kProjecting) reloc_ok_ = false;
  if (s == State::kRelocalizing) stand_attempts_ = 0;  // a new stand: fresh attempts
  if (s == State::kRelocalizing) ++reloc_epoch_;
  if (s == State::kRelocalizing && state_ == State::kNavigating && run_.active() && run_.current() &&
      !run_.current()->arrival_us)
    run_.current()->arrival_us = now_us_;
  state_ = s;
  status_dirty_ = true;
  update_gate();
}

void Daemon::set_error(const std::string& e) {
  last_error_ = e.substr(0, 300);
  status_dirty_ = true;
}

bool Daemon::stationary() const { return odom_.stationary(cfg_.stationary_linear_mps, cfg_.stationary_angular_rps); }

void Daemon::step_motion() {
  if (state_ == State::kNavigating) {
    const double dx = odom_.T_map_base()[3] - goal_map_x_, dy = odom_.T_map_base()[7] - goal_map_y_;
    // The tilt is part of the stand pose: a goal is reached only with the body at its pitch.
    const bool within = std::hypot(dx, dy) <= cfg_.nav_position_tolerance_m &&
                        std::fabs(wrap(yaw_of(odom_.T_map_base()) - goal_map_yaw_)) <= cfg_.nav_yaw_tolerance_rad &&
                        std::fabs(pitch_of(odom_.T_map_base()) - goal_pitch_) <= cfg_.nav_yaw_tolerance_rad;
    if (!within || !stationary()) {
      arrival_since_us_ = -1;
    } else if (arrival_since_us_ < 0) {
      arrival_since_us_ = odom_.utime();
    } else if (static_cast<double>(odom_.utime() - arrival_since_us_) >= cfg_.nav_arrival_hold_s * 1e6) {
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
      set_state(State::kRelocalizing, "arrived at " + goal_id_);
    }
  } else if (state_ == State::kRelocalizing) {
    // The static scan must come from one stand: motion restarts the collection.
    if (!stationary() && static_sweeps_ > 0) {
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
    }
  } else if (state_ == State::kProjecting) {
    // Any motion voids the re-localisation of this stand; collect a new static scan. Motion is
    // what the twist says and also what the pose did: one fast message lost or rejected (out of
    // order) hides a push from the twist, and an odometry that jumps moves the pose the layout
    // is drawn for without any twist at all.
    double dist = 0, angle = 0;
    const bool moved = moved_since_reloc(&dist, &angle);
    if (!stationary() || moved) {
      reloc_ok_ = false;
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
      if (moved) {
        logf(SD_NOTICE, "odometry pose moved %.1f mm / %.3f deg since the re-localisation at %s: re-localising",
             dist * 1e3, angle * 180 / M_PI, goal_id_.c_str());
        set_state(State::kRelocalizing, "pose moved while projecting");
      } else {
        set_state(State::kRelocalizing, "robot moved while projecting");
      }
    }
  }
}

bool Daemon::moved_since_reloc(double* dist_m, double* angle_rad) const {
  double inv[16], D[16];
  bimproj_transform_inverse(T_map_base_reloc_, inv);
  bimproj_transform_compose(inv, odom_.T_map_base(), D);
  const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bimproj_transform_distance(I, D, angle_rad, dist_m);
  return *dist_m + *angle_rad > cfg_.reloc_max_creep_m;
}

// One sweep of the static scan. The loop only calls this while the odometry says stationary;
// a creep that the velocity thresholds miss still moves the pose, so the collection restarts
// when the body has drifted more than reloc.max_motion_m (or the same at 1 m of rotation)
// since its first sweep — the sweeps must all come from one stand.
void Daemon::collect_static_sweep(int64_t utime, const std::vector<float>& pts, const std::vector<int32_t>& toff) {
  if (static_sweeps_ > 0) {
    double T_first_inv[16], D[16];
    bimproj_transform_inverse(static_scan_.sweep_T_map_base.data(), T_first_inv);
    bimproj_transform_compose(T_first_inv, odom_.T_map_base(), D);
    double angle = 0, dist = 0;
    const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    bimproj_transform_distance(I, D, &angle, &dist);
    if (dist + angle > cfg_.reloc_max_motion_m) {
      ++static_restarts_;
      logf(SD_NOTICE, "static scan restarted after %d sweeps: the robot moved %.1f mm / %.3f deg while collecting",
           static_sweeps_, dist * 1e3, angle * 180 / M_PI);
      set_error("static scan restarted: robot moved while collecting");
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
    }
  }
  if (static_sweeps_ == 0) collect_since_us_ = utime;
  static_scan_.sweep_start.push_back(static_scan_.points_lidar.size() / 3);
  static_scan_.sweep_utime.push_back(utime);
  static_scan_.points_lidar.insert(static_scan_.points_lidar.end(), pts.begin(), pts.end());
  if (toff.size() == pts.size() / 3)
    static_scan_.time_offset_us.insert(static_scan_.time_offset_us.end(), toff.begin(), toff.end());
  else static_scan_.time_offset_us.resize(static_scan_.points_lidar.size() / 3, 0);
  static_scan_.sweep_T_map_base.insert(static_scan_.sweep_T_map_base.end(), odom_.T_map_base(),
                                       odom_.T_map_base() + 16);
  std::copy(odom_.T_map_base(), odom_.T_map_base() + 16, static_scan_.T_map_base);
  if (++static_sweeps_ >= cfg_.reloc_sweeps) try_relocalize();
}

void Daemon::accept_alignment(const double T[16], double score, double runner_up, int detected, int matched,
                              AlignmentSource source) {
  const char* how = source == AlignmentSource::kSaved     ? "resumed from saved state"
                    : source == AlignmentSource::kAligned ? "aligned"
                                                          : "re-localised";
  std::copy(T, T + 16, T_bim_map_);
  aligned_ = true;
  align_score_ = score;
  align_runner_up_ = runner_up;
  planes_detected_ = detected;
  planes_matched_ = matched;
  logf(SD_INFO, "%s: site %s, T_bim_map t = (%.3f, %.3f, %.3f), yaw %.4f rad, score %.2f", how, site_id_.c_str(), T[3],
       T[7], T[11], yaw_of(T), score);
  if (source != AlignmentSource::kSaved) {
    SavedAlignment s;
    s.site_id = site_id_;
    std::copy(T, T + 16, s.T_bim_map);
    s.score = score;
    s.utime = now_us_;
    std::string e;
    if (!store_.save(s, &e)) {
      set_error("saving state: " + e);
      logf(SD_ERR, "%s", e.c_str());
    }
  }
  if (state_ == State::kIdle || state_ == State::kMapping || state_ == State::kFault) set_state(State::kAligned, how);
  status_dirty_ = true;
}

void Daemon::drop_alignment(const std::string& why) {
  logf(SD_NOTICE, "alignment dropped: %s", why.c_str());
  end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "alignment dropped: " + why);
  if (state_ == State::kNavigating) publish_nav_goal(true);
  aligned_ = false;
  reloc_ok_ = false;
  goal_id_.clear();
  set_state(site_map_ ? State::kMapping : State::kIdle, why);
}

}  // namespace bimprojd
