// SPDX-License-Identifier: Apache-2.0
// bimprojd's outputs on LCM (lcmtypes/*.lcm): the message builders, which turn plain results into
// wire messages and are tested alone, and Publisher, which owns the daemon's side of the bus and
// sends them on this robot's channels. Frames go out through the display back end (backends.hpp).
#pragma once

#include <cstdint>
#include <string>

#include <bimproj/alignment_t.hpp>
#include <bimproj/channels.hpp>
#include <bimproj/command_ack_t.hpp>
#include <bimproj/command_t.hpp>
#include <bimproj/layout_check_t.hpp>
#include <bimproj/nav_goal_t.hpp>
#include <bimproj/pose3d_t.hpp>
#include <bimproj/relocalization_t.hpp>
#include <bimproj/run_summary_t.hpp>
#include <bimproj/status_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include "config.hpp"
#include "localizer.hpp"

namespace bimprojd {

/// A rigid T as position + quaternion; the identity pose if T is not one.
void to_pose(const double T[16], bimproj::pose3d_t* p);

/// What ALIGNMENT carries beside the attempt's result.
struct AlignmentContext {
  int64_t utime = 0;    ///< message time of the map the attempt ran on [us]
  int64_t attempt = 0;  ///< attempts since start, this one included
  int8_t trigger = 0;   ///< alignment_t.TRIGGER_*
  std::string site_id;
  bool accepted = false;  ///< T_bim_map taken
  std::string zone;       ///< the work zone the attempt was held to ("" = whole site)
};
bimproj::alignment_t alignment_message(const AlignmentResult& r, const AlignmentContext& c, const Config& cfg);

/// What RELOCALIZATION carries beside the registration's result.
struct RelocContext {
  int64_t utime = 0;    ///< message time of the static scan [us]
  int64_t attempt = 0;  ///< attempts since start, this one included
  std::string site_id, goal_id;
  bool accepted = false;
  double collect_s = 0;                      ///< arrival (or the collection's first sweep) to the registration [s]
  const double* T_base_projector = nullptr;  ///< the projector mount (16)
};
bimproj::relocalization_t relocalization_message(const RelocResult& r, const RelocContext& c);

/// A NAV_GOAL: a pose in map with its tolerances, or a cancel. Fields left 0 go out as 0.
struct NavGoal {
  int64_t utime = 0;
  std::string goal_id;
  double T_map_goal[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double position_tolerance = 0, yaw_tolerance = 0, pitch_tolerance = 0;
  bool cancel = false;
};
bimproj::nav_goal_t nav_goal_message(const NavGoal& g);

/// COMMAND_ACK for `cmd`: result command_ack_t.RESULT_*, the state after it, the run id of an accepted `run`.
bimproj::command_ack_t ack_message(const bimproj::command_t& cmd, int64_t utime, int8_t result,
                                   const std::string& reason, const char* state_name, int64_t run_id);

class Publisher {
 public:
  /// `lcm` must outlive the publisher.
  Publisher(lcm::LCM* lcm, bimproj::channels::Set channels) : lcm_(lcm), ch_(std::move(channels)) {}

  void status(const bimproj::status_t& m) { lcm_->publish(ch_.STATUS, &m); }
  void alignment(const bimproj::alignment_t& m) { lcm_->publish(ch_.ALIGNMENT, &m); }
  void relocalization(const bimproj::relocalization_t& m) { lcm_->publish(ch_.RELOCALIZATION, &m); }
  void nav_goal(const NavGoal& g) {
    const bimproj::nav_goal_t m = nav_goal_message(g);
    lcm_->publish(ch_.NAV_GOAL, &m);
  }
  void ack(const bimproj::command_ack_t& m) { lcm_->publish(ch_.COMMAND_ACK, &m); }
  void run_summary(const bimproj::run_summary_t& m) { lcm_->publish(ch_.RUN_SUMMARY, &m); }
  void layout_check(const bimproj::layout_check_t& m) { lcm_->publish(ch_.LAYOUT_CHECK, &m); }

 private:
  lcm::LCM* lcm_;
  bimproj::channels::Set ch_;
};

}  // namespace bimprojd
