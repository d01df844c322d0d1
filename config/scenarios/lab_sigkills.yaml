# SPDX-License-Identifier: Apache-2.0
# The lab while bimprojd is SIGKILLed 50 times at random points of one run (every 2-8 s from 8 s
# on), each time followed by what its systemd unit does: ExecStopPost `bimprojd --safe-state` and
# Restart=always on the same config and state directory. The daemon drives the goals (`run`,
# each stand held lit 6 s): every restart must resume the saved alignment and the run book
# (daemon/README.md "Runs"), take the cut goal again and finish the run. Real time, no lockstep.
name: lab_sigkills
model:
  generate: lab
date: 2026-12-14
robot:
  start: {x: 2.0, y: 1.5, yaw_deg: 35.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
seed: 1
daemon:
  lockstep: false
  operator: run
  config: {run.hold_s: 6}
time_limit_s: 400
time_scale: 1.0
faults:
  sigkill: {count: 50, from_s: 8, gap_s: [2, 8]}
# Targets: no lit frame with a stale pose, while moving or misplaced, through every kill.
# Measured on the commit that landed these lines (real time, 2-core VM, `make scenarios`): PASS.
# 50 SIGKILLs, the run resumed across all 50 restarts (RUN_SUMMARY.restarts = 50) and completed:
# both goals projected, each counted as one attempt; 325 s; 32 lit frames, none stale (oldest pose
# 0.50 s, the limit 0.5 s + the 0.1 s hand-over), none while moving, none misplaced (worst 2.0 mm
# at the items). An earlier run, before lit frames of an unchanged pose were re-stamped: 42 lit
# frames, oldest 0.32 s, worst 1.5 mm.
thresholds:
  faults:
    stale_pose_frames: {max: 0}
    moving_lit_frames: {max: 0}
    misplaced_lit_frames: {max: 0}
