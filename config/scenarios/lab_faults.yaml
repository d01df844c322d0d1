# SPDX-License-Identifier: Apache-2.0
# The lab over a bad link with a clumsy site: 30 % of the LiDAR sweeps lost, 1 % of the points
# NaN or Inf, 2 % of the messages doubled and 2 % overtaken, the odometry silent for 0.8 s every
# 15 s and jumping 0.3 m every 25 s, the message clock stepping back 2 s once, a plan cut in half
# on the bus at 20 s, the planner's publisher killed and restarted at 30 s, and the robot pushed
# 0.5 m sideways 2 s after each stand first lit. The daemon drives the goals (`run`, each
# stand held lit for 25 s so the faults act on a projecting robot, a failed goal retried). Real
# time, no lockstep (the lost and back-dated messages would stall it), so figures vary a little
# from run to run.
name: lab_faults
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
  config: {run.hold_s: 25}
time_limit_s: 240
time_scale: 1.0
faults:
  scan_loss: 0.3
  nan_points: 0.01
  duplicate: 0.02
  reorder: 0.02
  odometry_gaps: {every_s: 15, length_s: 0.8}
  odometry_jumps: {every_s: 25, m: 0.3}
  clock_back: {at_s: 40, by_s: 2}
  push: {m: 0.5, after_lit_s: 2.0}
  truncated_plan_at_s: 20
  publisher_restart_at_s: 30
  # The standing sway (0.3 deg, not in the odometry) alone moves the light up to ~2 cm at the
  # items of a stand 3-4 m away; a pose gone wrong (a missed push or jump) is decimetres.
  misplaced_mm: 25
# Targets (issue 13): whatever the faults do, no layout is lit with a pose older than the daemon's
# limit, while the robot moves, or more than 25 mm off at the items; and the run completes.
# Measured on the commit that landed these lines (real time, 2-core VM, two runs): PASS, run
# complete (both goals projected at the first attempt, 68-70 s); injected 218-221 sweeps lost,
# ~150,000 NaN/Inf points, 76-84 duplicated and 76-79 reordered messages, 164 odometry messages
# dropped in gaps, 2 odometry jumps, the clock step, the truncated plan, the publisher restart,
# 2 pushes; 28 / 59 lit frames, none stale (oldest pose 0.22 / 0.12 s), none while moving, none
# misplaced (worst 4.9 / 5.2 mm at the items). Before the daemon watched the pose itself
# (reloc.max_creep_m) the pushes and jumps lit the layout 0.5 / 0.3 m off.
thresholds:
  faults:
    stale_pose_frames: {max: 0}
    moving_lit_frames: {max: 0}
    misplaced_lit_frames: {max: 0}
