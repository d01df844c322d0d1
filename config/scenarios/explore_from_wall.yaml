# SPDX-License-Identifier: Apache-2.0
# The lab of lab.yaml with a short-range LiDAR (3 m): the robot starts in the south-west corner,
# 1 m from the south wall and facing it. From there it sees two walls and the floor, too little
# for the coverage rule (3 walls), so standing still it never attempts an alignment. With
# explore.enable the daemon turns it in place, then steps it into the floor it saw (NAV_GOALs in
# MAPPING, projector dark) until the north or east wall comes into range and the rule holds.
name: explore_from_wall
model:
  generate: lab
date: 2026-12-14
robot:
  start: {x: 1.2, y: 1.0, yaw_deg: -90.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01, range_max_m: 3.0}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
seed: 1
daemon:
  config: {projector.line_width_mm: 8, explore.enable: 1, explore.wait_s: 5}
time_limit_s: 300
time_scale: 1.0
# Pass/fail: an alignment accepted, right (issue 12's >= 95 % matched, <= 3 cm where mapped, no
# plane on a wrong surface), and the lab's whole-loop re-localisation targets at every goal.
# Measured on the commit that landed these lines (lockstep, seed as above, shared 2-core VM):
# PASS. With explore.enable 0 the robot stood 90 s without an attempt (coverage: walls 2/3).
# With it: three turns in place (the LiDAR, 0.1 m ahead of the base, swings the far walls into
# its 3 m), the rule held, aligned at 10.1 s sim time (5 of 5 planes, 5.3 mm where mapped);
# stands: dist max 0.33 / 0.46 mm, projector error 0.61 / 1.17 mm; IoU 98.8 / 98.9 / 99.3 %.
# Moves only (explore.max_turn_deg 0): one 1 m move, the rule held, aligned at 10.1 s right
# (no wrong plane, 8.3 mm where mapped) but 5 of 6 planes matched (83 %): below the 95 %, so
# that variant is not shipped.
thresholds:
  alignment:
    accepted: {min: 1}
    ratio: {min: 0.95}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
