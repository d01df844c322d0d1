// SPDX-License-Identifier: Apache-2.0
#include "gate.hpp"

#include <cstdio>

namespace bimprojd {

GateDecision ProjectorGate::evaluate(const GateInputs& in) const {
  GateDecision d;
  auto dark = [&](std::string why) {
    d.lit = false;
    d.reason = std::move(why);
    return d;
  };
  char b[128];
  if (in.shutting_down) return dark("shutting down");
  if (!in.state_projecting) return dark("not in the projecting state");
  if (!in.interlock_clear) return dark("interlock open");
  if (!in.have_pose) return dark("no pose");
  // A pose from the future (now < pose time) cannot happen when now is the newest
  // odometry/scan utime; treat it as stale rather than trusting it.
  const int64_t age_us = in.now_us - in.pose_utime_us;
  if (age_us < 0 || static_cast<double>(age_us) > s_.pose_max_age_s * 1e6) {
    std::snprintf(b, sizeof b, "pose stale: %.3f s old in message time (limit %.3f s)", age_us * 1e-6,
                  s_.pose_max_age_s);
    return dark(b);
  }
  // `now` is the newest message the loop has handled. Behind a backlog (a burst of sweeps, a
  // loaded host) the robot has already said where it is since: measured against that too.
  // (In double: the waiting utime is read from bytes not yet checked, any int64.)
  const double behind_us = static_cast<double>(in.waiting_odometry_utime_us) - static_cast<double>(in.pose_utime_us);
  if (in.odometry_waiting && behind_us > s_.pose_max_age_s * 1e6) {
    std::snprintf(b, sizeof b, "pose stale: %.3f s behind the odometry waiting in the inbox (limit %.3f s)",
                  behind_us * 1e-6, s_.pose_max_age_s);
    return dark(b);
  }
  const double scan_behind_us = static_cast<double>(in.waiting_scan_utime_us) - static_cast<double>(in.pose_utime_us);
  if (in.scan_waiting && scan_behind_us > s_.pose_max_age_s * 1e6) {
    std::snprintf(b, sizeof b, "pose stale: %.3f s behind the sweep waiting in the inbox (limit %.3f s)",
                  scan_behind_us * 1e-6, s_.pose_max_age_s);
    return dark(b);
  }
  const int64_t rx_age_us = in.mono_now_us - in.mono_pose_rx_us;
  if (!odometry_fresh(in.mono_now_us, in.mono_pose_rx_us)) {
    std::snprintf(b, sizeof b, "no odometry for %.3f s (limit %.3f s)", rx_age_us * 1e-6, s_.odometry_timeout_s);
    return dark(b);
  }
  if (!in.stationary) return dark("robot moving");
  if (!in.reloc_ok) return dark("re-localisation not passed");
  if (!in.frame_available) return dark("no rendered frame");
  d.lit = true;
  return d;
}

}  // namespace bimprojd
