// SPDX-License-Identifier: Apache-2.0
// ProjectorGate: the one place that decides whether the projector may show light
// (DESIGN.md §5). Evaluated on every loop iteration from the current facts; anything
// but "all conditions hold" is dark, and the loop shows black on the next frame.
#pragma once

#include <cstdint>
#include <string>

namespace bimprojd {

struct GateSettings {
  double pose_max_age_s = 0.2;      ///< message-time age limit of the odometry pose [s]
  double odometry_timeout_s = 0.5;  ///< wall-time limit since the last odometry arrived [s]
};

/// What the gate looks at. Times: message time [us] (sim-driven "now") and a monotonic
/// wall clock [us] for the receive-time check, so that a publisher that stops altogether
/// (no message advances "now") still darkens the projector.
struct GateInputs {
  bool state_projecting = false;
  bool have_pose = false;
  int64_t now_us = 0;           ///< newest sensor message utime
  int64_t pose_utime_us = 0;    ///< utime of the odometry the pose comes from
  int64_t mono_now_us = 0;      ///< CLOCK_MONOTONIC now
  int64_t mono_pose_rx_us = 0;  ///< CLOCK_MONOTONIC when that odometry arrived
  /// Odometry received but not yet handled (the loop's backlog, InputQueue::newest_waiting_odometry):
  /// the newest utime among it. The pose is stale when this is more than pose_max_age_s newer.
  bool odometry_waiting = false;
  int64_t waiting_odometry_utime_us = 0;
  /// The same for the sweeps waiting there (InputQueue::newest_waiting_scan): they advance "now"
  /// once handled, so a pose more than pose_max_age_s older than one of them is stale already.
  bool scan_waiting = false;
  int64_t waiting_scan_utime_us = 0;
  bool reloc_ok = false;         ///< re-localisation passed at this stand
  bool stationary = false;       ///< from the odometry twist
  bool interlock_clear = false;  ///< GPIO interlock input
  bool frame_available = false;  ///< the renderer produced an image to show
  bool shutting_down = false;
};

struct GateDecision {
  bool lit = false;
  std::string reason;  ///< why dark ("" when lit), first failing condition
};

class ProjectorGate {
 public:
  explicit ProjectorGate(const GateSettings& s) : s_(s) {}
  GateDecision evaluate(const GateInputs& in) const;
  /// Odometry arrived within odometry_timeout_s of wall time (the gate's rule; STATUS.pose_valid
  /// uses it too, so it never claims a pose the gate would call stale).
  bool odometry_fresh(int64_t mono_now_us, int64_t mono_rx_us) const {
    const int64_t age = mono_now_us - mono_rx_us;
    return age >= 0 && static_cast<double>(age) <= s_.odometry_timeout_s * 1e6;
  }

 private:
  GateSettings s_;
};

}  // namespace bimprojd
