# SPDX-License-Identifier: Apache-2.0
# A 30 m corridor: degenerate along its axis; the re-localisation must report it.
name: corridor
model: {generate: corridor}
date: 2026-12-14
robot:
  start: {x: 2.0, y: 1.2, yaw_deg: 0.0}
  # A wide lens tilted 15 deg up, as the shipped st-1080p mount: in a 2.4 m corridor the sim's
  # default 1280x720 lens at 10 deg cannot hold a socket at 0.45 m and a grille at 2.2 m from any
  # stand (the planner refuses the plan), and one fixed tilt per robot is all the planner has
  # until a tilt per goal exists (issue 11).
  T_base_projector: {xyz: [0.15, 0, 0.55], rpy_deg: [-75, 0, -90]}
projector: {width: 1920, height: 1080, fx: 960, fy: 960, cx: 960, cy: 540}
lidar: {profile: os1-128, columns: 2048, rate_hz: 10}
odometry: {scale_error: 0.02, yaw_drift_deg_per_m: 0.3}
seed: 6
time_limit_s: 900
# The stands see no end wall or door jamb: nothing fixes the position along the axis, so every
# re-localisation must be refused as degenerate and the projector stay dark (a pose along a
# featureless corridor is a guess). Measured on the commit that landed these lines (lockstep,
# seed as above): PASS, both stands refused as degenerate along the axis (1, 0, 0) (at g1, after
# 10 m of 2 % odometry scale error, the prior was 0.31 m off and the cross-axis is named too).
thresholds:
  relocalization:
    refused: degenerate
